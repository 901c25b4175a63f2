"""From the session's LCM logs to a Trace.

Decoders are registered per LCM channel: each turns the channel's events into trace columns
(numpy arrays, one value per tick, plus the tick column).  The firmware's telemetry channel gives
the controller columns; the plant's ground-truth channel, when present, is joined by tick.

RUNNER_TEST channel: a fixed-layout record used by the runner's own tests (fake processes); it is
not a project message type.  Layout: 8-byte magic b"HILTEST1", then the trace.COLUMNS and
trace.TRUTH_COLUMNS in order, each a big-endian float64.
"""
from __future__ import annotations

import os
from typing import Callable

import numpy as np

from . import lcmlog, lcmtype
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


LCM_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lcm")
TELEMETRY_CHANNEL = "SCARA_TELEMETRY"  # scara.telemetry_t, one per tick (hil/lcm/telemetry_t.lcm)
TRUTH_CHANNEL = "SCARA_TRUTH"  # scara.plant_truth_t, one per SYNC (hil/lcm/plant_truth_t.lcm)
_TYPES: dict[str, lcmtype.LcmStruct] = {}


def _type(name: str) -> lcmtype.LcmStruct:
    if name not in _TYPES:
        _TYPES[name] = lcmtype.LcmStruct(os.path.join(LCM_DIR, f"{name}.lcm"))
    return _TYPES[name]


def _decode_telemetry(events: list[lcmlog.Event]) -> dict[str, np.ndarray]:
    a = _type("telemetry_t").decode([e.data for e in events], TELEMETRY_CHANNEL)
    return {
        "tick": a["tick"], "rep": a["rep"], "phase": a["phase"], "fn": a["fn"],
        # nominal set-point = commanded set-point minus the ILC correction (paper eq. 14)
        "fn_ref": a["fn_ref"] - a["fn_ilc"], "fn_cmd": a["fn_ref"],
        "vt": a["vt"], "vt_ref": a["vt_ref"], "x": a["x"], "y": a["y"],
        "q1": a["q"][:, 0], "q2": a["q"][:, 1], "theta": a["theta"], "fault": a["fault"],
        "frames_lost": a["frames_lost"], "crc_errors": a["crc_errors"], "stale_frames": a["stale_frames"],
        "alive_errors": a["alive_errors"], "deadline_misses": a["deadline_misses"],
        "exec_us": a["exec_us"], "jitter_us": a["jitter_us"],
    }


def _decode_truth(events: list[lcmlog.Event]) -> dict[str, np.ndarray]:
    a = _type("plant_truth_t").decode([e.data for e in events], TRUTH_CHANNEL)
    # the contact force ON the probe along the workpiece's outward normal = the normal force
    # the probe exerts on the workpiece; 0 without contact
    fn = np.sum(a["contact_force"] * a["contact_normal"], axis=1)
    fn = np.where(a["in_contact"] != 0, fn, 0.0)
    return {"tick": a["tick"], "fn_true": fn, "x_true": a["tip"][:, 0], "y_true": a["tip"][:, 1]}


# channel -> (role, decoder); role "controller" gives COLUMNS, "truth" gives TRUTH_COLUMNS + tick
DECODERS: dict[str, tuple[str, Callable[[list[lcmlog.Event]], dict[str, np.ndarray]]]] = {
    TEST_CHANNEL: ("controller", _decode_test),
    TELEMETRY_CHANNEL: ("controller", _decode_telemetry),
    TRUTH_CHANNEL: ("truth", _decode_truth),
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
    try:
        cols = DECODERS[ctl[0]][1](by_ch[ctl[0]])
    except lcmtype.LcmTypeError as e:
        raise lcmlog.LogError(str(e)) from None
    truth = [ch for ch in by_ch if DECODERS[ch][0] == "truth"]
    if truth:
        try:
            tc = DECODERS[truth[0]][1](by_ch[truth[0]])
        except lcmtype.LcmTypeError as e:
            raise lcmlog.LogError(str(e)) from None
        pos = {int(t): i for i, t in enumerate(tc["tick"])}
        idx = np.array([pos.get(int(t), -1) for t in cols["tick"]], dtype=np.int64)
        for c in TRUTH_COLUMNS:
            v = np.full(len(idx), np.nan)
            ok = idx >= 0
            v[ok] = tc[c][idx[ok]]
            cols[c] = v
    return Trace(cols, tick_hz)


def read_trace(paths: list[str], tick_hz: float = 1000.0, truncated: list | None = None) -> Trace:
    """The trace of a session's logs.  With a list for truncated, a last event cut short (a
    process killed mid-write) is dropped and the log's name appended to the list."""
    events: list[lcmlog.Event] = []
    for p in paths:
        events += lcmlog.read(p, truncated_ok=truncated is not None)
        if truncated is not None and lcmlog.read.leftover:
            truncated.append(os.path.basename(p))
    return trace_from_events(events, tick_hz)


# fields that depend on the wall clock or the machine's speed, left out of the content hash
UNREPRODUCIBLE = {"utime", "exec_us", "jitter_us", "_fingerprint"}


def content_hash(paths: list[str]) -> str | None:
    """SHA-256 over the decoded telemetry and truth messages in order, without the fields that
    depend on the wall clock (UNREPRODUCIBLE) and without the log's event timestamps: two
    lockstep sessions with the same seed must give the same hash (bit-reproducible)."""
    import hashlib
    h = hashlib.sha256()
    seen = False
    events: list[lcmlog.Event] = []
    for p in paths:
        if os.path.isfile(p):
            events += lcmlog.read(p, truncated_ok=True)
    for ch, typ in ((TELEMETRY_CHANNEL, "telemetry_t"), (TRUTH_CHANNEL, "plant_truth_t")):
        data = [e.data for e in events if e.channel == ch]
        if not data:
            continue
        a = _type(typ).decode(data, ch)
        for name in a.dtype.names:
            if name not in UNREPRODUCIBLE:
                h.update(name.encode())
                h.update(np.ascontiguousarray(a[name]).tobytes())
        seen = True
    return h.hexdigest() if seen else None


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
        try:
            cols = DECODERS[evs[0].channel][1](evs)
        except lcmtype.LcmTypeError as e:
            raise lcmlog.LogError(str(e)) from None
        self.ticks += len(evs)
        return cols
