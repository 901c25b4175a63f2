/*
 * mps2-an386.ld — memory map of the ARM MPS2 AN386 FPGA image (Cortex-M4F) as QEMU models it
 * (`qemu-system-arm -M mps2-an386`): 4 MiB SSRAM1 at 0 for code, 4 MiB SSRAM2/3 at 0x20000000.
 * Used only for the emulator run of `make test` (tests/cross); the product image is stm32f4.ld.
 */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4096K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4096K
}
STACK_SIZE = 8K;

/* no CCM on this board: the port's .ccmram data goes to the ordinary RAM */
SECTIONS
{
    .ccmram (NOLOAD) : ALIGN(8)
    {
        _sccmram = .;
        *(.ccmram .ccmram.*)
        . = ALIGN(4);
        _eccmram = .;
    } > RAM
}
INCLUDE sections.ld
