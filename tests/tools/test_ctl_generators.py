#!/usr/bin/env python3
"""Tests of the controller's generators: tools/gen_params.py (parameter table),
tools/gen_schedule.py (gain schedule from the arm model) and tools/gen_facts.py with its reader
hil/facts.py (phases, fault codes, modes). Bad inputs must be refused with a
message naming the file, the line/field and the value, and nothing written.

Usage: test_ctl_generators.py [--junit FILE]   (make test-ctl-generators)
"""
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.sax.saxutils as sx

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GEN_PARAMS = os.path.join(ROOT, "tools", "gen_params.py")
GEN_SCHED = os.path.join(ROOT, "tools", "gen_schedule.py")
TABLE = os.path.join(ROOT, "firmware", "params", "params.csv")
GEN_FACTS = os.path.join(ROOT, "tools", "gen_facts.py")
sys.path.insert(0, ROOT)
from hil import facts  # noqa: E402

# The wire contract: these values are in every recorded log and on the bus. A table may grow at
# its end; a row above may never move (docs/facts.md).
FROZEN = {
    "phases": ["idle", "approach", "track", "retract", "fault", "return"],
    "faults": ["none", "force", "torque", "velocity", "workspace", "stale_enc", "stale_force",
               "watchdog", "drive", "tare", "mode_singular", "mode_sat", "drive_off", "force_sat",
               "enc_jump", "collision", "force_pred", "contact_lost", "return_force"],
    "modes": ["hybrid", "compliance", "impedance", "force_regulation", "parallel", "force_tracking",
              "passivity", "adaptive", "output_feedback", "regulator", "output_feedback_linear"],
}
HEADER = "name,unit,ctype,format,min,max,default,description\n"
# scara.telemetry_t's members (type, name, length) as recorded logs have them: the LCM fingerprint
# 0x6017e5b89d7b4693 (firmware/facts/telemetry.csv may only grow at its end, with a new one)
TELEMETRY_MEMBERS_SHA = "d79f2cc3f417c371"
TELEMETRY_HASH = "0x6017e5b89d7b4693"


def run(*args):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True)


