/*
 * ret.h — the retracing return (issue 15 item 4, issue 18): after a contour, whole or partial,
 * the probe goes back to the start pose along the path it came by, offset outward, never
 * through the workpiece.
 *
 * Recording (every tick of the approach's guarded move and of tracking, ret_record): the probe
 * position p offset outward along the contact normal n, o = p − clear · n, is laid as a
 * waypoint whenever it is ret_step (arc length) past the last one, as its joint angles (IK,
 * the configured elbow; a point out of reach or outside the workspace limits is skipped and
 * counted) with its Cartesian position and the arc length of the offset path up to it. The
 * first waypoint is the start pose itself (ret_path_start at START). In the first approach the
 * points within `clear` of its start are not laid (their offset lies behind the start pose).
 * The buffer holds RET_PATH_MAX waypoints; when full every other one is dropped (the start
 * pose and the newest are kept) and the step doubles: the whole path is always kept, bounded,
 * no heap. The thinning's copies are spread over the following ret_record calls,
 * RET_HALVE_CHUNK waypoints a call, and finished at once by ret_begin (ret.c).
 *
 * The return (ret_begin at the RETURN phase's first tick, then ret_ref each tick): after the
 * retract (which leaves along −n by ret_dist ≥ clear) the reference runs from the arm's pose to
 * the newest waypoint, stopping there (that leg runs towards the part: turning into the path at
 * speed let the arm overshoot towards it by 0.7 mm on the plant), then back through the
 * waypoints to the start pose; at an even speed (ramp ret_acc up to ret_vmax, down so as to stop
 * at the start pose). Between waypoints the
 * joint angles are interpolated linearly (waypoints 1–2 mm apart: the deviation from the
 * Cartesian chord is far below a micrometre). One shortcut: if an earlier waypoint lies within
 * `clear` of the newest one (a full lap ends where it started), the reference goes straight to
 * the earliest such one. Why a chord between two points each `clear` off the part cannot cross
 * it when it is shorter than 2·clear: a crossing point would be on the part, within half the
 * chord of one end. The same bound keeps every recorded chord outside: ret_step < 2·clear.
 *
 * Where it does not hold: `clear` is an offset from the traced ball centre along the normal;
 * in a concave corner of opening α the offset point comes closer to the other wall by
 * clear · cos α, so clear must stay below the ball radius minus the indentation at the contact
 * force (docs/controller.md, Return).
 *
 * Scaling and overflow: positions and lengths Q7.24 m (|x| < 128 m, arc length saturates at
 * 2^31 − 1 LSB = 128 m); speeds Q7.24 m/s; the interpolation fraction Q30 from one 64-bit
 * division per segment (at most one segment change per tick: ds = v·dt ≤ 0.1 mm < ret_step);
 * joint slopes Q24 rad/m. No float, no heap, bounded loops (the halving: RET_PATH_MAX / 2; the
 * shortcut search at ret_begin: RET_PATH_MAX).
 */
#ifndef SCARA_RET_H
#define SCARA_RET_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"
#include "kin.h"

#define RET_PATH_MAX 256u  /* waypoints (20 bytes each) */
#define RET_HALVE_CHUNK 8u /* waypoints the pending halving moves per ret_record (ret.c) */

typedef struct {
    q24_t clear;      /* offset outward from the traced path [m] */
    q24_t step;       /* arc length between waypoints at the start [m] (< 2 · clear) */
    q24_t vmax;       /* speed along the path [m/s] */
    q24_t dv;         /* speed change per tick [m/s] = ret_acc · dt */
    q16_t acc;        /* [m/s²] */
    uint32_t dt_q32;  /* tick [s] Q0.32 */
    int32_t elbow;    /* ±1 (kin_ik) */
    kin_config_t kin; /* link lengths, singularity margin */
    int32_t q_min[2]; /* workspace, signed binary angles (the supervisor's) */
    int32_t q_max[2];
} ret_config_t;

typedef struct {
    bang_t q[2]; /* joint angles of the offset point */
    q24_t x, y;  /* the offset point [m] */
    q24_t s;     /* arc length of the offset path from the start pose [m] */
} ret_point_t;

typedef struct {
    ret_point_t pt[RET_PATH_MAX]; /* pt[0] = the start pose */
    uint32_t n;                   /* waypoints held (≥ 1 after ret_path_start) */
    q24_t step;                   /* current recording step [m] */
    uint32_t skipped;             /* offset points out of reach / the workspace, not laid */
    uint32_t halvings;            /* times the buffer was thinned */
    uint32_t compact;             /* the pending halving's next pt[k] = pt[2k] (0: none) */
    ret_point_t compact_newest;   /* the newest waypoint before it, for pt[RET_PATH_MAX / 2] */
    /* the return */
    bang_t from_q[2];    /* start of the current segment */
    int32_t seg_dq[2];   /* its joint travel, signed binary angle */
    q24_t seg_g[2];      /* its joint slope [rad/m] Q7.24 */
    q24_t seg_len;       /* its length [m] (≥ 1 LSB) */
    int64_t seg_inv;     /* round(2^54 / seg_len) */
    q24_t u;             /* distance into the segment [m] */
    uint32_t target;     /* waypoint index the segment ends at */
    uint32_t shortcut;   /* after the newest waypoint, go on from this one (= n − 2: none) */
    q24_t shortcut_len;  /* chord newest → shortcut [m] */
    bool first;          /* in the first segment (retract's end → newest waypoint) */
    q24_t v;             /* speed along the path [m/s] */
    bool done;           /* the reference is at the start pose */
    uint32_t done_ticks; /* ticks of ret_ref since done */
} ret_state_t;

/* The start pose (joint angles q, tip x, y) as waypoint 0; clears the path. */
void ret_path_start(const ret_config_t *cfg, ret_state_t *st, const bang_t q[2], q24_t x, q24_t y);

/*
 * ret_record: this tick's probe position (x, y) [m] and contact normal n = (cn, sn) Q30; lays a
 * waypoint at o = p − clear·n when its distance to the last one reaches the step. Returns true
 * if one was laid. Cost: a squared distance each tick; per waypoint one hypot and one IK.
 */
bool ret_record(const ret_config_t *cfg, ret_state_t *st, q24_t x, q24_t y, q30_t cn, q30_t sn);

/*
 * ret_begin: plan the return from the arm's joint angles q at tip (x, y): first segment to the
 * newest waypoint, the shortcut search. With only the start pose recorded, straight to it.
 */
void ret_begin(const ret_config_t *cfg, ret_state_t *st, const bang_t q[2], q24_t x, q24_t y);

/*
 * ret_ref: advance the reference one tick; q_ref (binary angles) and q̇_ref [rad/s] Q7.24.
 * Once at the start pose: q_ref = its angles, q̇_ref = 0, done (done_ticks counts on).
 */
void ret_ref(const ret_config_t *cfg, ret_state_t *st, bang_t q_ref[2], int32_t qd_ref[2]);

/* Length of the path ret_begin planned that is still ahead of the reference [m]. */
q24_t ret_remaining(const ret_state_t *st);

#endif /* SCARA_RET_H */
