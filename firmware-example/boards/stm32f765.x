/* STM32F765/F777 (Pixhawk 4, Pixhawk 5X, Cube Yellow): 2 MiB of flash, 512 KiB of SRAM in
   one block (its first 128 KiB the DTCM). The tracker in .bss at the bottom, the stack at the
   top: 256 KiB are kept for the stack, so the statics must end below them. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 2M
  RAM   : ORIGIN = 0x20000000, LENGTH = 512K
}
_stack_end = ORIGIN(RAM) + LENGTH(RAM) - 256K;
ASSERT(__sheap <= _stack_end, "the statics reach into the 256 KiB kept for the stack");
