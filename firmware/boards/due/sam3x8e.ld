/* Linker script of the Arduino Due firmware (SAM3X8E): 512 KiB flash at 0x80000 less 1 KiB of settings, 96 KiB of contiguous SRAM. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00080000, LENGTH = 0x0007FC00
  RAM   (rwx) : ORIGIN = 0x20070000, LENGTH = 0x00018000
}

STACK_BYTES = 0x2000;

ENTRY(deltaResetHandler)

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7t) *(.glue_7)
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  . = ALIGN(4);
  __data_load = .;
  .data : AT (__data_load)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM

  .bss (NOLOAD) :
  {
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
    end = .;
    _end = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    . = . + STACK_BYTES;
    __stack_top = .;
  } > RAM

  /* Programming bank 1 while running from bank 0 needs no RAM function. */
  ASSERT(__data_load + (__data_end - __data_start) <= 0x000C0000, "firmware must fit in flash bank 0")
}
