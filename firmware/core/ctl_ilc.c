/* ctl_ilc.c — learn: ctl_step's side of the two learners (ilc.h, ilc_path.h): the correction
 * of the force set-point in a tracking run, the end of a run, and the merge of the ended run
 * into the tables, spread over the following ticks. */
#include "ctl.h"

#include "ctl_law.h"

q16_t ctl_ilc_correction(const ctl_config_t *cfg, ctl_state_t *st, bang_t q2, bang_t theta_r,
                         q16_t fn_meas, bool learn)
{
    if (!cfg->ilc_enable) {
        return 0;
    }
    st->ilc_run_open = true;
    if (st->phase_ticks == 0U) {
        ilc_front_reset(&st->ilc); /* (re)entering tracking: no pairing across the gap */
    }
    q16_t dfn = 0;
    if (ilc_step(&cfg->ilc, &st->ilc, q2, theta_r, fn_meas, learn, &dfn) != ILC_OK) {
        return 0; /* busy merging the previous run: no correction */
    }
    return dfn;
}

q16_t ctl_ilc_path_correction(const ctl_config_t *cfg, ctl_state_t *st, q24_t x, q24_t y,
                              q16_t fn_meas, bool learn)
{
    if (!cfg->ilc_enable) {
        return 0;
    }
    if (!st->ilc_run_open) {
        ilc_path_run_start(&st->ilc_path); /* a new run locates from the path's start */
    }
    st->ilc_run_open = true;
    q16_t dfn = 0;
    if (ilc_path_step(&cfg->ilc_path, &st->ilc_path, x, y, fn_meas, learn, &dfn) != ILC_OK) {
        return 0; /* busy merging the previous run: no correction */
    }
    return dfn;
}

bool ctl_ilc_committing(const ctl_config_t *cfg, const ctl_state_t *st)
{
    return (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) ? ilc_path_committing(&st->ilc_path)
                                                           : ilc_committing(&st->ilc);
}

/* End of a tracking run: start merging it into the tables (spread over the next ticks, from
 * the end of its return: ctl_ilc_commit). A fault before then (in the retract or the return:
 * the run is not open any more) discards the run whose merge is pending. */
void ctl_ilc_end_run(const ctl_config_t *cfg, ctl_state_t *st, bool faulted)
{
    if (cfg->ilc_enable && !st->ilc_run_open && faulted) {
        if (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
            (void)ilc_path_end_discard(&st->ilc_path);
        } else {
            (void)ilc_end_discard(&st->ilc);
        }
        return;
    }
    if (!cfg->ilc_enable || !st->ilc_run_open) {
        return;
    }
    st->ilc_run_open = false;
    if (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
        (void)ilc_path_end_begin(&cfg->ilc_path, &st->ilc_path, faulted);
        return;
    }
    (void)ilc_end_repetition_begin(&cfg->ilc, &st->ilc, faulted);
}

/* The end of the last run is merged a few slots per tick (after the actuation: the merge is
 * the tick's slack, never in the way of the duty), in any phase but the retract and the return:
 * a run is learned only once its return has ended without a fault (a fault there discards it,
 * ctl_ilc_end_run; the stored corrections are untouched until then). */
void ctl_ilc_commit(const ctl_config_t *cfg, ctl_state_t *st)
{
    if (st->phase == CTL_PHASE_RETRACT || st->phase == CTL_PHASE_RETURN) {
        return;
    }
    if (cfg->ilc_enable && cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
        if (ilc_path_committing(&st->ilc_path)) {
            (void)ilc_path_commit_step(&cfg->ilc_path, &st->ilc_path, cfg->ilc_path_commit);
        }
    } else if (cfg->ilc_enable && ilc_committing(&st->ilc)) {
        (void)ilc_commit_step(&cfg->ilc, &st->ilc, cfg->ilc_commit_slots);
    }
}
