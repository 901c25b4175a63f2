#!/usr/bin/env python3
"""Tests of tools/gen_model.py: the constants of a small MJCF (tests/modes/data/two_link.xml)
against an independent hand derivation, plant-parameter sources and overrides, the generated
header, and refusal of bad models with a message naming the file and the element."""
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import gen_model  # noqa: E402

DATA = os.path.join(HERE, "data")
XML = os.path.join(DATA, "two_link.xml")
DRIVE = os.path.join(DATA, "drive.cfg")
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def close(a, b, tol=1e-9):
    return abs(a - b) <= tol * max(1.0, abs(b))


def expected():
    """Hand derivation for two_link.xml (frames rotate about z only, so only x, y, Izz count)."""
    th = math.radians(-15)
    c, s = math.cos(th), math.sin(th)
    # joint-2 axis: body b at (0.45, 0) in a's frame, joint pos (0.05, 0) in b's (rotated) frame
    j2 = (0.45 + 0.05 * c, 0.05 * s)
    # link 1 (body a only): COM (0.2, 0.01), Izz 0.05
    i1 = 0.05 + 4 * (0.2 ** 2 + 0.01 ** 2)
    # link 2 in the joint-2 frame (origin at the joint, axes of b): body b COM (0.2 − 0.05, 0.02),
    # inertial rotated 90° about x: Izz = iyy = 0.03; tool COM (0.35 + 0.01 − 0.05, 0), Izz 0.002
    cb, ct = (0.15, 0.02), (0.31, 0.0)
    m2 = 2.5
    i2 = 0.03 + 2 * (cb[0] ** 2 + cb[1] ** 2) + 0.002 + 0.5 * (ct[0] ** 2 + ct[1] ** 2)
    mx = 2 * cb[0] + 0.5 * ct[0]
    my = 2 * cb[1] + 0.5 * ct[1]
    return dict(j2=j2, i1=i1, i2=i2, m2=m2, mx=mx, my=my, l2=0.35 + 0.05 - 0.05)


