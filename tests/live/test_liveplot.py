"""The live plot (tools/liveview/liveplot.py) draws frames from telemetry published on LCM, and
what it plots is the session's telemetry: a session's log is played onto a private URL by
lcm-logplayer (the venv's lcm wheel) and every sample the plot holds is compared with the log's
value at the same tick.  Headless (Agg), and as a window under Xvfb (an interactive back end:
without Tk, matplotlib would silently show no window)."""
import json
import os
import tempfile

import livecommon as lc

from hil.runner import lcmlog, telemetry


def play_into_liveplot(d: str, log: str, args: list[str], env: dict | None = None) -> tuple[dict, list[str]]:
    """Starts liveplot --frames 5 with `args`, plays `log` onto its URL until it exits; returns
    its --dump and its output lines."""
    url = lc.free_url()
    dump = os.path.join(d, "live.json")
    p = lc.Started([lc.PY, "-m", "tools.liveview.liveplot", "--url", url, "--frames", "5", "--timeout", "90",
                    "--dump", dump, *args], "listening on", env=env)
    p.wait_ready(90)
    lc.play_log(url, log, p)
    rc = p.finish(90)
    assert rc == 0, f"liveplot {' '.join(args)} exited {rc}:\n" + "\n".join(p.lines)
    with open(dump, encoding="utf-8") as fh:
        return json.load(fh), p.lines


def test_liveplot_frames_match_the_log():
    with tempfile.TemporaryDirectory() as d:
        s = os.path.join(d, "s")
        lc.run_session(s)
        log = os.path.join(s, "telemetry.lcmlog")
        png = os.path.join(d, "live.png")
        got, _ = play_into_liveplot(d, log, ["--headless", "--png", png])
        assert os.path.getsize(png) > 10000, f"{png}: {os.path.getsize(png)} bytes"
        assert got["frames"] == 5 and got["undecodable"] == 0, f"frames {got['frames']}, undecodable {got['undecodable']}"
        tr = telemetry._decode_telemetry([e for e in lcmlog.read(log) if e.channel == telemetry.TELEMETRY_CHANNEL])
        by_tick = {int(k): i for i, k in enumerate(tr["tick"])}
        assert len(got["tick"]) >= 100, f"only {len(got['tick'])} samples plotted"
        for k, fn, fs in zip(got["tick"], got["fn"], got["fn_set"]):
            i = by_tick[k]
            assert fn == tr["fn"][i] and fs == tr["fn_ref"][i], \
                f"tick {k}: plotted fn {fn}, set-point {fs}; the log has {tr['fn'][i]}, {tr['fn_ref'][i]}"
        print(f"liveplot: {got['frames']} frames, {len(got['tick'])} samples, all equal to the log's")

        with lc.xvfb() as display:
            got, lines = play_into_liveplot(d, log, [], env=dict(os.environ, DISPLAY=display))
        assert got["frames"] == 5, f"window mode: {got['frames']} frames"
        last = [ln for ln in lines if "backend" in ln]
        assert last and not last[-1].lower().endswith("backend agg"), \
            f"window mode ran without an interactive back end (python3-tk missing?): {last}"
        print(f"liveplot window: {last[-1]}")
