/*
 * main.c — the Cortex-M4F firmware: SysTick every tick_us (1 kHz by default) calls port_tick (the control core's
 * ctl_step). Built twice: the product image for an STM32F4-class part (stm32f4.ld) and, with
 * PORT_QEMU_TICKS defined, an emulator image for qemu-system-arm -M mps2-an386 that runs that
 * many ticks, reports over semihosting and exits (tests/cross).
 */
#include <stdint.h>

#include "cm4.h"
#include "port.h"

#ifdef PORT_QEMU_TICKS
#include "semihost.h"
#endif

port_state_t port_state;
/* the controller's state (cleared by Reset_Handler with .bss): in the 128 KiB SRAM. It was in
 * the 64 KiB CCM RAM until the retracing return's path (ret.h, 5.2 KB) took it past 64 KiB
 * (the ILC union alone is 61.5 KB); .ccmram stays available for other CPU-only data */
static ctl_state_t ctl_state;

int port_systick_start(port_state_t *st)
{
    SYST_CSR = 0U;
    /* the period is the parameter table's tick_us, as on every port (issue 16 point 5) */
    if (port_systick_reload(PORT_CPU_HZ, st->params.tick_us, &st->systick_reload) != 0) {
        return -1;
    }
    SYST_RVR = st->systick_reload;
    SYST_CVR = 0U;
    SCB_SHPR3 = (SCB_SHPR3 & 0x00FFFFFFU) | (0x80U << 24); /* mid priority */
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_TICKINT | SYST_CSR_ENABLE;
    return 0;
}

void SysTick_Handler(void)
{
    port_state.tick++;
    port_tick(&port_state, &ctl_state);
}

int main(void)
{
    if (port_init(&port_state, &ctl_state) != 0 || port_systick_start(&port_state) != 0) {
        /* refused parameters (or a period SysTick cannot make): never run the controller,
         * never enable a drive */
#ifdef PORT_QEMU_TICKS
        semihost_exit((uint32_t)semihost_report(&port_state));
#else
        for (;;) {
            cm4_wfi();
        }
#endif
    }
#ifdef PORT_QEMU_TICKS
    while (port_state.tick < (uint32_t)PORT_QEMU_TICKS) {
        cm4_wfi();
    }
    SYST_CSR = 0U;
    semihost_exit((uint32_t)semihost_report(&port_state));
#else
    for (;;) {
        cm4_wfi();
    }
#endif
}
