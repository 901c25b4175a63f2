"""Workpiece geometry the runner needs: the outline, the start pose beside it, the contour length.

The paper's pieces are read from the plant's files (sim/models/workpieces/<X>.wp, key = value);
a user outline comes from the scenario.  The plant owns contact geometry; here only:
  - start pose (when the scenario has no [start]): on the ray from the workpiece centre toward
    the robot base, STANDOFF_M outside the surface it meets, approaching along that face's inward
    normal (so the guarded move meets a face, not a corner);
  - the length of the ball-centre path around the contour (for `laps`): for a simple outline with
    fillets f and exterior angles a_i, P = sum(edges) - sum(2 f tan(|a_i|/2)) + sum(f |a_i|), and
    the curve offset by the ball radius r adds 2 pi r (valid while concave radii >= r).
"""
from __future__ import annotations

import math
import os

from hil import kvfile

from .params import ROOT

WP_DIR = os.path.join(ROOT, "sim", "models", "workpieces")
BALL_RADIUS_M = 0.004  # the paper's 8 mm ball bearing
STANDOFF_M = 0.010  # ball surface to workpiece surface at the start pose


class WorkpieceError(ValueError):
    pass


def read_wp(path: str) -> dict:
    return kvfile.as_dict(path, WorkpieceError, what="workpiece file")


def outline_of(wp: dict) -> dict:
    """{kind, points_mm | radius_mm | a_mm, b_mm, fillet_mm, x_mm, y_mm, phi_deg} of a scenario's
    workpiece (paper pieces from their .wp file, with the scenario's pose if it gives one)."""
    if wp.get("outline"):
        return dict(wp["outline"], x_mm=wp["x_mm"], y_mm=wp["y_mm"], phi_deg=wp["phi_deg"] or 0.0)
    if wp.get("name") is None:
        raise WorkpieceError("an MJCF workpiece has no outline the runner can read; give [start] and task.length_mm")
    path = os.path.join(WP_DIR, f"{wp['name']}.wp")
    d = read_wp(path)
    try:
        x, y, phi = (float(v) for v in d["pose"].split())
        o = {"kind": d["shape"], "x_mm": x, "y_mm": y, "phi_deg": phi,
             "fillet_mm": float(d.get("fillet_mm", 0))}
        if o["kind"] == "polygon":
            o["points_mm"] = [[float(c) for c in p.split()] for p in d["points_mm"].split(";")]
        elif o["kind"] == "circle":
            o["radius_mm"] = float(d["radius_mm"])
        elif o["kind"] == "ellipse":
            o["a_mm"], o["b_mm"] = float(d["a_mm"]), float(d["b_mm"])
        else:
            raise WorkpieceError(f"{path}: shape = {o['kind']!r}: the runner reads polygon, circle, ellipse")
    except (KeyError, ValueError) as e:
        raise WorkpieceError(f"{path}: cannot read the outline ({e})") from None
    if wp.get("x_mm") is not None:
        o.update(x_mm=wp["x_mm"], y_mm=wp["y_mm"], phi_deg=wp["phi_deg"] or 0.0)
    return o


def _world_points(o: dict) -> list[tuple[float, float]]:
    c, s = math.cos(math.radians(o["phi_deg"])), math.sin(math.radians(o["phi_deg"]))
    if o["kind"] == "polygon":
        pts = o["points_mm"]
    elif o["kind"] == "circle":
        pts = [[o["radius_mm"] * math.cos(a), o["radius_mm"] * math.sin(a)]
               for a in (2 * math.pi * i / 720 for i in range(720))]
    else:
        pts = [[o["a_mm"] * math.cos(a), o["b_mm"] * math.sin(a)]
               for a in (2 * math.pi * i / 720 for i in range(720))]
    return [(o["x_mm"] + c * x - s * y, o["y_mm"] + s * x + c * y) for x, y in pts]


def outline_world_m(o: dict) -> list[tuple[float, float]]:
    return [(x / 1000.0, y / 1000.0) for x, y in _world_points(o)]


