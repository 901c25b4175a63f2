#!/usr/bin/env python3
"""gen_model.py — derive the firmware's dynamics constants πA…πF from the plant's arm model.

The controller's model of the arm (firmware/core/dyn.h) and the plant (sim/) must not drift
apart, so the constants are computed by the build from the plant's own files:

  --mjcf FILE          the SCARA MJCF (sim/models/scara.xml): bodies' <inertial> (mass, pos,
                       quat, diaginertia / fullinertia), body pos/quat/euler/axisangle, joint
                       pos/axis/armature/damping (with <default> classes);
  --plant-source FILE  the plant's parameter table (sim/params.cc): the defaults of
                       j1./j2.gear_ratio, rotor_inertia, viscous (the rotor and the Harmonic
                       Drive are drive parameters there, not MJCF armature), read from the
                       DRIVE(...) rows by the names of the DRIVE macro's parameters;
  --plant-params FILE  optional plant parameter file (key = value, as the plant loads) whose
                       j*.gear_ratio / rotor_inertia / viscous override the defaults;
  --out FILE           the generated header (dyn_model_gen.h): Q7.24 constants and
                       dyn_model_default() / dyn_model_l2();
  --print              also print the constants in SI units.

Model (book App. B (B.27)–(B.30), joints re-indexed to 1–2; docs/modes.md §2):
  link 1 = the subtree of joint 1's body minus joint 2's subtree, link 2 = joint 2's subtree
  (link 2, probe, …: everything rigidly fixed to it);
  πA = Izz(link 1 about axis 1) + m2 l1² + armature1 + k_r1² I_rotor1
  πB = Izz(link 2 about axis 2),  πC = m2 c2x,  πD = m2 c2y  (c2 = link-2 COM in joint-2 frame)
  πE = armature2 + k_r2² I_rotor2,  πEk = 0 (the plant's rotors are not carried by link 1)
  πF_j = joint damping_j + viscous_j
  l1 = joint-2 axis in the joint-1 frame (must lie on its x axis), l2 = tip site in the joint-2
  frame (must lie on its x axis).  Gravity: the joint axes must be vertical (+z), so g(q) ≡ 0.

Standard library only. Usage errors: stderr, exit 2. A bad model gets an error naming the
file, the element (and line where known) and what was expected; nothing is written.
"""
import argparse
import math
import os
import re
import sys
import xml.etree.ElementTree as ET


class ModelError(Exception):
    pass


# ---- small 3-D helpers (lists, no numpy) --------------------------------------------------------
def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def ident():
    return [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]


def quat_to_mat(q, where):
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n < 1e-12:
        raise ModelError(f"{where}: quat {q} has zero norm")
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def axis_angle_mat(axis, ang, where):
    n = math.sqrt(sum(a * a for a in axis))
    if n < 1e-12:
        raise ModelError(f"{where}: axisangle axis has zero norm")
    s = math.sin(ang / 2)
    return quat_to_mat([math.cos(ang / 2)] + [a / n * s for a in axis], where)


