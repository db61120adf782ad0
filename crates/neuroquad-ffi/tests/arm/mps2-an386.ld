/* QEMU's mps2-an386: 4 MB of code SRAM at 0, 4 MB of data SRAM at 0x20000000. QEMU loads the
 * ELF's segments where they belong, so nothing is copied at start; newlib's crt0 clears .bss. */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset_handler)
SECTIONS
{
  .text : {
    KEEP(*(.vectors))
    *(.text .text.*)
    KEEP(*(.init)) KEEP(*(.fini))
    *(.rodata .rodata.*)
    . = ALIGN(4);
    __preinit_array_start = .; KEEP(*(.preinit_array)) __preinit_array_end = .;
    __init_array_start = .; KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) __init_array_end = .;
    __fini_array_start = .; KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array)) __fini_array_end = .;
  } > CODE
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE
  .data : { *(.data .data.*) } > DATA
  .bss (NOLOAD) : {
    . = ALIGN(8);
    __bss_start__ = .;
    *(.bss .bss.*) *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > DATA
  end = .;
  __end__ = .;
  __stack = ORIGIN(DATA) + LENGTH(DATA);
}
