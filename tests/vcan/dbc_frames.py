#!/usr/bin/env python3
"""DBC frames over vcan0 and back: the decode check of tests/vcan/test-vcan.sh.

  dbc_frames.py gen DBC FRAMES EXPECTED [--per-message K]
      For every message of DBC, K frames with seeded pseudo-random signal values (within each
      signal's range, on its scale grid), encoded with cantools; FRAMES gets one cansend
      argument per line (ID##<flags><data> for CAN FD messages, ID#<data> for classic ones),
      EXPECTED the values as JSON.
  dbc_frames.py check DBC CANDUMP_LOG EXPECTED
      Reads a `candump -L` log with python-can (CanutilsLogReader), keeps the frames whose IDs
      the DBC defines, decodes every one with cantools and compares it, in order, with
      EXPECTED (each signal within half a scale step).  Prints one line per message; exit 1 if
      a frame is missing, extra, undecodable or different.
"""
import json
import random
import sys

import can
import cantools


def gen(dbc, frames_path, expected_path, per_message):
    db = cantools.database.load_file(dbc)
    rng = random.Random(20261213)
    lines, expected = [], []
    for msg in db.messages:
        for _ in range(per_message):
            values = {}
            for sig in msg.signals:
                if sig.choices:
                    values[sig.name] = int(rng.choice(list(sig.choices.keys())))
                    continue
                scale = sig.scale or 1
                lo = sig.minimum if sig.minimum is not None else (sig.offset)
                hi = sig.maximum if sig.maximum is not None else (sig.offset + scale * (2 ** min(sig.length, 16) - 1))
                steps = int((hi - lo) / scale)
                raw = rng.randint(0, max(steps, 0))
                v = lo + raw * scale
                values[sig.name] = int(round(v)) if float(scale).is_integer() and float(lo).is_integer() else v
            data = msg.encode(values, strict=True)
            if msg.is_fd:
                lines.append(f"{msg.frame_id:03X}##0{data.hex().upper()}")
            else:
                lines.append(f"{msg.frame_id:03X}#{data.hex().upper()}")
            expected.append({"id": msg.frame_id, "name": msg.name, "values": values})
    with open(frames_path, "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(expected_path, "w") as f:
        json.dump(expected, f, indent=1)
    print(f"dbc_frames: {len(lines)} frames of {len(db.messages)} messages from {dbc}")


def check(dbc, log_path, expected_path):
    db = cantools.database.load_file(dbc)
    ids = {m.frame_id for m in db.messages}
    with open(expected_path) as f:
        expected = json.load(f)
    got = [m for m in can.CanutilsLogReader(log_path) if m.arbitration_id in ids]
    bad = 0
    if len(got) != len(expected):
        print(f"dbc_frames: {len(got)} DBC frames in {log_path}, expected {len(expected)}")
        bad += 1
    per_msg = {}
    for i, (frame, exp) in enumerate(zip(got, expected)):
        msg = db.get_message_by_frame_id(exp["id"])
        ok = frame.arbitration_id == exp["id"]
        why = "" if ok else f"ID {frame.arbitration_id:03X}, expected {exp['id']:03X}"
        if ok and frame.is_fd != msg.is_fd:
            ok, why = False, f"is_fd {frame.is_fd}, the DBC says {msg.is_fd}"
        if ok:
            try:
                dec = msg.decode(bytes(frame.data), decode_choices=False, scaling=True)
            except Exception as exc:  # cantools raises several types; any is a failure here
                ok, why = False, f"cantools cannot decode it: {exc}"
        if ok:
            for sig in msg.signals:
                tol = abs(sig.scale or 1) / 2
                if abs(float(dec[sig.name]) - float(exp["values"][sig.name])) > tol:
                    ok, why = False, f"{sig.name} = {dec[sig.name]}, sent {exp['values'][sig.name]}"
                    break
        n_ok, n = per_msg.get(exp["name"], (0, 0))
        per_msg[exp["name"]] = (n_ok + ok, n + 1)
        if not ok:
            bad += 1
            print(f"dbc_frames: frame {i} ({exp['name']}): {why}")
    for name, (n_ok, n) in per_msg.items():
        print(f"dbc_frames: {name}: {n_ok}/{n} frames decoded as sent")
    print(f"dbc_frames: {len(got)} frames checked, {bad} problems")
    return 1 if bad else 0


def main(argv):
    if len(argv) >= 5 and argv[1] == "gen":
        k = 3
        if len(argv) == 7 and argv[5] == "--per-message":
            k = int(argv[6])
        gen(argv[2], argv[3], argv[4], k)
        return 0
    if len(argv) == 5 and argv[1] == "check":
        return check(argv[2], argv[3], argv[4])
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