class Mjcf:
    """A parsed MJCF (made by load_mjcf_with_lines)."""

    def where(self, el):
        return f"{self.path}:{self.lines.get(id(el), '?')}: <{el.tag}{(' name=' + repr(el.get('name'))) if el.get('name') else ''}>"

    def _read_defaults(self, el, parent):
        name = el.get("class", "main")
        attrs = {}
        j = el.find("joint")
        if j is not None:
            attrs = dict(j.attrib)
        self.defaults[name] = (parent, attrs)
        for child in el.findall("default"):
            self._read_defaults(child, name)

    def joint_attr(self, joint, key, cls, fallback):
        if key in joint.attrib:
            return joint.get(key)
        c = joint.get("class", cls)
        while c is not None:
            if c not in self.defaults:
                raise ModelError(self.where(joint) + f": unknown default class '{c}'")
            parent, attrs = self.defaults[c]
            if key in attrs:
                return attrs[key]
            c = parent
        return fallback

    def floats(self, el, key, n, default=None):
        s = el.get(key)
        if s is None:
            if default is None:
                raise ModelError(self.where(el) + f": missing attribute '{key}'")
            return list(default)
        try:
            v = [float(t) for t in s.split()]
        except ValueError:
            raise ModelError(self.where(el) + f": {key}='{s}' is not a list of numbers")
        if len(v) != n or not all(math.isfinite(t) for t in v):
            raise ModelError(self.where(el) + f": {key}='{s}': expected {n} finite numbers")
        return v

    def frame_rot(self, el):
        """Rotation of an element's frame (body or inertial) from its attributes."""
        given = [k for k in ("quat", "euler", "axisangle", "xyaxes", "zaxis") if el.get(k) is not None]
        if len(given) > 1:
            raise ModelError(self.where(el) + f": more than one orientation attribute {given}")
        if not given:
            return ident()
        k = given[0]
        if k == "quat":
            return quat_to_mat(self.floats(el, "quat", 4), self.where(el))
        if k == "axisangle":
            v = self.floats(el, "axisangle", 4)
            ang = math.radians(v[3]) if self.angle_deg else v[3]
            return axis_angle_mat(v[:3], ang, self.where(el))
        if k == "euler":
            v = self.floats(el, "euler", 3)
            if self.angle_deg:
                v = [math.radians(t) for t in v]
            if len(self.eulerseq) != 3 or any(c not in "xyzXYZ" for c in self.eulerseq):
                raise ModelError(self.where(el) + f": eulerseq '{self.eulerseq}' not supported")
            r = ident()
            for ang, ax in zip(v, self.eulerseq):
                a = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[ax.lower()]
                m = axis_angle_mat(a, ang, self.where(el))
                # lowercase: intrinsic (post-multiply); uppercase: extrinsic (pre-multiply)
                r = mat_mul(r, m) if ax.islower() else mat_mul(m, r)
            return r
        raise ModelError(self.where(el) + f": orientation '{k}' is not supported by gen_model.py "
                         "(use quat, euler or axisangle)")


def load_mjcf_with_lines(path):
    m = Mjcf.__new__(Mjcf)
    m.path = path
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise ModelError(f"{path}: cannot read: {e.strerror}")
    import xml.parsers.expat as expat
    stack = []
    root = [None]
    lines = {}
    m.lines = lines

    def start(tag, attrs):
        el = ET.Element(tag, attrs)
        lines[id(el)] = p.CurrentLineNumber
        if stack:
            stack[-1].append(el)
        else:
            root[0] = el
        stack.append(el)

    def end(tag):
        stack.pop()

    p = expat.ParserCreate()
    p.StartElementHandler = start
    p.EndElementHandler = end
    try:
        p.Parse(data, True)
    except expat.ExpatError as e:
        raise ModelError(f"{path}:{e.lineno}: not well-formed XML: {expat.ErrorString(e.code)}")
    m.root = root[0]
    if m.root is None or m.root.tag != "mujoco":
        raise ModelError(f"{path}: root element is not <mujoco>")
    comp = m.root.find("compiler")
    m.angle_deg = True
    m.eulerseq = "xyz"
    if comp is not None:
        ang = comp.get("angle", "degree")
        if ang not in ("degree", "radian"):
            raise ModelError(m.where(comp) + f": compiler angle='{ang}', expected degree or radian")
        m.angle_deg = ang == "degree"
        m.eulerseq = comp.get("eulerseq", "xyz")
        if comp.get("inertiafromgeom") == "true":
            raise ModelError(m.where(comp) + ": inertiafromgeom='true' is not supported "
                             "(give every body an <inertial>)")
    for el in m.root.iter():
        if el.get("childclass") is not None:
            raise ModelError(m.where(el) + ": childclass is not supported by gen_model.py "
                             "(give joints an explicit class= or attributes)")
    m.defaults = {}
    top = m.root.find("default")
    if top is not None:
        m._read_defaults(top, None)
    return m


# ---- the arm -------------------------------------------------------------------------------------
def body_transform(m, body):
    pos = m.floats(body, "pos", 3, [0, 0, 0])
    return m.frame_rot(body), pos


