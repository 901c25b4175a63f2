/*
 * startup.c — vector table and reset handler of the Cortex-M4F port (no vendor code).
 * Reset_Handler copies .data from flash, clears .bss and .ccmram, enables the FPU (the image is built for
 * the hard-float ABI; the core itself uses no floating point, which check_image.py verifies)
 * and calls main.
 */
#include <stdint.h>

#include "cm4.h"

/* symbols from sections.ld, declared as arrays: only their addresses matter */
extern const uint32_t _sidata[];
extern uint32_t _sdata[];
extern uint32_t _edata[];
extern uint32_t _sbss[];
extern uint32_t _ebss[];
extern uint32_t _sccmram[];
extern uint32_t _eccmram[];
extern uint32_t _estack[];

int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void NMI_Handler(void) __attribute__((weak, alias("Default_Handler")));
void HardFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler(void) __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler(void) __attribute__((weak, alias("Default_Handler")));
void SVC_Handler(void) __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler(void) __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler(void) __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));

typedef union {
    void (*handler)(void);
    const void *stack_top;
} vector_t;

/* Cortex-M system exceptions; device interrupts (IRQ0...) would follow. */
__attribute__((section(".isr_vector"), used)) const vector_t vector_table[16] = {
    {.stack_top = _estack},
    {.handler = Reset_Handler},
    {.handler = NMI_Handler},
    {.handler = HardFault_Handler},
    {.handler = MemManage_Handler},
    {.handler = BusFault_Handler},
    {.handler = UsageFault_Handler},
    {.handler = 0},
    {.handler = 0},
    {.handler = 0},
    {.handler = 0},
    {.handler = SVC_Handler},
    {.handler = DebugMon_Handler},
    {.handler = 0},
    {.handler = PendSV_Handler},
    {.handler = SysTick_Handler},
};

void Reset_Handler(void)
{
    /* word counts from the addresses, so that no pointers to different objects are compared */
    const uintptr_t data_words = ((uintptr_t)_edata - (uintptr_t)_sdata) / sizeof(uint32_t);
    const uintptr_t bss_words = ((uintptr_t)_ebss - (uintptr_t)_sbss) / sizeof(uint32_t);
    const uintptr_t ccm_words = ((uintptr_t)_eccmram - (uintptr_t)_sccmram) / sizeof(uint32_t);
    for (uintptr_t i = 0; i < data_words; ++i) {
        _sdata[i] = _sidata[i];
    }
    for (uintptr_t i = 0; i < bss_words; ++i) {
        _sbss[i] = 0U;
    }
    for (uintptr_t i = 0; i < ccm_words; ++i) { /* .ccmram is NOLOAD: cleared like .bss */
        _sccmram[i] = 0U;
    }
    SCB_CPACR |= (0xFU << 20); /* CP10, CP11: full access */
    cm4_dsb();
    cm4_isb();
    (void)main();
    for (;;) {
        cm4_wfi();
    }
}

/* An unexpected exception stops here (a debugger shows which one in IPSR). */
void Default_Handler(void)
{
    for (;;) {
    }
}
