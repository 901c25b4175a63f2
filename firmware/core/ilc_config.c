/*
 * ilc_config.c — the check of the paper's ILC configuration (ilc_config_check, ilc.h): each
 * field against its range, the first one out named. Split from ilc.c (the core's 500-line rule).
 */
#include "ilc.h"

#define Q16_ONE 65536u

static ilc_status_t range_err(ilc_cfg_error_t *err, const char *field, int64_t v, int64_t lo,
                              int64_t hi)
{
    if (err != NULL) {
        err->field = field;
        err->value = v;
        err->min = lo;
        err->max = hi;
    }
    return ILC_ERR_RANGE;
}

ilc_status_t ilc_config_check(const ilc_config_t *cfg, ilc_cfg_error_t *err)
{
    if (err != NULL) {
        err->field = NULL;
        err->value = 0;
        err->min = 0;
        err->max = 0;
    }
    if (cfg == NULL) {
        return ILC_ERR_NULL;
    }
    if (cfg->gain < 0 || cfg->gain > 2 * FIX_Q16_ONE) {
        return range_err(err, "gain", cfg->gain, 0, (int64_t)2 * FIX_Q16_ONE);
    }
    if (cfg->lambda < 0 || cfg->lambda > (int32_t)Q16_ONE) {
        return range_err(err, "lambda", cfg->lambda, 0, (int64_t)Q16_ONE);
    }
    if (cfg->n1 < 1u || cfg->n1 > ILC_N1_MAX) {
        return range_err(err, "n1", cfg->n1, 1, ILC_N1_MAX);
    }
    if (cfg->n2 < ILC_N2_MIN || cfg->n2 > ILC_N2_MAX) {
        return range_err(err, "n2", cfg->n2, ILC_N2_MIN, ILC_N2_MAX);
    }
    /* q2_max must exceed q2_min by at least one binary-angle LSB per interval */
    if ((int64_t)cfg->q2_max - (int64_t)cfg->q2_min < (int64_t)cfg->n1) {
        return range_err(err, "q2_max", cfg->q2_max, (int64_t)cfg->q2_min + cfg->n1, INT32_MAX);
    }
    if (cfg->fn_nominal <= 0 || cfg->fn_nominal > 1000 * FIX_Q16_ONE) {
        return range_err(err, "fn_nominal", cfg->fn_nominal, 1, (int64_t)1000 * FIX_Q16_ONE);
    }
    if (cfg->fn_contact_min < 0 || cfg->fn_contact_min > cfg->fn_nominal) {
        return range_err(err, "fn_contact_min", cfg->fn_contact_min, 0, cfg->fn_nominal);
    }
    if (cfg->corr_limit <= 0 || cfg->corr_limit > 100 * FIX_Q16_ONE) {
        return range_err(err, "corr_limit", cfg->corr_limit, 1, (int64_t)100 * FIX_Q16_ONE);
    }
    if (cfg->link1_m <= 0) {
        return range_err(err, "link1_m", cfg->link1_m, 1, INT32_MAX);
    }
    if (cfg->link2_m <= 0) {
        return range_err(err, "link2_m", cfg->link2_m, 1, INT32_MAX);
    }
    if (cfg->lead > ILC_LEAD_MAX) {
        return range_err(err, "lead", cfg->lead, 0, ILC_LEAD_MAX);
    }
    if (cfg->qf_len > ILC_QF_MAX) {
        return range_err(err, "qf_len", cfg->qf_len, 0, ILC_QF_MAX);
    }
    return ILC_OK;
}
