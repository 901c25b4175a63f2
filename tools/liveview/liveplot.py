"""Live plot of a running session for users without Java (docs/live-view.md): the normal force
measured by the controller, its set-point and the error, and the tangential velocity against
its set-point, from the controller telemetry published on LCM by `hil/run --live`.

    python -m tools.liveview.liveplot [--url URL] [--window S]          a window (matplotlib)
    python -m tools.liveview.liveplot --headless --frames N --png F     N frames, no display

The time axis is the controller's tick (simulated time in lockstep, where the session runs
faster than real time and publishes every N-th tick: `hil/run --live-every`).  Headless, a
frame is drawn each time new messages arrived, the last one is written to --png, --dump writes
the samples plotted (JSON), and the exit status is 0 after N frames, 1 when fewer came before
--timeout.  A session's log replays into the plot with lcm-logplayer (see the doc).
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from hil.runner import lcmtype, procs, telemetry  # noqa: E402
from hil.runner.trace import PHASE_NAMES  # noqa: E402
from tools.liveview.listen import Listener  # noqa: E402

FIELDS = ("tick", "phase", "fn", "fn_set", "fn_err", "vt", "vt_ref")


class Samples:
    """The last `window_s` seconds of telemetry.  A reader thread only queues the raw messages
    (drawing a frame takes longer than the socket buffer lasts at a lockstep session's rate);
    take() decodes everything queued at once."""

    def __init__(self, window_s: float, tick_hz: float = 1000.0):
        self.window_ticks = int(window_s * tick_hz)
        self.tick_hz = tick_hz
        self.rows: collections.deque = collections.deque()
        self.queue: collections.deque = collections.deque()
        self.messages = 0
        self.bad = 0

    def take(self) -> int:
        """Decodes the queued messages into rows; returns how many were new."""
        raw = []
        while self.queue:
            raw.append(self.queue.popleft())
        good = []
        for d in raw:  # one message of a wrong size or fingerprint does not hide the others
            try:
                telemetry._type("telemetry_t").decode([d], telemetry.TELEMETRY_CHANNEL)
                good.append(d)
            except lcmtype.LcmTypeError:
                self.bad += 1
        if not good:
            return 0
        a = telemetry._type("telemetry_t").decode(good, telemetry.TELEMETRY_CHANNEL)
        fn_set = a["fn_ref"] - a["fn_ilc"]  # the task's set-point (without the ILC's correction)
        for k in range(len(a)):
            self.rows.append((int(a["tick"][k]), int(a["phase"][k]), float(a["fn"][k]), float(fn_set[k]),
                              float(fn_set[k] - a["fn"][k]), float(a["vt"][k]), float(a["vt_ref"][k])))
        while self.rows and self.rows[-1][0] - self.rows[0][0] > self.window_ticks:
            self.rows.popleft()
        self.messages += len(good)
        return len(good)

    def columns(self) -> dict[str, list]:
        return {k: [r[i] for r in self.rows] for i, k in enumerate(FIELDS)}


def make_figure(plt):
    fig, (ax_f, ax_e, ax_v) = plt.subplots(3, 1, figsize=(8, 7), sharex=True,
                                           gridspec_kw={"height_ratios": [2, 1.3, 1]})
    lines = {
        "fn": ax_f.plot([], [], color="C0", lw=1.2, label="measured $f_n$")[0],
        "fn_set": ax_f.plot([], [], color="k", lw=1.0, ls="--", label="set-point")[0],
        "fn_err": ax_e.plot([], [], color="C3", lw=1.0, label="error = set-point − measured")[0],
        "vt": ax_v.plot([], [], color="C2", lw=1.0, label="$v_t$")[0],
        "vt_ref": ax_v.plot([], [], color="k", lw=1.0, ls="--", label="set-point")[0],
    }
    ax_f.set_ylabel("normal force [N]")
    ax_e.set_ylabel("error [N]")
    ax_e.axhline(0.0, color="0.6", lw=0.6)
    ax_v.set_ylabel("$v_t$ [mm/s]")
    ax_v.set_xlabel("controller time [s]")
    for ax in (ax_f, ax_e, ax_v):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    title = fig.suptitle("waiting for telemetry …")
    fig.tight_layout()
    return fig, (ax_f, ax_e, ax_v), lines, title


def update(s: Samples, axes, lines, title) -> None:
    c = s.columns()
    if not c["tick"]:
        return
    t = [k / s.tick_hz for k in c["tick"]]
    for k in ("fn", "fn_set", "fn_err"):
        lines[k].set_data(t, c[k])
    for k in ("vt", "vt_ref"):
        lines[k].set_data(t, [v * 1e3 for v in c[k]])
    for ax, keys, scale in ((axes[0], ("fn", "fn_set"), 1.0), (axes[1], ("fn_err",), 1.0),
                            (axes[2], ("vt", "vt_ref"), 1e3)):
        vals = np.array([v * scale for k in keys for v in c[k]])
        # the error on its own, robust scale (0.5 % .. 99.5 % of the window): not squashed by the
        # force's 0-24 N, nor by the one-tick steps of the set-point at contact and retract
        lo, hi = (np.percentile(vals, [0.5, 99.5]) if keys == ("fn_err",) else (vals.min(), vals.max()))
        pad = max(0.05 * (hi - lo), 0.05 if keys == ("fn_err",) else 0.5)
        ax.set_ylim(lo - pad, hi + pad)
    axes[0].set_xlim(t[0], max(t[-1], t[0] + 1e-3))
    phase = PHASE_NAMES.get(c["phase"][-1], str(c["phase"][-1]))
    title.set_text(f"tick {c['tick'][-1]} ({phase}), {s.messages} messages, "
                   f"error {c['fn_err'][-1]:+.3f} N")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.liveview.liveplot", description=__doc__.split("\n")[0])
    ap.add_argument("--url", default=procs.LIVE_URL, help=f"LCM URL (default {procs.LIVE_URL}, as hil/run --live)")
    ap.add_argument("--channel", default=telemetry.TELEMETRY_CHANNEL)
    ap.add_argument("--window", type=float, default=10.0, metavar="S", help="seconds of controller time shown (10)")
    ap.add_argument("--headless", action="store_true", help="no display (Agg): draw --frames frames and exit")
    ap.add_argument("--frames", type=int, default=0, metavar="N", help="stop after N frames (0: run until closed)")
    ap.add_argument("--timeout", type=float, default=60.0, metavar="S", help="headless: give up after S wall seconds (60)")
    ap.add_argument("--png", help="write the last frame to this PNG")
    ap.add_argument("--dump", help="write the samples of the last frame to this JSON file")
    a = ap.parse_args(argv)
    if procs.check_live_url(a.url):
        print(f"liveplot: --url: {procs.check_live_url(a.url)}", file=sys.stderr)
        return 2
    if a.window <= 0 or a.frames < 0 or a.timeout <= 0:
        print(f"liveplot: --window {a.window:g}, --frames {a.frames}, --timeout {a.timeout:g}: expected "
              f"window > 0, frames >= 0, timeout > 0", file=sys.stderr)
        return 2
    if a.headless and a.frames == 0:
        print("liveplot: --headless needs --frames N (N >= 1)", file=sys.stderr)
        return 2
    import matplotlib
    if a.headless:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = Samples(a.window)
    sub = Listener(a.url, a.channel, lambda ch, data: s.queue.append(data))
    print(f"liveplot: listening on {a.url}, channel {a.channel}", flush=True)
    fig, axes, lines, title = make_figure(plt)
    if not a.headless:
        plt.show(block=False)
    frames, t0 = 0, time.monotonic()
    while True:
        if a.headless and time.monotonic() - t0 > a.timeout:
            break
        if not a.headless and not plt.fignum_exists(fig.number):
            break
        if s.take():
            update(s, axes, lines, title)
            frames += 1
            if a.headless:
                fig.canvas.draw()
            else:
                fig.canvas.draw_idle()
        if not a.headless:
            plt.pause(0.05)
        else:
            time.sleep(0.02)
        if a.frames and frames >= a.frames:
            break
    sub.close()
    s.take()
    if a.png:
        fig.savefig(a.png, dpi=90)
    if a.dump:
        with open(a.dump, "w", encoding="utf-8") as fh:
            json.dump({"frames": frames, "messages": s.messages, "undecodable": s.bad, **s.columns()}, fh)
    print(f"liveplot: {frames} frame(s), {s.messages} message(s) on {a.channel}, {s.bad} undecodable"
          + (f", last tick {s.rows[-1][0]}" if s.rows else "") + f", backend {matplotlib.get_backend()}", flush=True)
    if a.frames and frames < a.frames:
        print(f"liveplot: only {frames} of {a.frames} frame(s) within {a.timeout:g} s"
              + ("" if s.messages else f" (nothing published on {a.url}: is the session run with --live?)"),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