class GenParams(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def table(self, rows):
        p = os.path.join(self.d, "t.csv")
        with open(p, "w") as f:
            f.write("# comment\n" + HEADER + rows)
        return p

    def refused(self, rows, *parts):
        p = self.table(rows)
        out = os.path.join(self.d, "gen")
        r = run(GEN_PARAMS, p, "--out-dir", out)
        self.assertEqual(r.returncode, 1, r.stderr)
        for s in parts:
            self.assertIn(s, r.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "params_gen.h")))

    def test_mode_range_is_the_modes_table(self):
        self.refused("mode,-,int32,int,0,9,0,the control law\n", "t.csv:3", "column max: '9'",
                     "expected 10", "firmware/facts/modes.csv")

    def test_mode_description_is_the_modes_table(self):
        self.refused("mode,-,int32,int,0,10,0,Control law: 0 hybrid\n", "t.csv:3",
                     "column description: 'Control law: 0 hybrid'", "0 hybrid (paper eq. 2), 1 "
                     "compliance (S8)", "firmware/facts/modes.csv")

    def test_real_table_generates(self):
        out = os.path.join(self.d, "gen")
        r = run(GEN_PARAMS, TABLE, "--out-dir", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        h = open(os.path.join(out, "params_gen.h")).read()
        self.assertIn("int32_t fn_set;", h)
        self.assertIn("PARAM_COUNT", h)
        c = open(os.path.join(out, "params_gen.c")).read()
        self.assertIn("1310720", c)  # fn_set default 20 N in Q16

    def test_bad_tables(self):
        good = "a,N,int32,Q15.16,0,10,1,ok\n"
        self.refused(good + "a,N,int32,Q15.16,0,10,1,again\n", "t.csv:4", "'a' is defined twice")
        self.refused("b,N,int32,Q9.9,0,10,1,x\n", "t.csv:3", "column format", "'Q9.9'")
        self.refused("b,N,int32,Q15.16,0,10,11,x\n", "t.csv:3", "default 11 outside [0, 10]")
        self.refused("b,N,int32,Q15.16,zero,10,1,x\n", "t.csv:3", "column min", "'zero' is not a number")
        self.refused("b,N,int32,int,0,10,1.5,x\n", "t.csv:3", "column default", "must be an integer")
        self.refused("b,N,int32,Q15.16,0,40000,1,x\n", "t.csv:3", "column max", "does not fit int32")
        self.refused("B,N,int32,Q15.16,0,10,1,x\n", "t.csv:3", "not a lower-case C identifier")
        self.refused("b,N,int64,Q15.16,0,10,1,x\n", "t.csv:3", "column ctype")
        self.refused("b,N,int32,Q15.16,0,10\n", "t.csv:3", "6 columns, expected 8")
        p = os.path.join(self.d, "h.csv")
        with open(p, "w") as f:
            f.write("name,unit\n")
        r = run(GEN_PARAMS, p, "--out-dir", self.d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("h.csv:1: header must be", r.stderr)

    def test_doc_check(self):
        md = os.path.join(self.d, "p.md")
        with open(md, "w") as f:
            f.write("intro\n<!-- BEGIN GENERATED by tools/gen_params.py from firmware/params/params.csv: "
                    "do not edit -->\nold\n<!-- END GENERATED -->\nend\n")
        self.assertEqual(run(GEN_PARAMS, TABLE, "--check-doc", md).returncode, 1)
        self.assertEqual(run(GEN_PARAMS, TABLE, "--update-doc", md).returncode, 0)
        self.assertEqual(run(GEN_PARAMS, TABLE, "--check-doc", md).returncode, 0)
        text = open(md).read()
        self.assertTrue(text.startswith("intro\n") and text.endswith("end\n"))
        with open(md, "w") as f:
            f.write("no markers\n")
        r = run(GEN_PARAMS, TABLE, "--check-doc", md)
        self.assertEqual(r.returncode, 1)
        self.assertIn("markers not found", r.stderr)
        self.assertEqual(run(GEN_PARAMS, TABLE).returncode, 2)


class GenSchedule(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_real_model(self):
        out = os.path.join(self.d, "g.h")
        r = run(GEN_SCHED, "--out", out, "--summary", "--mjcf", os.path.join(ROOT, "sim/models/scara.xml"),
                "--plant-cfg", os.path.join(ROOT, "sim/models/plant.cfg"),
                "--arm", os.path.join(ROOT, "firmware/params/arm.cfg"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("m_ref = 8.2", r.stdout)
        h = open(out).read()
        self.assertIn("static const int32_t gs_table[GS_N_Q2 + 1][GS_N_PHI][2]", h)
        self.assertIn("(sim/models/scara.xml)", h.replace(ROOT + "/", ""))

    def test_fallback_arm_file_gives_same_table(self):
        a = os.path.join(self.d, "a.h")
        b = os.path.join(self.d, "b.h")
        arm = os.path.join(ROOT, "firmware/params/arm.cfg")
        self.assertEqual(run(GEN_SCHED, "--out", a, "--mjcf", "", "--plant-cfg", "", "--arm", arm).returncode, 0)
        self.assertEqual(run(GEN_SCHED, "--out", b, "--mjcf", os.path.join(ROOT, "sim/models/scara.xml"),
                             "--plant-cfg", os.path.join(ROOT, "sim/models/plant.cfg"), "--arm", arm).returncode, 0)
        ta = [l for l in open(a) if l.startswith("    {")]
        tb = [l for l in open(b) if l.startswith("    {")]
        self.assertEqual(ta, tb)

    def test_bad_models(self):
        bad = os.path.join(self.d, "bad.xml")
        with open(bad, "w") as f:
            f.write("<mujoco><worldbody><body name='link1'><inertial pos='0.1 0 0' mass='1' "
                    "diaginertia='1 1 1'/></body></worldbody></mujoco>")
        r = run(GEN_SCHED, "--out", os.path.join(self.d, "x.h"), "--mjcf", bad, "--plant-cfg", "", "--arm", "")
        self.assertEqual(r.returncode, 1)
        self.assertIn("bad.xml: no body named 'link2'", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.d, "x.h")))
        with open(bad, "w") as f:
            f.write("<mujoco><worldbody><body")
        r = run(GEN_SCHED, "--out", os.path.join(self.d, "x.h"), "--mjcf", bad, "--plant-cfg", "", "--arm", "")
        self.assertEqual(r.returncode, 1)
        self.assertIn("bad.xml", r.stderr)
        arm = os.path.join(self.d, "arm.cfg")
        with open(arm, "w") as f:
            f.write("l1 = 0.33\nl2 0.33\n")
        r = run(GEN_SCHED, "--out", os.path.join(self.d, "x.h"), "--mjcf", "", "--plant-cfg", "", "--arm", arm)
        self.assertEqual(r.returncode, 1)
        self.assertIn("arm.cfg:2: 'l2 0.33': expected 'key = value'", r.stderr)
        with open(arm, "w") as f:
            f.write("l1 = 0.33\nl2 = 0.33\nlink1.mass = -6\n")
        r = run(GEN_SCHED, "--out", os.path.join(self.d, "x.h"), "--mjcf", "", "--plant-cfg", "", "--arm", arm)
        self.assertEqual(r.returncode, 1)
        self.assertIn("link1.mass = -6", r.stderr)
        r = run(GEN_SCHED, "--out", os.path.join(self.d, "x.h"), "--n-q2", "30")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--n-q2 30: expected a power of two", r.stderr)


class GenFacts(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_frozen_values(self):
        for kind, names in FROZEN.items():
            rows = facts.read_table(kind)
            self.assertEqual([r["name"] for r in rows][:len(names)], names, kind)
            self.assertEqual([r["value"] for r in rows], list(range(len(rows))), kind)
        self.assertEqual((facts.PHASE_TRACK, facts.FAULT_FORCE_SAT, facts.MODE_VALUES["regulator"]),
                         (2, 13, 9))

    def refused(self, kind, body, *parts):
        cols = ",".join(facts.TABLES[kind][0])
        p = os.path.join(self.d, kind + ".csv")
        with open(p, "w") as f:
            f.write("# comment\n" + cols + "\n" + body)
        with self.assertRaises(facts.FactsError) as cm:
            facts.read_table(kind, p)
        for part in (p, *parts):
            self.assertIn(part, str(cm.exception))

    def test_bad_tables(self):
        self.refused("phases", "0,idle,x\n2,track,y\n", ":4:", "column value = 2", "expected 1")
        self.refused("phases", "0,idle,x\n1,idle,y\n", ":4:", "column name = 'idle'", "line 3")
        self.refused("phases", "0,Idle,x\n", ":3:", "column name = 'Idle'", "lower-case")
        self.refused("phases", "zero,idle,x\n", ":3:", "column value = 'zero'", "an integer")
        self.refused("phases", "0,idle\n", ":3:", "2 columns, expected 3")
        self.refused("phases", "0,idle,\n", ":3:", "description is empty")
        self.refused("faults", "0,none,none,kg,x\n", ":3:", "column unit = 'kg'", "'N·m'")
        self.refused("modes", "0,hybrid,hybrid,x,0,y\n", ":3:", "column c_name = 'hybrid'", "upper-case")
        self.refused("modes", "0,hybrid,HYBRID,x,2,y\n", ":3:", "column ch5 = '2'", "0 or 1")
        self.refused("modes", "", "no rows")

    def test_header_and_check(self):
        out = os.path.join(self.d, "facts_gen.h")
        r = run(GEN_FACTS, "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out) as f:
            h = f.read()
        self.assertIn("CTL_PHASE_RETURN = 5,", h)
        self.assertIn("SUP_FAULT_RETURN_FORCE = 18,", h)
        self.assertIn("CTL_MODE_OUTPUT_FB_LIN = 10,", h)
        prog = os.path.join(self.d, "t.c")
        with open(prog, "w") as f:
            f.write('#include <string.h>\n#include "facts_gen.h"\nint main(void) { return '
                    'strcmp(ctl_phase_name(CTL_PHASE_TRACK), "track") || '
                    'strcmp(sup_fault_text(SUP_FAULT_FORCE_SAT), "force sensor saturated") || '
                    'strcmp(ctl_mode_name(CTL_MODE_COUNT), "?") || CTL_MODE_COUNT != 11U; }\n')
        r = subprocess.run(["cc", "-std=c11", "-Wall", "-Wextra", "-Werror", "-Wconversion", "-I", self.d,
                            prog, "-o", os.path.join(self.d, "t")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(subprocess.run([os.path.join(self.d, "t")]).returncode, 0)
        doc = os.path.join(self.d, "f.md")
        with open(os.path.join(ROOT, "docs", "facts.md")) as f:
            good = f.read()
        with open(doc, "w") as f:
            f.write(good.replace("| 2 | `track` |", "| 2 | `trak` |"))
        r = run(GEN_FACTS, "--check", doc)
        self.assertEqual(r.returncode, 1)
        self.assertIn("f.md: the generated block differs", r.stderr)
        self.assertEqual(run(GEN_FACTS, "--update", doc).returncode, 0)
        self.assertEqual(run(GEN_FACTS, "--check", doc).returncode, 0)
        with open(doc, "w") as f:
            f.write("no markers\n")
        r = run(GEN_FACTS, "--check", doc)
        self.assertEqual(r.returncode, 1)
        self.assertIn("no generated block", r.stderr)


class Telemetry(unittest.TestCase):
    """firmware/facts/telemetry.csv: the .lcm struct, the conversion table and their checks."""
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_members_are_the_recorded_logs(self):
        text = "\n".join(f"{r['lcm_type']} {r['name']} {r['n']}" for r in facts.TELEMETRY_TABLE)
        self.assertEqual(hashlib.sha256(text.encode()).hexdigest()[:16], TELEMETRY_MEMBERS_SHA,
                         "the members of telemetry_t changed: old logs would not decode")

    def test_lcm_fingerprint(self):
        lcm_gen = shutil.which("lcm-gen")
        self.assertIsNotNone(lcm_gen, "lcm-gen not found (make deps)")
        r = subprocess.run([lcm_gen, "-p", "--ppath", self.d,
                            os.path.join(ROOT, "hil", "lcm", "telemetry_t.lcm")],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(self.d, "scara", "telemetry_t.py")) as f:
            self.assertIn(f"tmphash = ({TELEMETRY_HASH})", f.read())

    def refused(self, body, *parts):
        p = os.path.join(self.d, "telemetry.csv")
        with open(p, "w") as f:
            f.write("# comment\n" + ",".join(facts.TELEMETRY_COLUMNS) + "\n" + body)
        with self.assertRaises(facts.FactsError) as cm:
            facts.read_telemetry(p)
        for part in (p, *parts):
            self.assertIn(part, str(cm.exception))

    def test_bad_tables(self):
        self.refused("task,q,double,2,bang,q,rad,x\ntask,q,double,2,q24,qd,rad/s,y\n", ":4:",
                     "column name = 'q'", "line 3")
        self.refused("task,q,float,2,bang,q,rad,x\n", ":3:", "column lcm_type = 'float'", "double")
        self.refused("task,q,double,1,bang,q,rad,x\n", ":3:", "column n = '1'", "2..16")
        self.refused("task,q,double,2,q8,q,rad,x\n", ":3:", "column format = 'q8'", "q16")
        self.refused("task,q,int8_t,2,bang,q,rad,x\n", ":3:", "column lcm_type = 'int8_t'",
                     "double only")
        self.refused("task,q,double,2,bang,q->x,rad,x\n", ":3:", "column source = 'q->x'")
        self.refused("task,q,double,2,port,,rad,x\n", ":3:", "column source is empty")
        self.refused("bus,a,double,,port,x,,x\ntask,b,double,,port,x,,x\n", ":4:",
                     "column group = 'task'", "order")
        self.refused("task,q,double,2,bang,q,rad,\n", ":3:", "column description is empty")
        self.refused("", "no rows")

    def test_generated_files_and_port_check(self):
        lcm = os.path.join(ROOT, "hil", "lcm", "telemetry_t.lcm")
        fw = os.path.join(ROOT, "firmware", "port", "posix", "fw_telemetry.c")
        self.assertEqual(run(GEN_FACTS, "--check", lcm, fw).returncode, 0)
        with open(lcm) as f:
            good = f.read()
        bad = os.path.join(self.d, "t.lcm")
        with open(bad, "w") as f:
            f.write(good.replace("double  fmag;", "double  fmagn;"))
        r = run(GEN_FACTS, "--check", bad)
        self.assertEqual(r.returncode, 1)
        self.assertIn("t.lcm: the generated block differs", r.stderr)
        with open(fw) as f:
            src = f.read()
        for edit, msg in ((src.replace("t->jitter_us =", "t->jitter =", 1),
                           "member 'jitter_us' has format port"),
                          (src.replace("t->sub = ", "t->fx = 0; t->sub = ", 1),
                           "sets 't->fx' by hand, but it is converted by the table (format q16)")):
            bad = os.path.join(self.d, "fw.c")
            with open(bad, "w") as f:
                f.write(edit)
            r = run(GEN_FACTS, "--check", bad)
            self.assertEqual(r.returncode, 1, msg)
            self.assertIn(msg, r.stderr)
        out = os.path.join(self.d, "telemetry_gen.h")
        self.assertEqual(run(GEN_FACTS, "--telemetry-out", out).returncode, 0)
        with open(out) as f:
            h = f.read()
        self.assertIn("TEL(md_pe, md.law.pe, TEL_Q24)", h)
        self.assertEqual(h.count("    TEL("), sum(r["format"] != "port" for r in facts.TELEMETRY_TABLE))


def main(argv):
    junit = None
    if len(argv) == 2 and argv[0] == "--junit":
        junit = argv[1]
    elif argv:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    suite = unittest.defaultTestLoader.loadTestsFromModule(sys.modules[__name__])
    cases = [t.id() for s in suite for t in s]  # before the run (a suite drops its tests)
    res = unittest.TextTestRunner(verbosity=2).run(suite)
    if junit:
        failed = {t.id(): m for t, m in res.failures + res.errors}
        with open(junit, "w") as f:
            f.write('<?xml version="1.0" encoding="UTF-8"?>\n<testsuites><testsuite name="ctl-generators">\n')
            for c in cases:
                if c in failed:
                    f.write(f'<testcase name={sx.quoteattr(c)}><failure message={sx.quoteattr(failed[c][-500:])}/></testcase>\n')
                else:
                    f.write(f"<testcase name={sx.quoteattr(c)}/>\n")
            f.write("</testsuite></testsuites>\n")
    return 0 if res.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
