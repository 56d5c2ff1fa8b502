/* STM32F405/F407 (Matek F405 and many small flight controllers): 1 MiB of flash, 112 + 16
   KiB of SRAM in one block (the statics: the compact tracker), and the 64 KiB CCM (CPU only,
   no DMA) for the stack alone. */
MEMORY
{
  FLASH  : ORIGIN = 0x08000000, LENGTH = 1M
  RAM    : ORIGIN = 0x20000000, LENGTH = 128K
  CCMRAM : ORIGIN = 0x10000000, LENGTH = 64K
}
_stack_start = ORIGIN(CCMRAM) + LENGTH(CCMRAM);
_stack_end = ORIGIN(CCMRAM);
