/* QEMU's RISC-V `virt` has RAM from 0x8000_0000; the image is loaded there. A 256 KiB "flash"
   and a 64 KiB RAM inside it, the sizes of the Cortex-M4F image's, so that outgrowing a small
   part fails at link time. */
MEMORY
{
  FLASH : ORIGIN = 0x80000000, LENGTH = 256K
  RAM   : ORIGIN = 0x80400000, LENGTH = 64K
}
REGION_ALIAS("REGION_TEXT", FLASH);
REGION_ALIAS("REGION_RODATA", FLASH);
REGION_ALIAS("REGION_DATA", RAM);
REGION_ALIAS("REGION_BSS", RAM);
REGION_ALIAS("REGION_HEAP", RAM);
REGION_ALIAS("REGION_STACK", RAM);
