/* Linker script of the mps2-an500 board port (QEMU: code memory at 0x00000000, SRAM at
   0x20000000, 4 MiB each). The regions are the image's BUDGETS (issue 6), not the board's
   sizes: an image whose flash (text + rodata + data image) passes 256 KiB, or whose RAM
   (data + bss + the 16 KiB stack) passes 128 KiB, fails to link. There is no heap section:
   the allocator entry points are wrapped and left undefined (CMakeLists.txt). */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 256K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

__stack_size = 16K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text .text.*) *(.glue_7) *(.glue_7t) } > FLASH
  .rodata : { . = ALIGN(4); *(.rodata .rodata.*) . = ALIGN(4); } > FLASH
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH
  .init_array : {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) : {
    . = ALIGN(8);
    __stack_limit = .;
    . = . + __stack_size;
    __stack_top = .;
  } > RAM
}
