/*
 * cm4.h — the few Cortex-M4 core registers the port uses (ARMv7-M Architecture Reference
 * Manual, B3.2 and B3.3), so the port needs no vendor headers.
 */
#ifndef SCARA_CM4_H
#define SCARA_CM4_H

#include <stdint.h>

#define CM4_REG(addr) (*(volatile uint32_t *)(addr))

/* SysTick */
#define SYST_CSR CM4_REG(0xE000E010U) /* control and status */
#define SYST_RVR CM4_REG(0xE000E014U) /* reload value (24 bits) */
#define SYST_CVR CM4_REG(0xE000E018U) /* current value */
#define SYST_CSR_ENABLE (1U << 0)
#define SYST_CSR_TICKINT (1U << 1)
#define SYST_CSR_CLKSOURCE (1U << 2) /* 1 = processor clock */

/* System control block */
#define SCB_SHPR3 CM4_REG(0xE000ED20U) /* priorities of PendSV (23:16) and SysTick (31:24) */
#define SCB_CPACR CM4_REG(0xE000ED88U) /* coprocessor access (CP10/CP11 = FPU) */

static inline void cm4_dsb(void)
{
    __asm__ volatile("dsb" ::: "memory");
}
static inline void cm4_isb(void)
{
    __asm__ volatile("isb" ::: "memory");
}
static inline void cm4_wfi(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

#endif /* SCARA_CM4_H */
