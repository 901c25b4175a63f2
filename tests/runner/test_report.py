"""report.json against its documented schema; report.md, JUnit XML and the plots of a synthetic
session."""
import copy
import json
import os
import xml.etree.ElementTree as ET

import matplotlib.image as mpimg
import numpy as np
import pytest

import synth
from hil.runner import analyze, plots, report, scenario
from hil.runner.trace import Trace

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def make_doc(reps=3, limits="", failure=None):
    sc = scenario.parse('name = "synth"\n[workpiece]\nname = "C"\n[task]\nrepetitions = %d\n'
                        '[limits]\nmax_rms_fn_ratio = 0.3\n%s' % (reps, limits), "synth.toml")
    tr = Trace(synth.session(reps=reps, track_s=2.0))
    rows = analyze.repetition_rows(tr, reps)
    tot = analyze.totals(tr)
    chk = analyze.checks(rows, sc.limits, failure, tot, reps)
    doc = report.build(scenario=sc, rows=rows, summary=analyze.summary(rows), checks=chk, failure=failure,
                       totals=tot, sim_time_s=tr.sim_time_s(), wall_time_s=1.5,
                       processes={"plant": {"argv": ["p"], "exit": 0, "log": "plant.log"}},
                       files={"report_json": "report.json"}, git_commit="abc")
    return sc, tr, rows, doc


def test_report_matches_the_schema_and_has_the_required_fields():
    _, _, _, doc = make_doc()
    assert report.validate(doc) == []
    for k in ("scenario", "transport", "timing", "seed", "passed", "repetitions", "sim_time_s", "wall_time_s"):
        assert k in doc
    assert doc["transport"].startswith("lcm:udpm://") and doc["timing"] == "lockstep"
    r = doc["repetitions"][0]
    for k in ("index", "rms_fn", "rms_fn_lp", "rms_fn_hp", "rms_vt", "peak_fn", "faults", "frames_lost",
              "deadline_misses"):
        assert k in r
    assert [r["index"] for r in doc["repetitions"]] == [1, 2, 3]
    # synthetic error halves each repetition: ratio 0.25 passes the 0.3 limit
    assert doc["passed"] is True
    assert doc["speed"] == pytest.approx(doc["sim_time_s"] / 1.5)
    json.dumps(doc, allow_nan=False)  # strict JSON (no NaN)


def test_schema_refuses_wrong_shapes():
    _, _, _, doc = make_doc()
    for mutate, frag in ((lambda d: d.pop("seed"), "missing key 'seed'"),
                         (lambda d: d.update(transport="udp"), "does not match"),
                         (lambda d: d.update(timing="fast"), "is not one of"),
                         (lambda d: d["repetitions"][0].update(rms_fn="1.0"), "repetitions[0].rms_fn"),
                         (lambda d: d["repetitions"][1].update(frames_lost=-1), "below the minimum"),
                         (lambda d: d["repetitions"][0].update(extra=1), "unexpected key 'extra'"),
                         (lambda d: d.update(passed=1), "report.passed")):
        bad = copy.deepcopy(doc)
        mutate(bad)
        errs = report.validate(bad)
        assert errs and any(frag in e for e in errs), (frag, errs)
    with pytest.raises(ValueError, match="does not match report.schema.json"):
        bad = copy.deepcopy(doc)
        bad.pop("seed")
        report.write_json(bad, "/tmp/never-written.json")


def test_failed_limits_and_failures_fail_the_report():
    _, _, _, doc = make_doc(limits="max_rms_fn_last_n = 0.01\n")
    assert doc["passed"] is False
    failed = [c["name"] for c in doc["checks"] if not c["passed"]]
    assert failed == ["max_rms_fn_last_n"]
    _, _, _, doc = make_doc(failure={"process": "plant", "reason": "plant was killed by SIGKILL"})
    assert doc["passed"] is False and doc["failure"]["process"] == "plant"
    assert report.validate(doc) == []


def test_every_schema_property_is_documented():
    with open(os.path.join(ROOT, "docs", "report.md"), encoding="utf-8") as fh:
        text = fh.read()
    schema = report.load_schema()

    def walk(s, path):
        for k, sub in s.get("properties", {}).items():
            assert f"`{k}`" in text, f"docs/report.md does not document {path}{k}"
            walk(sub, f"{path}{k}.")
            if "items" in sub:
                walk(sub["items"], f"{path}{k}[].")
    walk(schema, "")


def test_markdown_and_junit(tmp_path):
    _, _, _, doc = make_doc(limits="max_peak_fn_n = 10\n")
    md = report.markdown(doc)
    assert "FAILED" in md.splitlines()[0]
    assert md.count("\n| 1 |") == 1 and "| 3 |" in md
    assert "**FAIL**" in md
    root = ET.fromstring(report.junit(doc))
    suite = root.find("testsuite")
    cases = suite.findall("testcase")
    assert len(cases) == len(doc["checks"]) == int(suite.get("tests"))
    failed = [c.get("name") for c in cases if c.find("failure") is not None]
    assert failed == ["max_peak_fn_n"] and suite.get("failures") == "1"


def test_plots_from_a_synthetic_session(tmp_path):
    sc, tr, rows, _ = make_doc(reps=3)
    files = plots.all_plots(tr, rows, sc.workpiece, str(tmp_path), "synth")
    assert set(files) == {"plot_force", "plot_error", "plot_velocity", "plot_path", "plot_rms", "plot_ilc"}
    for name in files.values():
        p = tmp_path / name
        with open(p, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(p)
        assert img.shape[0] > 300 and img.shape[1] > 300
        assert np.std(img[..., :3]) > 0.05  # not blank
    # the ILC map has the learned correction in the visited cells only
    assert os.path.getsize(tmp_path / files["plot_ilc"]) > 10000


def test_plots_of_a_session_without_tracking_are_skipped(tmp_path):
    sc, tr, rows, _ = make_doc(reps=1)
    none = Trace({k: v[tr["phase"] != 2] for k, v in tr.cols.items()})
    rows = analyze.repetition_rows(none, 1)
    files = plots.all_plots(none, rows, sc.workpiece, str(tmp_path), "empty")
    assert set(files) == {"plot_path"}


def test_suite_summary_table(tmp_path):
    from hil.runner import suite
    for name, reps in (("paper-A", 3), ("paper-C", 2)):
        _, _, _, doc = make_doc(reps=reps)
        doc["scenario"]["name"] = name
        (tmp_path / name).mkdir()
        (tmp_path / name / "report.json").write_text(json.dumps(doc))
    rows, ok = suite.summarize(str(tmp_path))
    assert [r["session"] for r in rows] == ["paper-A", "paper-C"]
    assert rows[0]["ratio"] == pytest.approx(0.25, rel=0.05) and rows[1]["ratio"] == pytest.approx(0.5, rel=0.05)
    # C's ratio 0.5 fails the scenario's 0.3 limit: the suite fails, and the table says which
    assert not ok and rows[0]["passed"] == "yes" and rows[1]["passed"].startswith("**no**")
    md = (tmp_path / "summary.md").read_text()
    assert md.count("\n| paper-") == 2
    assert f"| {rows[0]['ratio']:.3f} |" in md
    assert json.loads((tmp_path / "summary.json").read_text()) == rows