def subtree_mass_props(m, body, rot, pos, exclude, out):
    """Accumulate (mass, first moment, inertia tensor about the frame origin) of body's subtree
    (frame given by rot, pos relative to the reference frame), skipping the subtree `exclude`."""
    if body is exclude:
        return
    inert = body.find("inertial")
    if inert is None:
        raise ModelError(m.where(body) + ": no <inertial> element (gen_model.py needs explicit "
                         "mass properties; geom-inferred inertia is not supported)")
    mass = float(m.floats(inert, "mass", 1)[0])
    if mass < 0:
        raise ModelError(m.where(inert) + f": mass {mass} < 0")
    ipos = m.floats(inert, "pos", 3)
    irot = m.frame_rot(inert)
    if inert.get("diaginertia") is not None and inert.get("fullinertia") is not None:
        raise ModelError(m.where(inert) + ": both diaginertia and fullinertia given")
    if inert.get("diaginertia") is not None:
        d = m.floats(inert, "diaginertia", 3)
        icom = [[d[0], 0, 0], [0, d[1], 0], [0, 0, d[2]]]
    elif inert.get("fullinertia") is not None:
        f = m.floats(inert, "fullinertia", 6)  # ixx iyy izz ixy ixz iyz
        icom = [[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]]
    else:
        raise ModelError(m.where(inert) + ": needs diaginertia or fullinertia")
    if any(icom[i][i] < 0 for i in range(3)):
        raise ModelError(m.where(inert) + ": negative principal inertia")
    r = mat_mul(rot, irot)
    i_ref = mat_mul(mat_mul(r, icom), transpose(r))
    c = [pos[k] + v for k, v in enumerate(mat_vec(rot, ipos))]
    # parallel axis about the reference origin (only Izz and the x, y moments matter: planar)
    out["mass"] += mass
    out["mx"] += mass * c[0]
    out["my"] += mass * c[1]
    out["izz"] += i_ref[2][2] + mass * (c[0] ** 2 + c[1] ** 2)
    for child in body.findall("body"):
        crot, cpos = body_transform(m, child)
        subtree_mass_props(m, child, mat_mul(rot, crot),
                           [pos[k] + v for k, v in enumerate(mat_vec(rot, cpos))], exclude, out)


def find_joint(m, name):
    for body in m.root.iter("body"):
        for j in body.findall("joint"):
            if j.get("name") == name:
                return body, j
    raise ModelError(f"{m.path}: no joint named '{name}'")


def path_to(m, target):
    """Chain of bodies from worldbody to target."""
    world = m.root.find("worldbody")
    if world is None:
        raise ModelError(f"{m.path}: no <worldbody>")

    stack = [(world, [])]
    while stack:  # iterative DFS
        el, chain = stack.pop()
        for b in el.findall("body"):
            c = chain + [b]
            if b is target:
                return c
            stack.append((b, c))
    raise ModelError(f"{m.path}: body not found under <worldbody>")


def chain_transform(m, chain):
    rot, pos = ident(), [0.0, 0.0, 0.0]
    for b in chain:
        brot, bpos = body_transform(m, b)
        pos = [pos[k] + v for k, v in enumerate(mat_vec(rot, bpos))]
        rot = mat_mul(rot, brot)
    return rot, pos


def joint_frame(m, body, joint, cls="main"):
    """(rot, pos) of the joint frame relative to its body; the axis must be the body's +z
    and vertical in the world (checked by the caller)."""
    jtype = m.joint_attr(joint, "type", cls, "hinge")
    if jtype != "hinge":
        raise ModelError(m.where(joint) + f": type '{jtype}', expected hinge")
    axis = [float(t) for t in m.joint_attr(joint, "axis", cls, "0 0 1").split()]
    n = math.sqrt(sum(a * a for a in axis))
    if len(axis) != 3 or n < 1e-12:
        raise ModelError(m.where(joint) + f": bad axis {axis}")
    axis = [a / n for a in axis]
    jpos = [float(t) for t in m.joint_attr(joint, "pos", cls, "0 0 0").split()]
    return axis, jpos


