/* ctl_telem.c — the status bits and the telemetry record of one tick (ctl_telemetry_t), from
 * the tick's terms (ctl_tick_t) and the state after the actuation. The book modes' terms (md)
 * are written by their step directly (law_book.c). */
#include "ctl.h"

#include "ctl_law.h"

void ctl_telem_fill(const ctl_state_t *st, const ctl_tick_t *t, ctl_outputs_t *out)
{
    ctl_telemetry_t *tm = &out->tm;
    uint16_t status = t->status;
    if (st->tf.contact) {
        status |= CTL_ST_CONTACT;
    }
    if (st->tf.rate_limited) {
        status |= CTL_ST_THETA_LIMITED;
    }
    if (st->pid_t.sat && t->law != (uint8_t)CTL_LAW_NONE && t->law != (uint8_t)CTL_LAW_RETURN) {
        status |= CTL_ST_VPID_SAT;
    }
    if (st->pid_f.sat && st->phase == CTL_PHASE_TRACK) {
        status |= CTL_ST_FPI_SAT;
    }
    if (st->phase == CTL_PHASE_APPROACH && st->sub == 0U) {
        status |= CTL_ST_TARING;
    }
    out->status = (uint16_t)(status | st->status_latch);
    out->phase = st->phase;
    out->fault = (uint8_t)st->sup.fault;
    tm->q[0] = t->q[0];
    tm->q[1] = t->q[1];
    tm->qd[0] = t->qd[0];
    tm->qd[1] = t->qd[1];
    tm->qd_raw[0] = t->qd_raw[0];
    tm->qd_raw[1] = t->qd_raw[1];
    tm->x = t->kp.x;
    tm->y = t->kp.y;
    tm->vx = t->v[0];
    tm->vy = t->v[1];
    tm->fx = t->f[0];
    tm->fy = t->f[1];
    tm->fmag = t->fmag;
    tm->theta = st->tf.theta;
    tm->theta_r = t->theta_r;
    tm->ft = t->ft;
    tm->fn = t->fn;
    tm->vt = t->vt;
    tm->vn = t->vn;
    tm->vt_ref = st->vt_ref;
    tm->vn_ref = t->vn_ref;
    tm->fn_ref = t->fn_ref;
    tm->fn_ilc = t->fn_ilc;
    tm->uv_p = st->pid_t.p;
    tm->uv_i = st->pid_t.i;
    tm->uv_d = st->pid_t.d;
    tm->uv = st->pid_t.u;
    tm->uf_p = st->pid_f.p;
    tm->uf_i = st->pid_f.i;
    tm->uf = st->pid_f.u;
    tm->un_vfb = t->vfb;
    tm->un_app = t->un_app;
    tm->ff_t = t->ff_t;
    tm->ff_n = t->ff_n;
    tm->u_t = t->u_t;
    tm->u_n = t->u_n;
    for (unsigned j = 0; j < 2U; j++) {
        tm->f_cmd[j] = t->fc[j];
        tm->tau_task[j] = t->tau_task[j];
        tm->tau_fric[j] = t->tau_fric[j];
        tm->tau[j] = t->tau[j];
    }
    tm->gs_t = t->s_t;
    tm->gs_n = t->s_n;
    tm->path = st->path;
    tm->reapproaches = st->reapproaches;
    tm->sub = st->sub;
    tm->fault_joint = st->sup.joint;
    tm->fault_value = st->sup.value;
    tm->fault_tick = st->sup.tick_fault;
    tm->mode = st->mode;
    tm->q_ref[0] = t->q_ref[0];
    tm->q_ref[1] = t->q_ref[1];
    tm->qd_ref[0] = t->qd_ref[0];
    tm->qd_ref[1] = t->qd_ref[1];
    tm->exc = t->exc;
}
