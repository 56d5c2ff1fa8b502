/* STM32H743/H753 (Pixhawk 6C/6X, Cube Orange, Matek H743): 2 MiB of flash. The stack and
   the small statics in the DTCM (CPU only, fastest, no DMA); the tracker in the AXI SRAM, in
   its own section (`#[link_section = ".axisram"]`, not zeroed: it is built in place). */
MEMORY
{
  FLASH   : ORIGIN = 0x08000000, LENGTH = 2M
  RAM     : ORIGIN = 0x20000000, LENGTH = 128K
  AXISRAM : ORIGIN = 0x24000000, LENGTH = 512K
}

SECTIONS
{
  .axisram (NOLOAD) : ALIGN(8)
  {
    *(.axisram .axisram.*);
    . = ALIGN(8);
  } > AXISRAM
}
INSERT AFTER .bss;
