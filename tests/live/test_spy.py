"""lcm-spy, under Xvfb, decodes a live session with the project's types jar (make spy-jar).

lcm-spy itself (lcm.spy.Spy from the venv's lcm.jar, what `make spy` starts) runs in a probe
JVM (tests/live/SpyProbe.java) that reads the channel table off lcm-spy's window: with the types
jar, SCARA_TELEMETRY is decoded as telemetry_t and SCARA_TRUTH as plant_truth_t, with no
undecodable message; a second lcm-spy without the jar, on the same messages, shows "??": the
check can fail when the jar is missing or its types do not match the messages' fingerprints.
"""
import os
import subprocess
import tempfile
import time

import livecommon as lc

CHANNELS = ("SCARA_TELEMETRY", "SCARA_TRUTH")


class Probe(lc.Started):
    """lcm-spy in the probe JVM (SpyProbe: READY once its window is up, then the table's rows)."""

    def __init__(self, cp: str, url: str, display: str, min_msgs: int):
        super().__init__(["java", "-Djava.net.preferIPv4Stack=true", "-Xmx128m", "-cp", cp, "SpyProbe", "120",
                          str(min_msgs), ",".join(CHANNELS), f"--lcm-url={url}"], "READY",
                         env=dict(os.environ, DISPLAY=display))

    def rows(self) -> dict[str, tuple[str, int, int]]:
        out = {}
        for ln in self.lines:
            if ln.startswith("ROW\t"):
                _, ch, typ, n, bad = ln.split("\t")
                out[ch] = (typ, int(n), int(bad))
        return out


def test_lcm_spy_decodes_a_live_session():
    with tempfile.TemporaryDirectory() as d:
        cls = os.path.join(d, "probe")
        os.makedirs(cls)
        cp0 = lc.spy_classpath([])
        subprocess.run(["javac", "-nowarn", "-cp", cp0, "-d", cls,
                        os.path.join(lc.ROOT, "tests", "live", "SpyProbe.java")], check=True)
        url = lc.free_url()
        with lc.xvfb() as display:
            with_types = Probe(lc.spy_classpath([lc.spy_jar(), cls]), url, display, 100)
            without = Probe(lc.spy_classpath([cls]), url, display, 100)
            for p in (with_types, without):
                p.wait_ready(120)  # NO-TABLE instead: lcm-spy's window has no channel table
            t0 = time.monotonic()
            lc.run_session(os.path.join(d, "s"), "--live", url)  # every 10th tick: 393 messages per channel
            rc1, rc0 = with_types.finish(), without.finish()
            wall = time.monotonic() - t0
        rows = with_types.rows()
        print(f"lcm-spy with the types jar: {rows}; without: {without.rows()} ({wall:.1f} s)")
        assert rc1 == 0 and set(CHANNELS) <= set(rows), \
            f"lcm-spy did not list {CHANNELS} with 100+ messages each (exit {rc1}): {rows}"
        assert rows["SCARA_TELEMETRY"][0] == "telemetry_t", f"SCARA_TELEMETRY decoded as {rows['SCARA_TELEMETRY'][0]}"
        assert rows["SCARA_TRUTH"][0] == "plant_truth_t", f"SCARA_TRUTH decoded as {rows['SCARA_TRUTH'][0]}"
        for ch in CHANNELS:
            assert rows[ch][2] == 0, f"{ch}: lcm-spy counted {rows[ch][2]} undecodable messages"
            assert rows[ch][1] <= 393, f"{ch}: {rows[ch][1]} messages, more than the session's 393 published"
        bare = without.rows()
        assert rc0 == 0 and all(bare[ch][0].startswith("??") for ch in CHANNELS), \
            f"lcm-spy without the types jar should show ?? (unknown type): {bare}"


def test_make_spy_starts_with_the_types():
    """`make spy` (the venv's lcm-spy script + CLASSPATH) starts and finds the 4 project types."""
    url = lc.free_url()
    with lc.xvfb() as display:
        # not the calling make's flags (jobserver descriptors this process does not pass on)
        env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
        env["DISPLAY"] = display
        spy = lc.Started(["make", "--no-print-directory", "-s", f"BUILD={lc.BUILD}", "spy", f"LIVE_URL={url}"],
                         "plugins", env=env, start_new_session=True)  # "Found N plugins": started
        spy.ready.wait(90)
        alive = spy.p.poll() is None
        try:
            os.killpg(spy.p.pid, 15)  # make, its shell and lcm-spy's JVM: this test's own process group
        except ProcessLookupError:
            pass  # it exited early: reported by the assertion below
        spy.finish(20)
        lines = spy.lines
    found = [ln for ln in lines if ln.startswith("Found") and "LCM types" in ln]
    assert alive, "make spy exited early:\n" + "\n".join(lines[-20:])
    assert found == ["Found 4 LCM types"], f"lcm-spy found {found} (expected the 4 of hil/lcm/):\n" + "\n".join(lines[-20:])
