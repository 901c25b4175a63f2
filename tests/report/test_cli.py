"""hil/run's own messages (issue 19): --help lists the exit codes; --analyze on a missing folder
names it (and does not speak of a previous report); re-analysing keeps the transport (and its
port) the session recorded."""
import json
import shutil

from rsupport import HIL_RUN, run
from hil.runner import cli


def test_help_lists_every_exit_code():
    r = run([HIL_RUN, "--help"])
    assert r.returncode == 0
    tail = r.stdout.split("exit status:", 1)[1]
    codes = [int(m) for m in __import__("re").findall(r"^  (\d+)\s", tail, flags=__import__("re").M)]
    assert codes == sorted(cli.EXIT_CODES) and {0, 1, 2, 3} <= set(codes)
    assert "--export FORMAT DIR" in r.stdout


def test_analyze_a_missing_folder(tmp_path):
    missing = tmp_path / "no-such-session"
    r = run([HIL_RUN, "--analyze", str(missing)])
    assert r.returncode == 2
    assert f"--analyze {missing}: no such folder; expected a session folder written by hil/run" in r.stderr
    assert "previous report" not in r.stderr and not missing.exists()
    f = tmp_path / "a-file"
    f.write_text("x")
    r = run([HIL_RUN, "--analyze", str(f)])
    assert r.returncode == 2 and f"--analyze {f}: exists but is not a folder" in r.stderr


def test_reanalysis_keeps_the_recorded_transport(session_dir, tmp_path):
    doc = json.loads((session_dir / "report.json").read_text())
    t = doc["transport"]
    assert t.startswith("lcm:udpm://239.255.76.67:") and t != "lcm:udpm://239.255.76.67:7667?ttl=0", t
    copy = tmp_path / "s"
    shutil.copytree(session_dir, copy, ignore=shutil.ignore_patterns("session.*"))
    r = run([HIL_RUN, "--analyze", str(copy), "--quiet"])
    assert r.returncode == 0, r.stderr
    again = json.loads((copy / "report.json").read_text())
    assert again["transport"] == t
    assert again["summary"] == doc["summary"] and (copy / "report.html").is_file()
    assert f"| transport | `{t}` |" in (copy / "report.md").read_text()
