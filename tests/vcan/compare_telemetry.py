#!/usr/bin/env python3
"""compare_telemetry.py DIR_A DIR_B: compare two session folders' telemetry and truth logs field
by field (decoded with the runner's own hil.runner.telemetry, without its wall-clock fields
UNREPRODUCIBLE and without log timestamps).  Prints every field that differs (first differing
tick, both values) and exits 1 if any does; 0 if the two are bit-identical."""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
from hil.runner import lcmlog, telemetry  # noqa: E402

LOGS = (("telemetry.lcmlog", telemetry.TELEMETRY_CHANNEL, "telemetry_t"),
        ("truth.lcmlog", telemetry.TRUTH_CHANNEL, "plant_truth_t"))


def load(folder, fname, channel, typ):
    events = lcmlog.read(os.path.join(folder, fname), truncated_ok=True)
    return telemetry._type(typ).decode([e.data for e in events if e.channel == channel], channel)


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    differ = 0
    for fname, channel, typ in LOGS:
        a, b = (load(d, fname, channel, typ) for d in argv[1:3])
        print(f"{fname}: {len(a)} and {len(b)} messages")
        if len(a) != len(b):
            differ += 1
            continue
        for k in a.dtype.names:
            if k in telemetry.UNREPRODUCIBLE:
                continue
            x, y = np.asarray(a[k]), np.asarray(b[k])
            if not np.array_equal(x, y):
                i = int(np.argwhere(x != y)[0][0])
                n = int(np.sum(np.any((x != y).reshape(len(x), -1), axis=1)))
                print(f"  {fname} field {k} differs in {n} of {len(x)} messages; first at message {i}: "
                      f"{x[i]} vs {y[i]}")
                differ += 1
    print("identical" if differ == 0 else f"{differ} field(s) differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