def run(args):
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_model.py")] + args,
                       capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def main():
    e = expected()
    # the joint-2 axis must be on link 1's x axis: this model's is not (rotated b, offset joint)
    try:
        gen_model.derive(XML, [dict(gear_ratio=1, rotor_inertia=0, viscous=0)] * 2, "ja", "jb")
        check(False, "off-axis joint 2 is refused")
    except gen_model.ModelError as err:
        check("joint-2 axis" in str(err) and "two_link.xml" in str(err) and "'b'" in str(err),
              f"off-axis joint 2 is refused with the body named: {err}")
    # an on-axis variant: same model without the b rotation and the joint offset
    with tempfile.TemporaryDirectory() as tmp:
        txt = open(XML).read().replace(' euler="0 0 -15"', "").replace(' pos="0.05 0 0"', "")
        ok_xml = os.path.join(tmp, "ok.xml")
        open(ok_xml, "w").write(txt)
        drive = gen_model.read_plant_drive(DRIVE)
        check(drive[0] == dict(gear_ratio=50, rotor_inertia=2e-4, viscous=1.5) and
              drive[1] == dict(gear_ratio=80, rotor_inertia=1e-4, viscous=0.25),
              "drive parameters read from the plant defaults file")
        pi = gen_model.derive(ok_xml, drive, "ja", "jb")
        cb, ct = (0.2, 0.02), (0.36, 0.0)
        i2 = 0.03 + 2 * (cb[0] ** 2 + cb[1] ** 2) + 0.002 + 0.5 * ct[0] ** 2
        mx = 2 * cb[0] + 0.5 * ct[0]
        l1 = 0.45
        check(close(pi["l1"], l1), f"l1 = {pi['l1']}")
        check(close(pi["l2"], 0.40), f"l2 = {pi['l2']} (tool 0.35 + site 0.05)")
        check(close(pi["pb"], i2), f"πB = {pi['pb']:.9g}, hand {i2:.9g} (rotated inertial: Izz = iyy)")
        check(close(pi["pc"], mx) and close(pi["pd"], 2 * 0.02), f"πC, πD = {pi['pc']}, {pi['pd']}")
        pa = e["i1"] + 2.5 * l1 * l1 + 0.01 + 50 ** 2 * 2e-4
        check(close(pi["pa"], pa), f"πA = {pi['pa']:.9g}, hand {pa:.9g} (armature + k_r² I_rotor)")
        check(close(pi["pe"], 0.02 + 80 ** 2 * 1e-4), f"πE = {pi['pe']} (class armature 0.02 + 0.64)")
        check(close(pi["pf1"], 0.5 + 1.5) and close(pi["pf2"], 0.7 + 0.25),
              f"πF = {pi['pf1']}, {pi['pf2']} (joint damping + plant viscous)")
        # plant parameter file overrides the defaults
        pf = os.path.join(tmp, "plant.cfg")
        open(pf, "w").write("# override\nj2.rotor_inertia = 2e-4\nsim.substeps = 10\n")
        rc, out, err = run(["--mjcf", ok_xml, "--plant-defaults", DRIVE, "--plant-params", pf,
                            "--joint1", "ja", "--joint2", "jb", "--print",
                            "--out", os.path.join(tmp, "gen", "dyn_model_gen.h")])
        check(rc == 0 and "pi_e   = 1.3" in out, f"--plant-params overrides j2.rotor_inertia ({out.split(chr(10))[5] if rc == 0 else err})")
        hdr = open(os.path.join(tmp, "gen", "dyn_model_gen.h")).read() if rc == 0 else ""
        check(f"c.pi_e = {round(1.3 * 2 ** 24)};" in hdr, "header holds πE in Q7.24")
        # refusals: nothing written, message names file and thing
        bad_cases = {
            "tilted axis": (txt.replace('<joint name="jb" class="elbow"', '<joint name="jb" class="elbow" axis="1 0 0"'), "expected vertical +z"),
            "no inertial": (txt.replace('<inertial pos="0.01 0 -0.05" mass="0.5" diaginertia="0.001 0.001 0.002"/>', ""), "no <inertial>"),
            "bad number": (txt.replace('mass="4"', 'mass="four"'), "mass='four'"),
            "malformed": (txt.replace("</worldbody>", ""), "not well-formed"),
            "unknown class": (txt.replace('name="jb" class="elbow"', 'name="jb" class="knee"'), "unknown default class 'knee'"),
        }
        for name, (t, msg) in bad_cases.items():
            bx = os.path.join(tmp, "bad.xml")
            open(bx, "w").write(t)
            out_h = os.path.join(tmp, "bad", "x.h")
            rc, out, err = run(["--mjcf", bx, "--plant-defaults", DRIVE, "--joint1", "ja",
                                "--joint2", "jb", "--out", out_h])
            check(rc == 1 and msg in err and "bad.xml" in err and not os.path.exists(out_h),
                  f"{name}: refused ({err.strip()})")
        bp = os.path.join(tmp, "bad.cfg")
        open(bp, "w").write("j1.viscous = lots\n")
        rc, out, err = run(["--mjcf", ok_xml, "--plant-params", bp, "--joint1", "ja", "--joint2", "jb"])
        check(rc == 1 and "bad.cfg:1" in err and "j1.viscous" in err, f"bad plant parameter refused ({err.strip()})")
        open(bp, "w").write(open(DRIVE).read().replace("j2.viscous", "# j2.viscous"))
        rc, out, err = run(["--mjcf", ok_xml, "--plant-defaults", bp, "--joint1", "ja", "--joint2", "jb"])
        check(rc == 1 and "bad.cfg: no key 'j2.viscous'" in err,
              f"plant defaults without j2.viscous refused ({err.strip()})")
    # the real plant model: accepted, B positive definite at q2 = 0 and π
    pi = gen_model.derive(os.path.join(ROOT, "sim", "models", "scara.xml"),
                          gen_model.read_plant_drive(os.path.join(ROOT, "sim", "models", "plant.cfg")))
    for c2 in (1.0, -1.0):
        u = pi["l1"] * c2 * pi["pc"]
        b11, b12, b22 = pi["pa"] + pi["pb"] + 2 * u, pi["pb"] + u, pi["pb"] + pi["pe"]
        check(b11 > 0 and b11 * b22 - b12 * b12 > 0, f"sim/models/scara.xml: B(q2 = {'0' if c2 > 0 else 'π'}) positive definite")
    if failures:
        print(f"test_gen_model: {len(failures)} FAILED")
        return 1
    print("test_gen_model: all passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
