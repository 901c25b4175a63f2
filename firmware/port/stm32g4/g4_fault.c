/*
 * g4_fault.c — torque off on a fault (see g4_fault.h).
 */
#include "g4_fault.h"

#include "g4_node.h"

fdcan_status_t g4_fault_torque_off(const g4_fault_ctx_t *c)
{
    G4_WR(c->en_port->BSRR, 1U << (c->en_pin + 16U));
    if (c->can == 0 || c->mram == 0 || (G4_RD(c->can->CCCR) & FDCAN_CCCR_INIT) != 0U) {
        return FDCAN_ERR_NULL;
    }
    G4_WR(c->can->TXBCR, G4_RD(c->can->TXBRP));
    return g4_node_send_torque_off(c->can, c->mram, (uint8_t)(c->alive + 1U));
}
