/*
 * port.h — the Cortex-M4F port: SysTick every tick_us (the parameter table's control period,
 * 1 kHz by default), the step it calls (the control core's ctl_step), and the board parameters.
 */
#ifndef SCARA_PORT_CM4_H
#define SCARA_PORT_CM4_H

#include <stdint.h>

#include "ctl.h"
#include "fix.h"

/* Processor clock that drives SysTick [Hz]. STM32F4 after reset runs from the 16 MHz HSI
 * (clock-tree set-up is board code, not done here); QEMU's mps2-an386 runs at 25 MHz. */
#ifndef PORT_CPU_HZ
#define PORT_CPU_HZ 16000000U
#endif

/* State of the port (the port may keep globals; the core never does). The controller's own
 * state (ctl_state_t, 58 KB with the ILC tables) is kept apart: main.c puts it in CCM RAM. */
typedef struct {
    volatile uint32_t tick; /* SysTick interrupts since start */
    int ready;              /* 1 once port_init accepted the parameters */
    params_t params;        /* the parameter set in use (defaults of the parameter table) */
    ctl_cfg_error_t err;    /* why port_init refused them, if it did */
    ctl_config_t cfg;
    ctl_outputs_t out;  /* outputs of the last step */
    uint32_t out_hash;  /* FNV-1a over the outputs of every step (host = target check) */
    uint32_t max_steps; /* steps run */
    uint32_t systick_reload; /* SysTick reload of the tick_us parameter (port_systick_reload) */
} port_state_t;

extern port_state_t port_state;

/* Load the parameter table's defaults, validate them into a controller configuration and
 * initialise the controller. Returns 0, or -1 with st->err telling which parameter was refused
 * (then the drives are never enabled). */
int port_init(port_state_t *st, ctl_state_t *ctl);

/* The SysTick reload value for a control period of tick_us microseconds (the parameter
 * table's tick_us, the same parameter the posix port and the G4 timer use) from a cpu_hz
 * processor clock: cpu_hz * tick_us / 1e6 - 1. Returns 0, or -1 when the period is not a whole
 * number of clock cycles or does not fit SysTick's 24-bit counter (then *reload is untouched). */
int port_systick_reload(uint32_t cpu_hz, int32_t tick_us, uint32_t *reload);

/* Start SysTick with the period of st->params.tick_us from a PORT_CPU_HZ processor clock.
 * Returns 0, or -1 when port_systick_reload refuses the period (SysTick is left off). */
int port_systick_start(port_state_t *st);

/*
 * The 1 kHz step, called from SysTick_Handler: gather the inputs of this tick, ctl_step, write
 * the outputs. This board has no CAN, encoder or PWM drivers yet, so no sample is ever fresh:
 * the controller's supervisor sees stale inputs and latches a fault with zero duty and the
 * drives disabled, which is exactly what it must do without sensors. The drivers fill
 * ctl_inputs_t here and send ctl_outputs_t.duty / drive_enable when they exist.
 */
void port_tick(port_state_t *st, ctl_state_t *ctl);

#endif /* SCARA_PORT_CM4_H */
