/*
 * port.h — the Cortex-M4F port: the 1 kHz SysTick, the tick function it calls, and the board
 * parameters.
 */
#ifndef SCARA_PORT_CM4_H
#define SCARA_PORT_CM4_H

#include <stdint.h>

#include "fix.h"

/* Processor clock that drives SysTick [Hz]. STM32F4 after reset runs from the 16 MHz HSI
 * (clock-tree set-up is board code, not done here); QEMU's mps2-an386 runs at 25 MHz. */
#ifndef PORT_CPU_HZ
#define PORT_CPU_HZ 16000000U
#endif
#define PORT_TICK_HZ 1000U /* control rate */

/* State of the port (the port may keep globals; the core never does). */
typedef struct {
    volatile uint32_t tick; /* SysTick interrupts since start */
    bang_t angle;           /* placeholder tick: a test angle advancing 1/1000 turn per tick */
    q30_t sin_q30;          /* [1] Q1.30 */
    q30_t cos_q30;          /* [1] Q1.30 */
    bang_t heading;         /* atan2 of (sin, cos): equals angle within the atan2 bound */
    q24_t radius_q24;       /* [m] Q7.24 hypot of a 0.33 m vector: checks the integer path */
} port_state_t;

extern port_state_t port_state;

/* Start SysTick at PORT_TICK_HZ from a PORT_CPU_HZ processor clock. */
void port_systick_start(void);

/* The 1 kHz step, called from SysTick_Handler. A placeholder until the control core exists:
 * the control core's `ctl_step` will be called here. */
void port_tick(port_state_t *st);

#endif /* SCARA_PORT_CM4_H */
