"""tests/report: the session export, the HTML report in headless Chromium, `make help`, hil/run's
--help / --analyze messages, the plots' scales.  One real session (hil/scenarios/test/report-short.toml:
scara-fc and scara-plant over the LCM tunnel, lockstep, ILC on, 2 repetitions) is run once and shared."""
import os
import shutil
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rsupport import BUILD, HIL_RUN, SCENARIO, run  # noqa: E402


@pytest.fixture(scope="session")
def session_dir(tmp_path_factory):
    """A real session folder (the processes built by the test target's prerequisites)."""
    out = tmp_path_factory.mktemp("report") / "session"
    r = run([HIL_RUN, SCENARIO, "--build", BUILD, "--no-build", "--out", str(out), "--quiet"], timeout=300)
    assert r.returncode == 0, f"the session failed (exit {r.returncode}):\n{r.stdout}\n{r.stderr}"
    return out


@pytest.fixture(scope="session")
def chromium():
    exe = shutil.which("chromium")
    # the standard is the real browser: `make test-report` installs it (deps-report); a missing
    # one is a failure that says how to get it, not a skip
    assert exe, "chromium not found: run `make deps-report` (tools/deps/debian-report.txt)"
    return exe
