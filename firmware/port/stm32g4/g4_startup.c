/*
 * g4_startup.c — vector table and reset handler of the STM32G474 image (no vendor code).
 *
 * The table has the 16 Cortex-M4 system entries and the G474's 102 device interrupts (IRQ 0 ..
 * IRQ 101 = FMAC, RM0440 table 97); only TIM2 (IRQ 28) is used, every other one goes to the
 * fault path (an unexpected interrupt means the image is not what it thinks it is: torque
 * off). Reset_Handler copies .data, clears .bss, enables the FPU (CP10/CP11: the image uses the
 * hard-float ABI; the core itself has no floating point, tools/cross/check_image.py checks)
 * and calls main.
 */
#include <stdint.h>

#include "g4_core.h"

extern const uint32_t _sidata[];
extern uint32_t _sdata[];
extern uint32_t _edata[];
extern uint32_t _sbss[];
extern uint32_t _ebss[];
extern uint32_t _estack[];

int main(void);
void Reset_Handler(void);
/* every exception but reset and the tick: torque off, then the watchdog resets (g4_fault.h) */
void g4_fault_entry(void);
void TIM2_IRQHandler(void);

typedef union {
    void (*handler)(void);
    const void *stack_top;
} vector_t;

#define G4_VECTORS (16 + 102)
#define D                                                                                          \
    {                                                                                              \
        .handler = g4_fault_entry                                                                  \
    }

__attribute__((section(".isr_vector"), used)) const vector_t vector_table[G4_VECTORS] = {
    {.stack_top = _estack},
    {.handler = Reset_Handler},
    {.handler = g4_fault_entry}, /* NMI */
    {.handler = g4_fault_entry}, /* HardFault */
    {.handler = g4_fault_entry}, /* MemManage */
    {.handler = g4_fault_entry}, /* BusFault */
    {.handler = g4_fault_entry}, /* UsageFault */
    {.handler = 0},
    {.handler = 0},
    {.handler = 0},
    {.handler = 0},
    {.handler = g4_fault_entry}, /* SVC */
    {.handler = g4_fault_entry}, /* DebugMon */
    {.handler = 0},
    {.handler = g4_fault_entry}, /* PendSV */
    {.handler = g4_fault_entry}, /* SysTick */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 9 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 19 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    {.handler = TIM2_IRQHandler}, /* IRQ 28: TIM2 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 38 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 48 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 58 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 68 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 78 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 88 */
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D,
    D, /* .. IRQ 98 */
    D,
    D,
    D, /* .. IRQ 101 (FMAC) */
};

void Reset_Handler(void)
{
    const uintptr_t data_words = ((uintptr_t)_edata - (uintptr_t)_sdata) / sizeof(uint32_t);
    const uintptr_t bss_words = ((uintptr_t)_ebss - (uintptr_t)_sbss) / sizeof(uint32_t);
    for (uintptr_t i = 0; i < data_words; ++i) {
        _sdata[i] = _sidata[i];
    }
    for (uintptr_t i = 0; i < bss_words; ++i) {
        _sbss[i] = 0U;
    }
    SCB_CPACR |= (0xFU << 20); /* CP10, CP11: full access */
    cm4_dsb();
    cm4_isb();
    (void)main();
    g4_fault_entry();
}
