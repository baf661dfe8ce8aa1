/* The deployed images on QEMU's MPS2 boards: everything in the 4 MB SSRAM1 at 0 (the vector table first), the
 * stack at the top of the 4 MB SSRAM2/3 at 0x20000000. */
ENTRY(reset_handler)
MEMORY {
    CODE (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
SECTIONS {
    .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) } > CODE
    .ARM.exidx : { *(.ARM.exidx*) } > CODE
    .data : { *(.data*) } > RAM
    .bss (NOLOAD) : { . = ALIGN(4); __bss_start__ = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end__ = .; } > RAM
    __stack_top__ = ORIGIN(RAM) + LENGTH(RAM);
}
