/* MPS2-AN386 / AN500 (QEMU): 4 MiB of code memory at 0, 4 MiB of SRAM at 0x2000_0000.
   The statics (the tracker among them) at the bottom of SRAM, the stack at its top. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
