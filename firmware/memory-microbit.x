/* QEMU's microbit (nRF51822, Cortex-M0): 256 KiB of flash at 0x0 and 16 KiB of RAM at
   0x2000_0000, the part's own sizes. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 16K
}
