/*
 * g4_fault.h — what "torque off" means on the part, for the fault handlers (HardFault,
 * MemManage, BusFault, UsageFault, NMI) and any other place that gives up:
 *   1. the drives' enable pin low (one BSRR store: works whatever state the rest is in);
 *   2. the pending FDCAN transmissions cancelled (TXBCR: they may hold an enabling command)
 *      and, if the controller runs and is not bus-off, one Drive_Command with both drives
 *      disabled and zero duty (the drives also disable themselves after 10 ticks without a
 *      valid command, docs/bus.md);
 *   3. nothing else: the caller spins, the watchdog is not refreshed and resets the part
 *      within G4_IWDG_TICKS ticks; after reset the pin is an input and the pull-down keeps
 *      the drives disabled.
 */
#ifndef SCARA_G4_FAULT_H
#define SCARA_G4_FAULT_H

#include <stdint.h>

#include "g4_board.h"
#include "g4_fdcan.h"

typedef struct {
    gpio_regs_t *en_port; /* drive enable pin */
    uint32_t en_pin;
    fdcan_regs_t *can; /* NULL until the FDCAN is running */
    uint32_t *mram;
    uint8_t alive; /* alive counter of the last Drive_Command sent */
} g4_fault_ctx_t;

/* Returns the FDCAN status of the torque-off frame (FDCAN_ERR_NULL when none was possible). */
fdcan_status_t g4_fault_torque_off(const g4_fault_ctx_t *c);

#endif /* SCARA_G4_FAULT_H */
