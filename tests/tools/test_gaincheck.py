"""Tests of tools/gaincheck.py (pytest; `make test-gaincheck`, JUnit in $(BUILD)/junit/gaincheck.xml).

- the task-space bounds B_m, B_M, C_M: B_p against an independent form (B_p⁻¹ = J B⁻¹ Jᵀ),
  C_p against the passivity property Ḃ_p = C_p + C_pᵀ (5.9) by finite differences along a
  random motion, C_M as a tight bound on random samples, invariance in q1;
- the default sets in tools/gaincheck/ pass; each condition refuses a set that violates it,
  naming the condition (exit 1); bad files and options are refused naming the key (exit 2).
"""
import math
import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import gaincheck  # noqa: E402
import gen_model  # noqa: E402

TOOL = os.path.join(ROOT, "tools", "gaincheck.py")
SETS = os.path.join(ROOT, "tools", "gaincheck")


@pytest.fixture(scope="module")
def arm():
    drive = gen_model.read_plant_drive(os.path.join(ROOT, "sim", "models", "plant.cfg"))
    pi = gen_model.derive(os.path.join(ROOT, "sim", "models", "scara.xml"), drive)
    return gaincheck.Arm(pi)


def run(*args):
    p = subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True, cwd=ROOT)
    return p.returncode, p.stdout, p.stderr


def test_bp_matches_inverse_form(arm):
    rng = np.random.default_rng(1)
    for _ in range(200):
        q1, q2 = rng.uniform(-3, 3), rng.uniform(0.3, 2.8) * rng.choice([-1, 1])
        j = arm.jac(q1, q2)
        bpi = j @ np.linalg.inv(arm.mass(q2)) @ j.T
        assert np.allclose(arm.bp(q1, q2) @ bpi, np.eye(2), atol=1e-9)


def test_cp_passivity_property(arm):
    """Ḃ_p(p(t)) = C_p(p, ṗ) + C_p(p, ṗ)ᵀ along a random joint motion (5.9)."""
    rng = np.random.default_rng(2)
    h = 1e-6
    worst = 0.0
    for _ in range(100):
        q = np.array([rng.uniform(-3, 3), rng.uniform(0.5, 2.6)])
        qd = rng.uniform(-2, 2, 2)
        v = arm.jac(*q) @ qd
        bdot = (arm.bp(*(q + h * qd)) - arm.bp(*(q - h * qd))) / (2 * h)
        c = arm.cp(q[0], q[1], v)
        worst = max(worst, np.max(np.abs(bdot - c - c.T)) / (1 + np.max(np.abs(bdot))))
    assert worst < 1e-6


def test_bounds_are_tight_and_q1_invariant(arm):
    bm, bM, cM = gaincheck.bounds(arm, 1.2, 2.0, 121)
    assert 0 < bm < bM
    rng = np.random.default_rng(3)
    eig_lo, eig_hi, ratio = math.inf, 0.0, 0.0
    for _ in range(3000):
        q1 = rng.uniform(-3, 3)
        q2 = rng.uniform(1.2, 2.0) * rng.choice([-1, 1])
        e = np.linalg.eigvalsh(arm.bp(q1, q2))
        eig_lo, eig_hi = min(eig_lo, e[0]), max(eig_hi, e[1])
        v = rng.normal(size=2)
        ratio = max(ratio, np.linalg.norm(arm.cp(q1, q2, v), 2) / np.linalg.norm(v))
    assert bm <= eig_lo * (1 + 1e-6) and eig_hi <= bM * (1 + 1e-6)
    assert eig_lo <= bm * 1.02 and eig_hi >= bM * 0.98
    assert ratio <= cM * (1 + 1e-4) and ratio >= 0.95 * cM
    b2 = gaincheck.bounds(arm, 1.2, 2.0, 121, q1=1.1)
    assert np.allclose((bm, bM), b2[:2], rtol=1e-9)
    assert abs(cM - b2[2]) <= 1e-4 * cM  # sampled directions are rotated with q1
    # a larger region (closer to the singularity) has a larger B_M and C_M
    _, bM2, cM2 = gaincheck.bounds(arm, 0.6, 2.5, 121)
    assert bM2 > 2 * bM and cM2 > 2 * cM


