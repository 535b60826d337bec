/* link.ld: the MPS2 AN386 (Cortex-M4 with FPU) as QEMU models it: code at 0x00000000, data at
 * 0x20000000. The stack is the top of the RAM region, the heap (newlib's sbrk) above .bss. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 1M
}
ENTRY(reset_handler)
SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > FLASH
    .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    __etext = .;
    .data : AT(__etext) { __data_start = .; *(.data*) . = ALIGN(4); __data_end = .; } > RAM
    .bss (NOLOAD) : { __bss_start = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end = .; } > RAM
    end = .;
    __stack_limit = ORIGIN(RAM) + LENGTH(RAM) - 64K;
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
}
