/*
 * sections.ld — section placement for the scara-fc Cortex-M4F images. Included by the board
 * scripts (stm32f4.ld, mps2-an386.ld) after they define the memory regions FLASH and RAM and
 * the symbol STACK_SIZE.
 *
 * There is no heap: `end`/`_end` mark where one would start (newlib's _sbrk needs the symbol to
 * link), with zero bytes reserved for it. tools/cross/check_image.py fails the build if malloc,
 * free or _sbrk are in the image at all.
 */
ENTRY(Reset_Handler)

SECTIONS
{
    .isr_vector : ALIGN(4)
    {
        KEEP(*(.isr_vector))
    } > FLASH

    .text : ALIGN(4)
    {
        *(.text .text.*)
        *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
        KEEP(*(.init)) KEEP(*(.fini))
    } > FLASH

    .rodata : ALIGN(4)
    {
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx : ALIGN(4)
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > FLASH

    /* initialised data: stored in flash, copied to RAM by Reset_Handler */
    _sidata = LOADADDR(.data);
    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > FLASH

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* no heap: zero bytes between end and the stack */
    PROVIDE(end = _ebss);
    PROVIDE(_end = _ebss);

    /* the main stack, at the top of RAM; the link fails if it does not fit */
    .stack (NOLOAD) : ALIGN(8)
    {
        . = . + STACK_SIZE;
    } > RAM
    _estack = ORIGIN(RAM) + LENGTH(RAM);
    ASSERT(ADDR(.stack) + SIZEOF(.stack) <= _estack, "RAM overflow: .data + .bss + stack do not fit")

    /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}
