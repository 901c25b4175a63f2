/* fric.c — friction compensation (see fric.h). */
#include "fric.h"

void fric_config_init(fric_config_t *cfg, q16_t fc, q16_t fv, q16_t eps)
{
    cfg->fc = fc;
    cfg->fv = fv;
    cfg->inv_eps = fix_div(FIX_Q16_ONE, (eps > 0) ? eps : 1, 16U);
}

q16_t fric_torque(const fric_config_t *cfg, int32_t qd_q24)
{
    int32_t r = fix_mul(qd_q24, cfg->inv_eps, 16U); /* Q24 */
    if (r > FIX_Q24_ONE) {
        r = FIX_Q24_ONE;
    } else if (r < -FIX_Q24_ONE) {
        r = -FIX_Q24_ONE;
    }
    return fix_add_sat(fix_mul(cfg->fc, r, 24U), fix_mul(cfg->fv, qd_q24, 24U));
}