@pytest.mark.parametrize("scheme", [21, 23, 24, 25, 26])
def test_default_sets_pass(scheme):
    rc, out, err = run(os.path.join(SETS, f"s{scheme}.gains"))
    assert rc == 0, out + err
    assert "FAIL" not in out


@pytest.mark.parametrize("scheme,override,name", [
    (23, ["kip=0.1"], "(5.70)"),            # the book's S23 k_Ip above 12000 N/m
    (24, ["k_max=25000"], "(5.70)"),
    (26, ["kip=0.1"], "(5.70)"),
    (26, ["ko=100"], "(5.130)"),            # the book's k_O: k_O B_m = 341 < λ1 + C_M V_M
    (26, ["lambda1=3", "ko=100"], "(5.129)"),
    (26, ["ko=980"], "discrete"),
    (25, ["kip=9"], "(5.102)"),
    (25, ["alpha2=100"], "(5.103)"),
    (25, ["kfp=0", "kip=3"], "(5.97)"),  # (5.102) fails too
    (25, ["alpha1=1200", "alpha2=1200"], "discrete"),
    (21, ["kip=50"], "(5.30)"),
    (21, ["kdp=200", "kip=30"], "(5.31)"),
])
def test_violations_refused_with_name(scheme, override, name):
    args = [os.path.join(SETS, f"s{scheme}.gains")]
    for o in override:
        args += ["--set", o]
    rc, out, err = run(*args)
    assert rc == 1, out + err
    assert f"violates {name}" in err, err
    assert f"FAIL {name}" in out


def test_json_output():
    import json
    rc, out, _ = run(os.path.join(SETS, "s26.gains"), "--json", "--set", "ko=100")
    assert rc == 1
    d = json.loads(out)
    assert not d["ok"] and d["bounds"]["B_m"] > 3.0
    assert [c["condition"] for c in d["conditions"] if not c["ok"]] == ["(5.130)"]


@pytest.mark.parametrize("text,expect", [
    ("scheme = 23\nkpp = 40\nkip = x\nlambda1 = 500\nk_max = 1e4\n", "key 'kip' = 'x': not a number"),
    ("scheme = 23\nkpp = 40\nkipp = 1\n", "unknown key 'kipp'"),
    ("kpp = 40\n", "no 'scheme'"),
    ("scheme = 22\n", "scheme = 22: expected one of"),
    ("scheme = 23\nkpp = 40\nkip = 0.06\nlambda1 = 500\n", "needs 'k_max'"),
    ("scheme = 21\nkpp = 1\nkdp = 1\nkip = 1\nq2_min = 0\nq2_max = 2\n", "q2_min = 0"),
    ("scheme = 21\nkpp = 1\nkdp = 1\nkip = 1\nq2_min = 2\nq2_max = 1\n", "expected 0 < q2_min < q2_max < π"),
    ("scheme = 23\nkpp = -40\nkip = 0.06\nlambda1 = 500\nk_max = 1e4\n", "kpp = -40: expected ≥ 0"),
    ("scheme = 23\nkpp 40\n", "expected 'key = value'"),
])
def test_bad_files_refused(tmp_path, text, expect):
    f = tmp_path / "bad.gains"
    f.write_text(text)
    rc, out, err = run(str(f))
    assert rc == 2, out + err
    assert expect in err, err
    assert str(f) in err


def test_bad_model_and_missing_file(tmp_path):
    rc, _, err = run(str(tmp_path / "none.gains"))
    assert rc == 2 and "cannot read" in err
    m = tmp_path / "bad.xml"
    m.write_text("<mujoco><worldbody></worldbody></mujoco>")
    rc, _, err = run(os.path.join(SETS, "s23.gains"), "--mjcf", str(m))
    assert rc == 2 and "no joint named 'j1'" in err