def start_pose(o: dict) -> tuple[float, float, float]:
    """(x_mm, y_mm, approach_deg) beside the outline, facing the robot base (module doc)."""
    if o["kind"] == "circle":  # exact: the normal is radial
        cx, cy = o["x_mm"], o["y_mm"]
        r = math.hypot(cx, cy)
        if r < 1.0:
            raise WorkpieceError("the workpiece centre is at the robot base; give [start]")
        d = o["radius_mm"] + (BALL_RADIUS_M + STANDOFF_M) * 1000.0
        return cx - d * cx / r, cy - d * cy / r, math.degrees(math.atan2(cy, cx))
    pts = _world_points(o)
    # area centroid of the outline (shoelace)
    a2 = sum(pts[i - 1][0] * pts[i][1] - pts[i][0] * pts[i - 1][1] for i in range(len(pts)))
    if abs(a2) < 1e-9:
        raise WorkpieceError("the workpiece outline has no area; give [start]")
    cx = sum((pts[i - 1][0] + pts[i][0]) * (pts[i - 1][0] * pts[i][1] - pts[i][0] * pts[i - 1][1])
             for i in range(len(pts))) / (3 * a2)
    cy = sum((pts[i - 1][1] + pts[i][1]) * (pts[i - 1][0] * pts[i][1] - pts[i][0] * pts[i - 1][1])
             for i in range(len(pts))) / (3 * a2)
    r = math.hypot(cx, cy)
    if r < 1.0:
        raise WorkpieceError("the workpiece centre is at the robot base; give [start]")
    u = (-cx / r, -cy / r)
    best = None
    for i in range(len(pts)):
        a, b = pts[i], pts[(i + 1) % len(pts)]
        e = (b[0] - a[0], b[1] - a[1])
        ac = (a[0] - cx, a[1] - cy)
        den = u[0] * e[1] - u[1] * e[0]
        if abs(den) < 1e-12:
            continue
        t = (ac[0] * e[1] - ac[1] * e[0]) / den
        sg = (ac[0] * u[1] - ac[1] * u[0]) / den
        if t > 0 and 0 <= sg <= 1 and (best is None or t < best[0]):
            ln = math.hypot(*e)
            n = (e[1] / ln, -e[0] / ln)
            if n[0] * u[0] + n[1] * u[1] < 0:
                n = (-n[0], -n[1])
            best = (t, (cx + t * u[0], cy + t * u[1]), n)
    if best is None:
        raise WorkpieceError("the ray from the workpiece centre to the base does not cross its outline; give [start]")
    _, p, n = best
    d = (BALL_RADIUS_M + STANDOFF_M) * 1000.0
    return p[0] + d * n[0], p[1] + d * n[1], math.degrees(math.atan2(-n[1], -n[0]))


def path_length_m(o: dict) -> float:
    """Length of the ball-centre path once around the outline [m] (module doc)."""
    if o["kind"] == "circle":
        return 2 * math.pi * (o["radius_mm"] / 1000.0 + BALL_RADIUS_M)
    if o["kind"] == "ellipse":
        a, b = o["a_mm"] / 1000.0, o["b_mm"] / 1000.0
        h = ((a - b) / (a + b)) ** 2  # Ramanujan
        return math.pi * (a + b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h))) + 2 * math.pi * BALL_RADIUS_M
    pts = [(x / 1000.0, y / 1000.0) for x, y in o["points_mm"]]
    f = o.get("fillet_mm", 0.0) / 1000.0
    n = len(pts)
    total = 0.0
    for i in range(n):
        a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
        total += math.hypot(c[0] - b[0], c[1] - b[1])
        h1 = math.atan2(b[1] - a[1], b[0] - a[0])
        h2 = math.atan2(c[1] - b[1], c[0] - b[0])
        turn = abs((h2 - h1 + math.pi) % (2 * math.pi) - math.pi)
        total += f * turn - 2 * f * math.tan(turn / 2)
    return total + 2 * math.pi * BALL_RADIUS_M
