"""From the session's LCM logs to a Trace.

Decoders are registered per LCM channel: each turns the channel's events into trace columns
(numpy arrays, one value per tick, plus the tick column).  The firmware's telemetry channel gives
the controller columns; the plant's ground-truth channel, when present, is joined by tick.

RUNNER_TEST channel: a fixed-layout record used by the runner's own tests (fake processes); it is
not a project message type.  Layout: 8-byte magic b"HILTEST1", then the trace.COLUMNS and
trace.TRUTH_COLUMNS in order, each a big-endian float64.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from . import lcmlog
from .trace import COLUMNS, TRUTH_COLUMNS, Trace

TEST_CHANNEL = "RUNNER_TEST"
TEST_MAGIC = b"HILTEST1"
TEST_DTYPE = np.dtype([("magic", "S8")] + [(c, ">f8") for c in COLUMNS + TRUTH_COLUMNS])


def encode_test_record(row: dict) -> bytes:
    rec = np.zeros(1, dtype=TEST_DTYPE)
    rec["magic"] = TEST_MAGIC
    for c in COLUMNS + TRUTH_COLUMNS:
        rec[c] = row.get(c, np.nan if c in TRUTH_COLUMNS else 0.0)
    return rec.tobytes()


def _decode_test(events: list[lcmlog.Event]) -> dict[str, np.ndarray]:
    if not events:
        return {}
    sizes = {len(e.data) for e in events}
    if sizes != {TEST_DTYPE.itemsize}:
        raise lcmlog.LogError(f"{TEST_CHANNEL}: records of {sorted(sizes)} bytes, expected {TEST_DTYPE.itemsize}")
    arr = np.frombuffer(b"".join(e.data for e in events), dtype=TEST_DTYPE)
    if not np.all(arr["magic"] == TEST_MAGIC):
        raise lcmlog.LogError(f"{TEST_CHANNEL}: bad record magic")
    return {c: arr[c].astype(np.float64) for c in COLUMNS + TRUTH_COLUMNS}


# channel -> (role, decoder); role "controller" gives COLUMNS, "truth" gives TRUTH_COLUMNS + tick
DECODERS: dict[str, tuple[str, Callable[[list[lcmlog.Event]], dict[str, np.ndarray]]]] = {
    TEST_CHANNEL: ("controller", _decode_test),
}


def trace_from_events(events: list[lcmlog.Event], tick_hz: float = 1000.0) -> Trace:
    by_ch: dict[str, list[lcmlog.Event]] = {}
    for e in events:
        if e.channel in DECODERS:
            by_ch.setdefault(e.channel, []).append(e)
    ctl = [ch for ch in by_ch if DECODERS[ch][0] == "controller"]
    if not ctl:
        known = ", ".join(sorted(DECODERS))
        seen = ", ".join(sorted({e.channel for e in events})) or "none"
        raise lcmlog.LogError(f"no controller telemetry in the log (channels seen: {seen}; "
                              f"the runner reads: {known})")
    cols = DECODERS[ctl[0]][1](by_ch[ctl[0]])
    truth = [ch for ch in by_ch if DECODERS[ch][0] == "truth"]
    if truth:
        tc = DECODERS[truth[0]][1](by_ch[truth[0]])
        pos = {int(t): i for i, t in enumerate(tc["tick"])}
        idx = np.array([pos.get(int(t), -1) for t in cols["tick"]], dtype=np.int64)
        for c in TRUTH_COLUMNS:
            v = np.full(len(idx), np.nan)
            ok = idx >= 0
            v[ok] = tc[c][idx[ok]]
            cols[c] = v
    return Trace(cols, tick_hz)


def read_trace(paths: list[str], tick_hz: float = 1000.0) -> Trace:
    events: list[lcmlog.Event] = []
    for p in paths:
        events += lcmlog.read(p)
    return trace_from_events(events, tick_hz)


class Follower:
    """Follows the controller telemetry while the session runs: sim time, repetition, phase."""

    def __init__(self, path: str):
        self.tail = lcmlog.LogTail(path)
        self.rows: dict[str, list[np.ndarray]] = {}
        self.ticks = 0
        self.rep = 0
        self.last: dict[str, float] = {}

    def poll(self) -> dict[str, np.ndarray] | None:
        """New controller columns since the last poll, or None."""
        evs = [e for e in self.tail.poll() if e.channel in DECODERS and DECODERS[e.channel][0] == "controller"]
        if not evs:
            return None
        cols = DECODERS[evs[0].channel][1](evs)
        self.ticks += len(evs)
        return cols
