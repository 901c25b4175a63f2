/*
 * stm32f4.ld — memory map of an STM32F405/407-class part (Cortex-M4F, 1 MiB flash,
 * 192 KiB RAM = 128 KiB SRAM1+2 at 0x20000000 + 64 KiB core-coupled RAM at 0x10000000).
 * The CCM RAM is not reachable by DMA; the `.ccmram` section (NOLOAD, cleared by Reset_Handler)
 * is for large state that only the CPU touches (the controller state with the ILC tables); put
 * data there with __attribute__((section(".ccmram"))) in the port, never in firmware/core.
 */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
    CCMRAM (rw) : ORIGIN = 0x10000000, LENGTH = 64K
}
STACK_SIZE = 8K;

SECTIONS
{
    .ccmram (NOLOAD) : ALIGN(8)
    {
        _sccmram = .;
        *(.ccmram .ccmram.*)
        . = ALIGN(4);
        _eccmram = .;
    } > CCMRAM
}
INCLUDE sections.ld
