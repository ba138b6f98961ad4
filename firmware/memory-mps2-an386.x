/* QEMU's mps2-an386 maps 4 MiB of flash at 0x0 and 4 MiB of RAM at 0x2000_0000. The lengths
   are cut down on purpose so that outgrowing a small part fails at link time. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}