def test_scenario_speed(tmp_path):
    """V_M from a HIL scenario: C_M V_M scales with its speed; a fast one breaks (5.129)."""
    sc = tmp_path / "s.toml"
    sc.write_text('name = "x"\n[task]\nforce_n = 20.0\nvelocity_mm_s = 10.0\n')
    rc, out, err = run(os.path.join(SETS, "s26.gains"), "--scenario", str(sc))
    assert rc == 0, err
    assert "C_M V_M = 0.854" in out
    sc.write_text('[task]\nvelocity_mm_s = 6000.0\n')
    rc, out, err = run(os.path.join(SETS, "s26.gains"), "--scenario", str(sc))
    assert rc == 1 and "violates (5.129)" in err
    sc.write_text('[task]\nforce_n = 20.0\n')
    rc, out, err = run(os.path.join(SETS, "s26.gains"), "--scenario", str(sc))
    assert rc == 2 and "velocity_mm_s = None" in err and str(sc) in err
    sc.write_text('[task\n')
    rc, out, err = run(os.path.join(SETS, "s26.gains"), "--scenario", str(sc))
    assert rc == 2 and "not valid TOML" in err
    rc, out, err = run(os.path.join(SETS, "s26.gains"), "--scenario",
                       os.path.join(ROOT, "hil", "scenarios", "default.toml"))
    assert rc == 0, err


BOOK = os.path.join(ROOT, "hil", "scenarios", "book")


@pytest.mark.parametrize("case,scheme", [("s21-k10000", 21), ("s23-k10000", 23), ("s24-k10000", 24),
                                         ("s25-k10000", 25), ("s26-k10000", 26)])
def test_from_scenario_book_cases_hold(case, scheme):
    """--from-scenario: the HIL sessions of test-book-hil run gains that satisfy their conditions."""
    rc, out, err = run("--from-scenario", os.path.join(BOOK, case + ".toml"))
    assert rc == 0, out + err
    assert f"= S{scheme}," in out and "k_max = 10000 N/m (contact.k_wood)" in out
    assert "FAIL" not in out


def _scenario(tmp_path, mode, params, cfg="wall-k15000-mu0.cfg", workpiece=None):
    sc = tmp_path / "s.toml"
    wp = (f'name = "{workpiece}"' if workpiece else
          'outline = { kind = "polygon", points_mm = [[450, -150], [560, -150], [560, 150], [450, 150]] }\n'
          'material = "wood"')
    sc.write_text(f'[workpiece]\n{wp}\n[controller]\nmode = "{mode}"\nparams = {params}\n'
                  f'[task]\nvelocity_mm_s = 10\n[plant]\nconfig = "{os.path.join(BOOK, cfg)}"\n')
    return str(sc)


def test_from_scenario_refuses_violations(tmp_path):
    """A scenario whose parameters break a condition is refused (exit 1) with the condition
    named: S23 with the book's k_Ip = 0.1 on a 15000 N/m wall (5.70); S26 with the book's k_O
    (5.130); S25 with k_Ip above (5.102); S21 with k_Ip beyond (5.30)/(5.31); S23 on the paper's
    iron workpiece C (k = 2.5e5 N/m: the default k_Ip = 0.06 holds up to 2e4 only)."""
    cases = [("passivity", "{ m5_kip = 0.1 }", None, "(5.70)"),
             ("output_feedback", "{ m5_ko = 100 }", None, "(5.130)"),
             ("output_feedback_linear", "{ m25_kip = 5 }", None, "(5.102)"),
             ("regulator", "{ m21_kip = 50 }", None, "(5.30)"),
             ("passivity", "{ }", "C", "(5.70)")]
    for mode, params, wp, name in cases:
        sc = _scenario(tmp_path, mode, params, workpiece=wp)
        rc, out, err = run("--from-scenario", sc)
        assert rc == 1, (mode, params, out, err)
        assert f"violates {name}" in err, err
    # the same S23 set within its condition on the 15000 N/m wall
    rc, out, err = run("--from-scenario", _scenario(tmp_path, "passivity", "{ m5_kip = 0.06 }"))
    assert rc == 0, out + err
    assert "k_max = 15000 N/m" in out


def test_from_scenario_other_modes_and_errors(tmp_path):
    rc, out, err = run("--from-scenario", os.path.join(BOOK, "s8-k10000.toml"))
    assert rc == 0 and "has no Chapter 5 gain conditions" in out
    rc, out, err = run("--from-scenario", _scenario(tmp_path, "passivity", '{ m5_kip = "x" }'))
    assert rc == 2 and "m5_kip = 'x': expected a number" in err
    rc, out, err = run("--from-scenario", str(tmp_path / "missing.toml"))
    assert rc == 2 and "cannot read" in err
    rc, out, err = run(os.path.join(SETS, "s21.gains"), "--from-scenario",
                       os.path.join(BOOK, "s21-k10000.toml"))
    assert rc == 2 and "either SET_FILE or --from-scenario" in err
