"""tests/report's helpers (not in conftest.py: tests/runner has a conftest module of its own)."""
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
BUILD = os.environ.get("BUILD", "build")
HIL_RUN = os.path.join(ROOT, "hil", "run")
SCENARIO = os.path.join(ROOT, "hil", "scenarios", "test", "report-short.toml")


def run(args, **kw):
    env = dict(os.environ, HIL_PYTHON=sys.executable)
    return subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env, **kw)
