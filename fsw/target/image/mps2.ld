/*
 * Linker script of the PIL images for QEMU's mps2-an386 (Cortex-M4F) and mps2-an385 (Cortex-M3): both FPGA
 * images have the same memory map (checked by running both images).
 *   CODE  0x00000000, 4 MB  ZBT SSRAM1: vector table, code, read-only data, initial values of .data
 *   RAM   0x20000000, 4 MB  ZBT SSRAM2/3: .data, .bss, init-time arena, stack
 * QEMU loads the ELF sections at their load addresses and starts the core from the vector table at 0
 * (initial SP in word 0, reset handler in word 1). The stack has a fixed size so that its worst use can be
 * measured by painting it (adcs_target_startup.c).
 */
ENTRY(adcs_reset_handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

STACK_SIZE = 16K;

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))            /* must be first: the core fetches SP and PC from address 0 */
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > CODE

  /* Exception-unwinding tables newlib's objects may carry (not used: no C++ exceptions). */
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > CODE
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_bottom = .;
    . = . + STACK_SIZE;
    . = ALIGN(8);
    __stack_top = .;
  } > RAM

  /DISCARD/ : { *(.ARM.attributes.discard) }
}
