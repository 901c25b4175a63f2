"""report.md and the console say what the report rests on (issue 18 point 7, "fails loudly"): a log
whose last event was cut short (a process killed while writing it) gets a line of its own, also
when the session failed for another reason (the kill); the real-time section is there in real
time only."""
from test_report import make_doc

from hil.runner import cli, report


def test_a_cut_log_has_its_own_line_in_report_md_and_on_the_console(capsys):
    _, _, _, doc = make_doc(failure={"process": "plant", "reason": "plant was killed by SIGKILL"})
    assert "Log cut short" not in report.markdown(doc)
    doc["telemetry"]["truncated_logs"] = ["telemetry.lcmlog", "truth.lcmlog"]
    md = report.markdown(doc)
    assert f"**Log cut short**: `telemetry.lcmlog`: its last event was cut" in md
    assert f"the {doc['telemetry']['ticks']} complete ticks before it" in md
    assert "**Log cut short**: `truth.lcmlog`" in md and "**Session failed** (plant)" in md
    cli.print_result(doc, "/x")
    out = capsys.readouterr().out
    assert "Log cut short: telemetry.lcmlog: its last event was cut" in out and "truth.lcmlog" in out


def test_lockstep_report_md_has_no_real_time_section():
    _, _, _, doc = make_doc()
    assert doc["realtime"] is None and "## Real time" not in report.markdown(doc)
