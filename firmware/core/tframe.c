/* tframe.c — task-frame estimate with gating, hysteresis, hold and rate limit (see tframe.h). */
#include "tframe.h"

void tframe_reset(tframe_state_t *st, bang_t theta0)
{
    st->theta = theta0;
    st->theta_meas = theta0;
    st->fmag = 0;
    st->contact = false;
    st->rate_limited = false;
}

bang_t tframe_step(const tframe_config_t *cfg, tframe_state_t *st, q16_t fx, q16_t fy)
{
    st->fmag = fix_hypot(fx, fy);
    if (st->contact) {
        if (st->fmag < cfg->f_off) {
            st->contact = false;
        }
    } else if (st->fmag > cfg->f_on) {
        st->contact = true;
    }
    st->rate_limited = false;
    if (st->contact) {
        st->theta_meas = fix_atan2(fy, fx);
        int32_t d = fix_bang_diff(st->theta_meas, st->theta);
        if (d > cfg->rate_max_bang) {
            d = cfg->rate_max_bang;
            st->rate_limited = true;
        } else if (d < -cfg->rate_max_bang) {
            d = -cfg->rate_max_bang;
            st->rate_limited = true;
        }
        st->theta += fix_bang_from_s32(d);
    }
    return st->theta;
}
