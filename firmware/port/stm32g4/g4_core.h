/*
 * g4_core.h — the Cortex-M4 core registers the STM32G474 image uses (ARMv7-M ARM B3.2, B3.4,
 * B3.5, C1.8) beyond those of the Cortex-M port's cm4.h (SysTick, CPACR, barriers, wfi):
 * fault enables and status, NVIC, MPU, the DWT cycle counter.
 */
#ifndef SCARA_G4_CORE_H
#define SCARA_G4_CORE_H

#include <stdint.h>

#include "cm4.h"

#define G4_SCB_SHCSR CM4_REG(0xE000ED24U) /* MEMFAULTENA 16, BUSFAULTENA 17, USGFAULTENA 18 */
#define G4_SCB_CFSR CM4_REG(0xE000ED28U)
#define G4_SCB_HFSR CM4_REG(0xE000ED2CU)
#define G4_SCB_MMFAR CM4_REG(0xE000ED34U)
#define G4_SCB_BFAR CM4_REG(0xE000ED38U)
#define G4_NVIC_ISER(n) CM4_REG(0xE000E100U + 4U * (n))
#define G4_NVIC_IPR_BYTE(irq) (*(volatile uint8_t *)(0xE000E400U + (irq)))
#define G4_DEMCR CM4_REG(0xE000EDFCU)    /* TRCENA 24 */
#define G4_DWT_CTRL CM4_REG(0xE0001000U) /* CYCCNTENA 0 */
#define G4_DWT_CYCCNT CM4_REG(0xE0001004U)
#define G4_MPU_CTRL CM4_REG(0xE000ED94U) /* ENABLE 0, HFNMIENA 1, PRIVDEFENA 2 */
#define G4_MPU_RNR CM4_REG(0xE000ED98U)
#define G4_MPU_RBAR CM4_REG(0xE000ED9CU)
#define G4_MPU_RASR CM4_REG(0xE000EDA0U) /* XN 28, AP 26:24, SIZE 5:1, ENABLE 0 */

static inline void g4_irq_disable(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
}

static inline void g4_nvic_enable(uint32_t irq, uint8_t prio)
{
    G4_NVIC_IPR_BYTE(irq) = prio;
    G4_NVIC_ISER(irq / 32U) = 1U << (irq % 32U);
}

#endif /* SCARA_G4_CORE_H */
