"""The session trace: one row per controller tick, the columns the metrics and plots need.

A Trace is built from the telemetry log (telemetry.py) or, in tests, synthesised.  Columns
(numpy arrays, all the same length, SI units):

  tick            controller tick counter (1 kHz); consecutive ticks differ by 1 (no gaps)
  rep             repetition the tick belongs to, 1-based (0 = before the first approach)
  phase           firmware phase code (PHASE_* below)
  fn              measured normal force, as the firmware sees it [N]
  fn_ref          nominal normal-force set-point: the set-point after its ramp, *without* the ILC
                  correction (paper eq. 14: the error is against the nominal set-point) [N]
  fn_cmd          set-point actually commanded = fn_ref + ILC correction [N]
  vt, vt_ref      tangential velocity and its set-point [m/s]
  x, y            probe position from forward kinematics [m]
  q1, q2          joint angles [rad]
  theta           task-frame normal direction (paper eq. 1) [rad]
  fault           latched fault code, 0 = none
  frames_lost     cumulative count of frames not received in their tick
  crc_errors      cumulative count of frames refused for a bad CRC
  stale_frames    cumulative count of sensor samples missing at the deadline of their tick
  alive_errors    cumulative count of frames with a repeated or out-of-sequence alive counter
  deadline_misses cumulative count of ticks that missed their deadline (realtime)
Optional ground truth from the plant (NaN where absent):
  fn_true         true normal contact force [N]
  x_true, y_true  true contact point / probe position [m]
"""
from __future__ import annotations

import dataclasses

import numpy as np

from hil.facts import (PHASE_APPROACH, PHASE_FAULT, PHASE_IDLE, PHASE_NAMES,  # noqa: F401
                       PHASE_RETRACT, PHASE_RETURN, PHASE_TRACK)  # firmware/facts/phases.csv

COLUMNS = ("tick", "rep", "phase", "fn", "fn_ref", "fn_cmd", "vt", "vt_ref", "x", "y", "q1", "q2",
           "theta", "fault", "frames_lost", "crc_errors", "stale_frames", "alive_errors",
           "deadline_misses")
COUNTERS = ("frames_lost", "crc_errors", "stale_frames", "alive_errors", "deadline_misses")
TRUTH_COLUMNS = ("fn_true", "x_true", "y_true")
OPTIONAL_COLUMNS = ("exec_us", "jitter_us")  # NaN where the telemetry lacks them
INT_COLUMNS = ("tick", "rep", "phase", "fault") + COUNTERS


@dataclasses.dataclass
class Trace:
    cols: dict[str, np.ndarray]
    tick_hz: float = 1000.0

    def __post_init__(self) -> None:
        missing = [c for c in COLUMNS if c not in self.cols]
        if missing:
            raise ValueError(f"trace: missing column(s) {', '.join(missing)}")
        n = len(self.cols["tick"])
        for c, v in list(self.cols.items()):
            v = np.asarray(v, dtype=np.int64 if c in INT_COLUMNS else np.float64)
            if v.shape != (n,):
                raise ValueError(f"trace: column {c} has shape {v.shape}, expected ({n},)")
            self.cols[c] = v
        for c in TRUTH_COLUMNS + OPTIONAL_COLUMNS:
            if c not in self.cols:
                self.cols[c] = np.full(n, np.nan)

    def __getitem__(self, c: str) -> np.ndarray:
        return self.cols[c]

    def __len__(self) -> int:
        return len(self.cols["tick"])

    @property
    def has_truth(self) -> bool:
        return bool(np.isfinite(self.cols["fn_true"]).any())

    def tick_gaps(self) -> int:
        """Ticks missing from the log (a lossless log has none)."""
        t = self.cols["tick"]
        if len(t) < 2:
            return 0
        d = np.diff(t)
        return int(np.sum(np.where(d > 1, d - 1, 0)) + np.sum(d < 1))

    def sim_time_s(self) -> float:
        return len(self) / self.tick_hz

    def select(self, mask: np.ndarray) -> "Trace":
        return Trace({c: v[mask] for c, v in self.cols.items()}, self.tick_hz)

    def repetitions(self) -> list[int]:
        r = np.unique(self.cols["rep"])
        return [int(v) for v in r if v > 0]
