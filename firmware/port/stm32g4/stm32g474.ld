/*
 * stm32g474.ld — memory map of the STM32G474RE image (RM0440 2.2 "Memory organization").
 *
 * Flash, 512 KB in two banks of 256 KB (OPTR.DBANK = 1, 2 KB pages):
 *   0x08000000  bank 1, 256 KB   the image (vectors, code, constants, .data's initial values)
 *   0x08040000  bank 2, 168 KB   unused (room for a second image)
 *   0x0806A000  bank 2,  88 KB   ILC store: slot 0 = pages 84..105, slot 1 = pages 106..127
 *                                (44 KB each: the largest table image, 43 060 B, + header)
 * The code stays in bank 1 so that erasing/programming the store in bank 2 never stalls it.
 *
 * SRAM, 128 KB contiguous from 0x20000000: SRAM1 80 KB (0x20000000), SRAM2 16 KB
 * (0x20014000) and CCM SRAM 32 KB through its alias at 0x20018000 (also at 0x10000000):
 *   0x20000000  .stack   256 B MPU guard (no access) + 8 KB main stack, growing down towards
 *                        the guard: an overflow faults instead of corrupting data
 *   then        .data, .bss: the controller state ctl_state_t (~72 KB), the port state and
 *               the ILC image buffer of a save (43 KB, g4_main.c)
 * No heap (end = _end = the end of .bss; check_image.py fails on malloc/_sbrk).
 */
MEMORY
{
    FLASH (rx)    : ORIGIN = 0x08000000, LENGTH = 256K
    ILCSTORE (r)  : ORIGIN = 0x0806A000, LENGTH = 88K
    RAM (rwx)     : ORIGIN = 0x20000000, LENGTH = 128K
}
STACK_SIZE = 8K;
STACK_GUARD = 256;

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

    /* the stack first, at the bottom of SRAM1, above its guard */
    .stack (NOLOAD) : ALIGN(256)
    {
        _sstack = .;
        . = . + STACK_GUARD;
        . = . + STACK_SIZE;
        . = ALIGN(8);
        _estack = .;
    } > RAM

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

    PROVIDE(end = _ebss);
    PROVIDE(_end = _ebss);

    /* the ILC store: symbols only, no section, so that no program header (and no flashing tool)
     * ever covers it; the image cannot grow into it (FLASH is bank 1 only) */
    _ilc_slot0 = ORIGIN(ILCSTORE);
    _ilc_slot1 = ORIGIN(ILCSTORE) + LENGTH(ILCSTORE) / 2;

    ASSERT(_ilc_slot0 == 0x0806A000, "ILC slot 0 must start at bank 2 page 84")
    ASSERT(_ilc_slot1 == 0x08075000, "ILC slot 1 must start at bank 2 page 106")
    ASSERT(_sstack == ORIGIN(RAM), "the stack guard must be at the bottom of SRAM")

    /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}
