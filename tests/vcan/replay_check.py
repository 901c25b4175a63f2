"""Reads candump -L logs with python-can and cantools (tests/vcan/test-hil-vcan.sh).

  replay_check.py replay DBC SOURCE CAPTURE
      CAPTURE is what candump recorded on vcan0 while canplayer replayed SOURCE (a session's
      bus.candump, any interface): the same frames in the same order (id, data, FD, BRS; the
      kernel's FDF flag is not compared), every captured frame decoded by cantools with the
      DBC, the capture's time stamps never decreasing and spanning at least 90 % of the
      source's (canplayer keeps the log's timing: the stamps are wall-clock and monotonic), the
      SYNC counters 1..240 in order and the heartbeats' NMT states pre-operational, operational,
      stopped.  Runs where the capture was made (in the guest, on the vcan path).
  replay_check.py same A B
      A and B are two lockstep sessions' logs of the same scenario and seed on different
      transports: the same frames after the time stamp (the interface name aside), and every
      stamp of B the stamp of A plus one constant (the sessions' time bases).
Prints one summary line ending in ", N problems"; exit status 1 if N > 0.
"""
import sys

import can
import cantools

STATES = {0: 'boot-up', 4: 'stopped', 5: 'operational', 127: 'pre-operational'}


def read(path):
    return list(can.CanutilsLogReader(path))


def replay(dbc, source, capture):
    db = cantools.database.load_file(dbc)
    src, cap = read(source), read(capture)
    problems = []
    if len(src) != len(cap):
        problems.append(f'{len(src)} frames in {source}, {len(cap)} captured')
    for i, (a, b) in enumerate(zip(src, cap)):
        if (a.arbitration_id, bytes(a.data), a.is_fd, a.bitrate_switch) != \
                (b.arbitration_id, bytes(b.data), b.is_fd, b.bitrate_switch):
            problems.append(f'frame {i}: {a} logged, {b} captured')
            break
    decoded = 0
    syncs, states = [], {}
    for m in cap:
        try:
            msg = db.get_message_by_frame_id(m.arbitration_id)
            sig = msg.decode(bytes(m.data), decode_choices=False)
        except (KeyError, cantools.database.DecodeError) as e:
            problems.append(f'captured frame {m}: cantools: {e}')
            continue
        decoded += 1
        if msg.name == 'SYNC':
            syncs.append(sig['Counter'])
        elif msg.name.startswith('Heartbeat_'):
            seq = states.setdefault(msg.name, [])
            if not seq or seq[-1] != sig['State']:
                seq.append(sig['State'])
    t = [m.timestamp for m in cap]
    if any(b < a for a, b in zip(t, t[1:])):
        problems.append('the capture\'s time stamps go back')
    span_src = src[-1].timestamp - src[0].timestamp if src else 0.0
    span_cap = t[-1] - t[0] if t else 0.0
    if span_cap < 0.9 * span_src:
        problems.append(f'the capture spans {span_cap:.3f} s, the log {span_src:.3f} s')
    if syncs != [k % 240 + 1 for k in range(len(syncs))] or not syncs:
        problems.append(f'SYNC counters not 1, 2, ... (mod 240) in order: {syncs[:5]}...')
    for name, seq in sorted(states.items()):
        if seq != [127, 5, 4]:
            problems.append(f'{name}: states {[STATES.get(s, s) for s in seq]}, expected '
                            'pre-operational, operational, stopped')
    if len(states) != 4:
        problems.append(f'heartbeats of {len(states)} nodes, expected 4')
    for p in problems[:10]:
        print(f'replay_check: {p}')
    print(f'replay_check: {len(src)} frames logged, {len(cap)} captured, {decoded} decoded by '
          f'cantools, {len(syncs)} SYNCs, span {span_src:.3f} s logged / {span_cap:.3f} s '
          f'captured, {len(problems)} problems')
    return 1 if problems else 0


def same(a, b):
    la, lb = [], []
    for path, out in ((a, la), (b, lb)):
        with open(path) as f:
            for line in f:
                stamp, iface, frame = line.split()
                out.append((round(float(stamp[1:-1]) * 1e6), frame))
    problems = []
    if [f for _, f in la] != [f for _, f in lb]:
        i = next((k for k, (x, y) in enumerate(zip(la, lb)) if x[1] != y[1]), min(len(la), len(lb)))
        problems.append(f'the frames differ from line {i + 1} on ({len(la)} and {len(lb)} lines)')
    shifts = {y[0] - x[0] for x, y in zip(la, lb)}
    if len(shifts) != 1:
        problems.append(f'{len(shifts)} different time stamp shifts (expected one)')
    for p in problems:
        print(f'replay_check: {p}')
    print(f'replay_check: {a} and {b}: {len(la)} and {len(lb)} frames, '
          f'{len(problems)} problems')
    return 1 if problems else 0


def main(argv):
    if len(argv) == 4 and argv[0] == 'replay':
        return replay(*argv[1:])
    if len(argv) == 3 and argv[0] == 'same':
        return same(*argv[1:])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