def derive(mjcf_path, drive, joint1="j1", joint2="j2", tip="tip"):
    m = load_mjcf_with_lines(mjcf_path)
    b1, j1 = find_joint(m, joint1)
    b2, j2 = find_joint(m, joint2)
    chain1 = path_to(m, b1)
    chain2 = path_to(m, b2)
    if b1 not in chain2 or b1 is b2:
        raise ModelError(m.where(b2) + f": joint '{joint2}' must be in a descendant body of "
                         f"joint '{joint1}'")
    r1, p1 = chain_transform(m, chain1)
    r2, p2 = chain_transform(m, chain2)
    props = {}
    for name, (b, j, rw, pw) in {"1": (b1, j1, r1, p1), "2": (b2, j2, r2, p2)}.items():
        axis, jpos = joint_frame(m, b, j)
        wa = mat_vec(rw, axis)
        if abs(wa[2] - 1.0) > 1e-9:
            raise ModelError(m.where(j) + f": axis is {[round(a, 6) for a in wa]} in the world, "
                             "expected vertical +z (a horizontal SCARA: g(q) ≡ 0)")
        if any(abs(rw[k][2]) > 1e-9 for k in range(2)):
            raise ModelError(m.where(b) + ": body frame is tilted; expected rotations about z only")
        props[name] = dict(jpos=jpos, armature=float(m.joint_attr(j, "armature", "main", "0")),
                           damping=float(m.joint_attr(j, "damping", "main", "0")))
        for key in ("armature", "damping"):
            if props[name][key] < 0:
                raise ModelError(m.where(j) + f": {key} {props[name][key]} < 0")
    # link 1 in joint-1 frame (origin at the joint-1 axis)
    o1 = [-v for v in props["1"]["jpos"]]
    l1acc = dict(mass=0.0, mx=0.0, my=0.0, izz=0.0)
    subtree_mass_props(m, b1, ident(), o1, b2, l1acc)
    # joint-2 axis in joint-1 frame: chain from b1 (exclusive) to b2
    sub = chain2[chain2.index(b1) + 1:]
    rr, pp = chain_transform(m, sub)
    j2_in_1 = [o1[k] + v for k, v in enumerate(pp)]
    j2_in_1 = [j2_in_1[k] + v for k, v in enumerate(mat_vec(rr, props["2"]["jpos"]))]
    l1 = math.hypot(j2_in_1[0], j2_in_1[1])
    if abs(j2_in_1[1]) > 1e-9 or j2_in_1[0] <= 0:
        raise ModelError(m.where(b2) + f": joint-2 axis at (x, y) = ({j2_in_1[0]:.6g}, "
                         f"{j2_in_1[1]:.6g}) in the joint-1 frame; expected on its +x axis "
                         "(the firmware's q1 is the angle of link 1)")
    # link 2 (with everything below it) in the joint-2 frame, aligned with b2 (z rotations only)
    o2 = [-v for v in props["2"]["jpos"]]
    l2acc = dict(mass=0.0, mx=0.0, my=0.0, izz=0.0)
    subtree_mass_props(m, b2, ident(), o2, None, l2acc)
    # tip site
    tip_pos = None
    stack = [(b2, ident(), o2)]
    while stack:
        b, rot, pos = stack.pop()
        for s in b.findall("site"):
            if s.get("name") == tip:
                sp = m.floats(s, "pos", 3, [0, 0, 0])
                tip_pos = [pos[k] + v for k, v in enumerate(mat_vec(rot, sp))]
        for c in b.findall("body"):
            crot, cpos = body_transform(m, c)
            stack.append((c, mat_mul(rot, crot), [pos[k] + v for k, v in enumerate(mat_vec(rot, cpos))]))
    if tip_pos is None:
        raise ModelError(f"{mjcf_path}: no site named '{tip}' below the body of joint '{joint2}'")
    if abs(tip_pos[1]) > 1e-9 or tip_pos[0] <= 0:
        raise ModelError(f"{mjcf_path}: site '{tip}' at (x, y) = ({tip_pos[0]:.6g}, "
                         f"{tip_pos[1]:.6g}) in the joint-2 frame; expected on its +x axis")
    l2 = tip_pos[0]
    # the rotor inertia seen by the joint: k_r² I_rotor (the plant's rotors sit on the base
    # side of each drive and are not carried by link 1, so there is no πE/k_r2 coupling)
    refl = [drive[j]["gear_ratio"] ** 2 * drive[j]["rotor_inertia"] for j in (0, 1)]
    pi = dict(
        l1=l1, l2=l2,
        pa=l1acc["izz"] + l2acc["mass"] * l1 * l1 + props["1"]["armature"] + refl[0],
        pb=l2acc["izz"],
        pc=l2acc["mx"],
        pd=l2acc["my"],
        pe=props["2"]["armature"] + refl[1],
        pek=0.0,
        pf1=props["1"]["damping"] + drive[0]["viscous"],
        pf2=props["2"]["damping"] + drive[1]["viscous"],
        m1=l1acc["mass"], m2=l2acc["mass"], refl1=refl[0], refl2=refl[1],
    )
    return pi


