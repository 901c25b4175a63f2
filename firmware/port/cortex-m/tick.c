/*
 * tick.c — the 1 kHz step of the Cortex-M4F port. Plain C11 on top of firmware/core, so the
 * host builds the same file to compare results bit for bit (tests/cross/fix_digest_host.c).
 */
#include "port.h"

void port_tick(port_state_t *st)
{
    /* Placeholder step until the control core exists (ctl_step goes here): exercises the
     * fixed-point library on a test angle advancing by 1/1000 turn per tick. */
    st->angle += FIX_BANG_RATIO(1, 1000);
    fix_sincos(st->angle, &st->sin_q30, &st->cos_q30);
    st->heading = fix_atan2(st->sin_q30, st->cos_q30);
    st->radius_q24 = fix_hypot(fix_mul(FIX_Q24_RATIO(33, 100), st->cos_q30, 30),
                               fix_mul(FIX_Q24_RATIO(33, 100), st->sin_q30, 30));
}
