/* The Fetch processor-in-the-loop image on QEMU's mps2-an386, cut down to an STM32F407-sized
   part (the 168 MHz Cortex-M4F of issue 17): 1 MiB of flash, 192 KiB of RAM. The Fetch policy
   (150 KB of f32 weights, 32 skills of 134-value start states) does not fit the maze image's
   256 KiB / 64 KiB. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 192K
}
