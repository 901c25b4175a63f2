"""Shared by tests/live/test_*.py: a private LCM URL, an Xvfb display, a tiny session."""
import contextlib
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("BUILD", "build")
PY = sys.executable
TINY = os.path.join(ROOT, "tests", "live", "data", "tiny.toml")
sys.path.insert(0, ROOT)
from hil.runner import procs  # noqa: E402


def free_url() -> str:
    """An LCM URL (TTL 0) on a UDP port no socket uses: concurrent tests do not hear each other."""
    return f"udpm://239.255.76.67:{procs.free_udp_port(28000, 32000, 'the live view test')}?ttl=0"


def lcm_java_dir() -> str:
    d = os.environ.get("LCM_JAVA_DIR")
    if not d:
        import lcm
        d = os.path.realpath(os.path.join(os.path.dirname(lcm.__file__), "..", "share", "java"))
    return d


def spy_classpath(extra: list[str]) -> str:
    d = lcm_java_dir()
    jars = [os.path.join(d, j) for j in ("lcm.jar", "jchart2d-3.2.2.jar", "xmlgraphics-commons-1.3.1.jar",
                                         "jide-oss-2.9.7.jar")]
    missing = [j for j in jars if not os.path.isfile(j)]
    assert not missing, f"lcm-spy's jars are missing: {missing} (the venv's lcm wheel; make deps)"
    return ":".join(jars + extra)


def spy_jar() -> str:
    j = os.environ.get("SPY_JAR") or os.path.join(ROOT, BUILD, "gen", "java", "scara_lcm_types.jar")
    assert os.path.isfile(j), f"{j} is missing (make BUILD={BUILD} spy-jar)"
    return j


@contextlib.contextmanager
def xvfb():
    """An Xvfb server on a free display; yields the DISPLAY value."""
    for n in range(90 + os.getpid() % 50, 400):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            break
    p = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.monotonic()
        while not os.path.exists(f"/tmp/.X11-unix/X{n}"):
            assert p.poll() is None, f"Xvfb :{n} exited with {p.returncode}"
            assert time.monotonic() - t0 < 20, f"Xvfb :{n} did not start in 20 s"
            time.sleep(0.05)
        yield f":{n}"
    finally:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run_session(out: str, *extra: str) -> subprocess.CompletedProcess:
    """The tiny lockstep session (tests/live/data/tiny.toml) into `out`."""
    r = subprocess.run([os.path.join(ROOT, "hil", "run"), TINY, "--no-build", "--build", BUILD, "--out", out,
                        "--force", "--quiet", *extra], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, f"hil/run {' '.join(extra)} exited {r.returncode}: {r.stdout[-800:]} {r.stderr[-800:]}"
    return r
