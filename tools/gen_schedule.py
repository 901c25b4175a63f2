#!/usr/bin/env python3
"""gen_schedule.py — the gain-schedule table of the firmware, generated from the arm model.

For a planar SCARA, the Cartesian inertia seen along a unit direction u at angle phi from link 1,
    m(q2, phi) = 1 / (u^T J(q2) M(q2)^-1 J(q2)^T u)      (J, u in the frame of link 1),
depends only on (q2, phi) (paper-notes §6.1). The firmware scales the tangential velocity PID
gains by m_t/m_ref and the normal velocity feedback k_v,fb by sqrt(m_n/m_ref) (firmware/core/
gsched.h). m_ref is the mean of m over phi at q2 = 90 deg.

Model sources, in order: sim/models/scara.xml (bodies link1, link2, probe: <inertial> pos, mass,
diaginertia; link2 pos x = l1; probe pos x = l2), sim/models/plant.cfg (jN.rotor_inertia,
jN.gear_ratio), then firmware/params/arm.cfg for anything not found. The header says which.

Writes a C header with `static const` tables (included by firmware/core/gsched.c only).
Usage: gen_schedule.py --out FILE [--mjcf F] [--plant-cfg F] [--arm F] [--n-q2 32] [--n-phi 32]
       [--summary]   (print m_ref and the ranges, for docs/controller.md)
Standard library only.
"""
import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET
import zlib

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from hil import kvfile  # noqa: E402  (the one key = value reader; standard library only)

Q16 = 65536
RATIO_MIN, RATIO_MAX = 0.25, 4.0  # beyond 4x the loops would excite the drive elasticity


class ModelError(Exception):
    pass


def read_kv(path):
    """key -> float (or the text where it is not a number) of a key = value file (hil/kvfile.py)."""
    vals = {}
    for kv in kvfile.read(path, ModelError):
        try:
            vals[kv.key] = float(kv.value)
        except ValueError:
            vals[kv.key] = kv.value
    return vals


def floats(text, n, where):
    try:
        v = [float(x) for x in text.split()]
    except ValueError:
        raise ModelError(f"{where}: '{text}' is not a list of numbers")
    if len(v) != n:
        raise ModelError(f"{where}: '{text}' has {len(v)} numbers, expected {n}")
    return v