# ---- plant drive parameters ----------------------------------------------------------------------
DRIVE_KEYS = {"gear_ratio": "gear", "rotor_inertia": "jr", "viscous": "fv"}


def _split_args(s):
    return [a.strip() for a in s.split(",")]


def read_plant_source(path):
    try:
        text = open(path, encoding="utf-8").read()
    except OSError as e:
        raise ModelError(f"{path}: cannot read: {e.strerror}")
    mdef = re.search(r"#define\s+DRIVE\(([^)]*)\)", text)
    if not mdef:
        raise ModelError(f"{path}: no '#define DRIVE(...)' macro (expected the plant's drive "
                         "parameter rows, sim/params.cc)")
    names = _split_args(mdef.group(1))
    idx = {}
    for key, arg in DRIVE_KEYS.items():
        if arg not in names:
            raise ModelError(f"{path}: DRIVE macro has no parameter '{arg}' ({key}); "
                             f"parameters are {names}")
        idx[key] = names.index(arg)
    drive = [None, None]
    for mrow in re.finditer(r"^\s*DRIVE\(([^)]*)\)", text, re.M):
        args = _split_args(mrow.group(1))
        line = text.count("\n", 0, mrow.start()) + 1
        if len(args) != len(names):
            raise ModelError(f"{path}:{line}: DRIVE row has {len(args)} arguments, expected {len(names)}")
        try:
            j = int(args[0])
            vals = {k: float(args[i]) for k, i in idx.items()}
        except ValueError:
            raise ModelError(f"{path}:{line}: DRIVE row: expected numbers, got {args}")
        if j not in (0, 1):
            raise ModelError(f"{path}:{line}: DRIVE joint index {j}, expected 0 or 1")
        drive[j] = vals
    if drive[0] is None or drive[1] is None:
        raise ModelError(f"{path}: expected DRIVE rows for joints 0 and 1")
    return drive


