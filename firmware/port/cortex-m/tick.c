/*
 * tick.c — the 1 kHz step of the Cortex-M4F port around the control core. Plain C11 on top of
 * firmware/core, so the host builds the same file and compares the results bit for bit
 * (tests/cross/fix_digest_host.c, tests/cross/test_cross.py).
 */
#include "port.h"

int port_init(port_state_t *st, ctl_state_t *ctl)
{
    st->ready = 0;
    st->out_hash = 2166136261U;
    st->max_steps = 0U;
    params_defaults(&st->params);
    if (ctl_config_from_params(&st->params, &st->cfg, &st->err) != 0) {
        return -1;
    }
    ctl_init(&st->cfg, ctl);
    st->ready = 1;
    return 0;
}

int port_systick_reload(uint32_t cpu_hz, int32_t tick_us, uint32_t *reload)
{
    if (tick_us <= 0) {
        return -1;
    }
    const uint64_t cycles = (uint64_t)cpu_hz * (uint64_t)(uint32_t)tick_us;
    if (cycles % 1000000U != 0U) {
        return -1; /* not a whole number of cycles: the period would drift from tick_us */
    }
    const uint64_t n = cycles / 1000000U;
    if (n < 2U || n > 0x1000000U) {
        return -1; /* SysTick counts 24 bits: RVR = n - 1 in 1 .. 0xFFFFFF */
    }
    *reload = (uint32_t)(n - 1U);
    return 0;
}

static uint32_t fnv32(uint32_t h, uint32_t v)
{
    for (unsigned i = 0; i < 4U; ++i) {
        h ^= (v >> (8U * i)) & 0xFFU;
        h *= 16777619U;
    }
    return h;
}

void port_tick(port_state_t *st, ctl_state_t *ctl)
{
    if (!st->ready) {
        return;
    }
    /* no I/O drivers yet: nothing fresh, drives not ready, no command (see port.h) */
    ctl_inputs_t in = {0};
    in.tick = st->tick;
    ctl_step(&st->cfg, ctl, &in, &st->out);
    st->max_steps++;

    const ctl_outputs_t *o = &st->out;
    uint32_t h = st->out_hash;
    h = fnv32(h, (uint32_t)(uint16_t)o->duty[0] | ((uint32_t)(uint16_t)o->duty[1] << 16));
    h = fnv32(h,
              (uint32_t)o->drive_enable | ((uint32_t)o->phase << 8) | ((uint32_t)o->fault << 16));
    h = fnv32(h, o->status);
    h = fnv32(h, o->tm.q[0]);
    h = fnv32(h, o->tm.q[1]);
    h = fnv32(h, (uint32_t)o->tm.x);
    h = fnv32(h, (uint32_t)o->tm.y);
    h = fnv32(h, (uint32_t)o->tm.fx);
    h = fnv32(h, (uint32_t)o->tm.fy);
    h = fnv32(h, o->tm.theta);
    h = fnv32(h, (uint32_t)o->tm.tau[0]);
    h = fnv32(h, (uint32_t)o->tm.tau[1]);
    h = fnv32(h, (uint32_t)o->tm.fault_value);
    h = fnv32(h, o->tm.fault_tick);
    st->out_hash = h;
}