def read_mjcf(path):
    """Masses, COMs, inertias and link lengths from the SCARA MJCF (see scara.xml's comment)."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise ModelError(f"{path}: {e}")
    bodies = {b.get("name"): b for b in root.iter("body")}
    out = {}
    for name in ("link1", "link2", "probe"):
        b = bodies.get(name)
        if b is None:
            raise ModelError(f"{path}: no body named '{name}'")
        inert = b.find("inertial")
        if inert is None:
            raise ModelError(f"{path}: body '{name}' has no <inertial>")
        where = f"{path}: body '{name}' <inertial>"
        pos = floats(inert.get("pos", "0 0 0"), 3, where + " pos")
        out[name + ".mass"] = float(inert.get("mass"))
        out[name + ".com_x"], out[name + ".com_y"] = pos[0], pos[1]
        if inert.get("diaginertia") is not None:
            out[name + ".izz"] = floats(inert.get("diaginertia"), 3, where + " diaginertia")[2]
        elif inert.get("fullinertia") is not None:
            out[name + ".izz"] = floats(inert.get("fullinertia"), 6, where + " fullinertia")[2]
        else:
            raise ModelError(f"{where}: needs diaginertia or fullinertia")
    out["l1"] = floats(bodies["link2"].get("pos", "0 0 0"), 3, f"{path}: body link2 pos")[0]
    out["probe.pos_x"] = floats(bodies["probe"].get("pos", "0 0 0"), 3, f"{path}: body probe pos")[0]
    out["l2"] = out["probe.pos_x"]
    return out


def model(args):
    src = {}
    vals = {}
    arm = read_kv(args.arm) if args.arm and os.path.exists(args.arm) else {}
    mj = {}
    if args.mjcf and os.path.exists(args.mjcf):
        mj = read_mjcf(args.mjcf)
    pc = read_kv(args.plant_cfg) if args.plant_cfg and os.path.exists(args.plant_cfg) else {}
    keys = ["l1", "l2", "link1.mass", "link1.com_x", "link1.com_y", "link1.izz", "link2.mass",
            "link2.com_x", "link2.com_y", "link2.izz", "probe.mass", "probe.izz",
            "j1.rotor_inertia", "j1.gear_ratio", "j2.rotor_inertia", "j2.gear_ratio"]
    for k in keys:
        for name, d in ((args.mjcf, mj), (args.plant_cfg, pc), (args.arm, arm)):
            if k in d and isinstance(d[k], float):
                vals[k] = d[k]
                src[k] = name
                break
        else:
            raise ModelError(f"arm model: no value for '{k}' in {args.mjcf}, {args.plant_cfg} or {args.arm}")
        if not math.isfinite(vals[k]) or (vals[k] < 0 and not k.endswith(("com_x", "com_y"))):
            raise ModelError(f"{src[k]}: {k} = {vals[k]}: expected a finite value >= 0")
    if vals["l1"] <= 0 or vals["l2"] <= 0:
        raise ModelError("arm model: link lengths must be > 0")
    # the probe sits at the tip of link 2 (x = l2; its COM offset in z does not matter)
    vals["probe.com_x"] = vals["l2"] + (mj.get("probe.com_x", 0.0) if mj else 0.0)
    vals["probe.com_y"] = mj.get("probe.com_y", 0.0) if mj else 0.0
    return vals, src


def mass_matrix(v, q2):
    c2, s2 = math.cos(q2), math.sin(q2)
    m1 = v["link1.mass"]
    i1o = v["link1.izz"] + m1 * (v["link1.com_x"] ** 2 + v["link1.com_y"] ** 2)
    # link 2 and the probe, rigid in the link-2 frame
    parts = [(v["link2.mass"], v["link2.com_x"], v["link2.com_y"], v["link2.izz"]),
             (v["probe.mass"], v["probe.com_x"], v["probe.com_y"], v["probe.izz"])]
    m2 = sum(p[0] for p in parts)
    cx = sum(p[0] * p[1] for p in parts) / m2
    cy = sum(p[0] * p[2] for p in parts) / m2
    i2o = sum(p[3] + p[0] * (p[1] ** 2 + p[2] ** 2) for p in parts)
    l1 = v["l1"]
    h = m2 * l1 * (cx * c2 - cy * s2)
    jr1 = v["j1.rotor_inertia"] * v["j1.gear_ratio"] ** 2
    jr2 = v["j2.rotor_inertia"] * v["j2.gear_ratio"] ** 2
    return [[i1o + i2o + m2 * l1 * l1 + 2 * h + jr1, i2o + h], [i2o + h, i2o + jr2]]


def apparent_mass(v, q2, phi):
    l1, l2 = v["l1"], v["l2"]
    c2, s2 = math.cos(q2), math.sin(q2)
    j = [[-l2 * s2, -l2 * s2], [l1 + l2 * c2, l2 * c2]]
    m = mass_matrix(v, q2)
    det = m[0][0] * m[1][1] - m[0][1] * m[1][0]
    mi = [[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]]
    u = (math.cos(phi), math.sin(phi))
    w = [j[0][0] * u[0] + j[1][0] * u[1], j[0][1] * u[0] + j[1][1] * u[1]]  # J^T u
    mob = w[0] * (mi[0][0] * w[0] + mi[0][1] * w[1]) + w[1] * (mi[1][0] * w[0] + mi[1][1] * w[1])
    return math.inf if mob <= 1e-300 else 1.0 / mob


def build(v, n_q2, n_phi):
    m_ref = sum(apparent_mass(v, math.pi / 2, 2 * math.pi * k / n_phi) for k in range(n_phi)) / n_phi
    tab = []
    for i in range(n_q2 + 1):
        q2 = math.pi * i / n_q2
        row = []
        for k in range(n_phi):
            r = apparent_mass(v, q2, 2 * math.pi * k / n_phi) / m_ref
            r = min(max(r, RATIO_MIN), RATIO_MAX)
            row.append((int(round(r * Q16)), int(round(math.sqrt(r) * Q16))))
        tab.append(row)
    return m_ref, tab


def main(argv):
    ap = argparse.ArgumentParser(description="Generate the gain-schedule table from the arm model.")
    ap.add_argument("--out", help="header to write ($(BUILD)/gen/gsched_table.h)")
    ap.add_argument("--mjcf", default="sim/models/scara.xml")
    ap.add_argument("--plant-cfg", default="sim/models/plant.cfg")
    ap.add_argument("--arm", default="firmware/params/arm.cfg")
    ap.add_argument("--n-q2", type=int, default=32)
    ap.add_argument("--n-phi", type=int, default=32)
    ap.add_argument("--summary", action="store_true")
    args = ap.parse_args(argv)
    for name, n in (("--n-q2", args.n_q2), ("--n-phi", args.n_phi)):
        if n < 2 or n > 1024 or n & (n - 1):
            print(f"gen_schedule.py: {name} {n}: expected a power of two in 2..1024", file=sys.stderr)
            return 2
    if not args.out and not args.summary:
        ap.print_usage(sys.stderr)
        print("gen_schedule.py: nothing to do (give --out or --summary)", file=sys.stderr)
        return 2
    try:
        v, src = model(args)
    except ModelError as e:
        print(f"gen_schedule.py: {e}", file=sys.stderr)
        return 1
    m_ref, tab = build(v, args.n_q2, args.n_phi)
    flat = [x for row in tab for cell in row for x in cell]
    tid = zlib.crc32(",".join(str(x) for x in flat).encode()) & 0xFFFFFFFF
    if args.summary:
        print(f"m_ref = {m_ref:.4f} kg (mean apparent mass over phi at q2 = 90 deg)")
        for k in sorted(src):
            print(f"  {k} = {v[k]:g}  ({src[k]})")
        for deg in (10, 30, 60, 90, 120, 150, 165):
            ms = [apparent_mass(v, math.radians(deg), 2 * math.pi * k / 360) for k in range(360)]
            print(f"  q2 = {deg:3d} deg: m over phi {min(ms):7.3f} .. {max(ms):9.3f} kg, "
                  f"ratio {min(ms) / m_ref:6.3f} .. {max(ms) / m_ref:7.3f}")
    if args.out:
        lines = [
            "/* gsched_table.h — GENERATED by tools/gen_schedule.py from the arm model. Do not edit.",
            " * Included by firmware/core/gsched.c only.",
            f" * m_ref = {m_ref:.6f} kg (mean apparent mass over phi at q2 = 90 deg).",
            " * Model values and their sources:"]
        for k in sorted(src):
            lines.append(f" *   {k} = {v[k]:g} ({src[k]})")
        lines += [
            " * Entries: {m/m_ref, sqrt(m/m_ref)} in Q15.16, clamped to [1/4, 4];",
            " * gs_table[i][j]: q2 = i * 180 deg / GS_N_Q2, phi = j * 360 deg / GS_N_PHI. */",
            "#ifndef SCARA_GSCHED_TABLE_H", "#define SCARA_GSCHED_TABLE_H", "#include <stdint.h>",
            f"#define GS_N_Q2 {args.n_q2}", f"#define GS_N_PHI {args.n_phi}",
            f"#define GS_Q2_SHIFT {31 - int(math.log2(args.n_q2))}",
            f"#define GS_PHI_SHIFT {32 - int(math.log2(args.n_phi))}",
            f"#define GS_TABLE_ID 0x{tid:08X}U",
            f"#define GS_M_REF_MG {int(round(m_ref * 1e6))} /* m_ref in mg */",
            "static const int32_t gs_table[GS_N_Q2 + 1][GS_N_PHI][2] = {"]
        for i, row in enumerate(tab):
            cells = ", ".join(f"{{{a}, {b}}}" for a, b in row)
            lines.append(f"    {{{cells}}}, /* q2 = {180.0 * i / args.n_q2:.3f} deg */")
        lines += ["};", "#endif /* SCARA_GSCHED_TABLE_H */", ""]
        text = "\n".join(lines)
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        try:
            with open(args.out, encoding="utf-8") as f:
                if f.read() == text:
                    return 0
        except OSError:
            pass
        with open(args.out + ".tmp", "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(args.out + ".tmp", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