def apply_plant_params(path, drive):
    try:
        lines = open(path, encoding="utf-8").read().splitlines()
    except OSError as e:
        raise ModelError(f"{path}: cannot read: {e.strerror}")
    for n, line in enumerate(lines, 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if "=" not in line:
            raise ModelError(f"{path}:{n}: '{line}': expected 'key = value'")
        key, val = (t.strip() for t in line.split("=", 1))
        mk = re.fullmatch(r"j([12])\.(gear_ratio|rotor_inertia|viscous)", key)
        if not mk:
            continue  # other plant parameters do not enter the rigid-body model
        try:
            v = float(val)
        except ValueError:
            raise ModelError(f"{path}:{n}: key '{key}' = '{val}': not a number")
        if not math.isfinite(v) or v < 0:
            raise ModelError(f"{path}:{n}: key '{key}' = '{val}': expected a finite value >= 0")
        drive[int(mk.group(1)) - 1][mk.group(2)] = v


# ---- output --------------------------------------------------------------------------------------
def q24(x, name):
    v = round(x * (1 << 24))
    if not -(1 << 31) <= v < (1 << 31):
        raise ModelError(f"{name} = {x:.6g} does not fit Q7.24 (|x| < 128)")
    return v


FIELDS = [("l1", "l1", "m"), ("pi_a", "pa", "kg·m²"), ("pi_b", "pb", "kg·m²"),
          ("pi_c", "pc", "kg·m"), ("pi_d", "pd", "kg·m"), ("pi_e", "pe", "kg·m²"),
          ("pi_ek", "pek", "kg·m²"), ("pi_f1", "pf1", "N·m·s/rad"), ("pi_f2", "pf2", "N·m·s/rad")]


def header(pi, sources):
    out = ["/* dyn_model_gen.h — GENERATED by tools/gen_model.py; do not edit.",
           " * Sources: " + ", ".join(sources) + ".",
           " * Dynamics constants of dyn.h (Q7.24) for the plant's arm; SI values in comments.",
           " * Link masses: link 1 %.6g kg, link 2 + EE %.6g kg; reflected rotor inertia"
           % (pi["m1"], pi["m2"]),
           " * k_r² I_rotor: joint 1 %.6g, joint 2 %.6g kg·m². Gravity: none (vertical axes)." %
           (pi["refl1"], pi["refl2"]),
           " */",
           "#ifndef SCARA_DYN_MODEL_GEN_H", "#define SCARA_DYN_MODEL_GEN_H", "",
           '#include "dyn.h"', ""]
    out.append("/* the plant's arm: dynamics constants; det_min = 0.02 m² (|sin q2| ≈ 0.18 with "
               "0.33 m links) */")
    out.append("static inline dyn_config_t dyn_model_default(void)")
    out.append("{")
    out.append("    dyn_config_t c;")
    for f, k, unit in FIELDS:
        out.append(f"    c.{f} = {q24(pi[k], f)}; /* {pi[k]:.9g} {unit} */")
    out.append(f"    c.det_min = {q24(0.02, 'det_min')}; /* 0.02 m² */")
    out.append("    return c;")
    out.append("}")
    out.append("")
    out.append(f"/* length of link 2 to the tip site [m] Q7.24 ({pi['l2']:.9g} m) */")
    out.append("static inline q24_t dyn_model_l2(void)")
    out.append("{")
    out.append(f"    return {q24(pi['l2'], 'l2')};")
    out.append("}")
    out.append("")
    out.append("#endif /* SCARA_DYN_MODEL_GEN_H */")
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mjcf", required=True)
    ap.add_argument("--plant-source", help="sim/params.cc (drive parameter defaults)")
    ap.add_argument("--plant-params", help="plant parameter file overriding the defaults")
    ap.add_argument("--out", help="generated header to write")
    ap.add_argument("--print", action="store_true", help="print the constants in SI units")
    ap.add_argument("--joint1", default="j1")
    ap.add_argument("--joint2", default="j2")
    ap.add_argument("--tip-site", default="tip")
    a = ap.parse_args(argv)
    try:
        zero = {"gear_ratio": 1.0, "rotor_inertia": 0.0, "viscous": 0.0}
        drive = read_plant_source(a.plant_source) if a.plant_source else [dict(zero), dict(zero)]
        sources = [a.mjcf] + ([a.plant_source] if a.plant_source else [])
        if a.plant_params:
            apply_plant_params(a.plant_params, drive)
            sources.append(a.plant_params)
        pi = derive(a.mjcf, drive, a.joint1, a.joint2, a.tip_site)
        text = header(pi, sources)
    except ModelError as e:
        print(f"gen_model.py: {e}", file=sys.stderr)
        return 1
    if a.print:
        for f, k, unit in FIELDS + [("l2", "l2", "m")]:
            print(f"{f:6s} = {pi[k]:.9g} {unit}")
    if a.out:
        tmp = a.out + ".tmp"
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
