"""Lockstep speed of a HIL session: simulated time / wall time, in process (scara-sil on the
loopback bus) and over the LCM tunnel (scara-fc + scara-plant, two processes), with every log a
session writes (telemetry, truth, candump).  `make bench-hil-speed`; figures in docs/bus.md.

Per run it prints the ratio, the CPU time (user + system, all processes and threads: the
figure least disturbed by other jobs on a shared machine), the frames per tick (each one LCM message on the tunnel), and the
voluntary context switches per tick of each process (the wake-ups: a process blocked waiting
for a frame and woken by it), from the kernel's rusage.  The runs alternate SIL / LCM so that
both see the same machine load; the load average is printed before and after.

Each kind of session runs twice per run: as the scheduler likes ("sil", "lcm") and with every
thread of both processes on one CPU ("sil@N", "lcm@N": what `--cpu N` of scara-fc and
scara-plant does; done here with sched_setaffinity before exec, so that builds without the
option can be compared too).

    bench_hil_speed.py [--ticks N] [--runs R] [--workpiece C] [--cpu N] [--bin LABEL=DIR ...]

--bin (repeatable) compares builds in the same run (e.g. before/after a change): each run
alternates every build's SIL and LCM sessions.
"""
import argparse
import os
import random
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import busenv  # noqa: E402

BIN = os.path.join(busenv.BUILD, 'bin')
# the iron disk C at the runner's derived start pose, one long tracking run
PARAMS = """app_dir = -48.576
fn_set = 20
ilc_enable = 1
ilc_gain = 0.5
start_x = 0.260964
start_y = -0.29576
trk_len = 0.3
vt_set = 0.01
"""


def loadavg():
    with open('/proc/loadavg') as f:
        return ' '.join(f.read().split()[:3])


def spawn(argv, log, cpu=None):
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            preexec_fn=pin)


def wait(p):
    _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return ru


def ticks_of(path):
    with open(path) as f:
        out = f.read()
    m = re.search(r'scara-fc: (\d+) ticks; frames rx (\d+) tx (\d+)', out)
    if not m:
        sys.exit(f'bench-hil-speed: no summary in {path}:\n{out[-2000:]}')
    return int(m.group(1)), int(m.group(2)), int(m.group(3))


def common(tmp, tag, ticks, workpiece):
    return ['--timing', 'lockstep', '--workpiece', workpiece, '--start', '0.260964,-0.29576',
            '--params', os.path.join(tmp, 'bench.params'), '--max-ticks', str(ticks),
            '--telemetry-log', os.path.join(tmp, tag + '.tlog'),
            '--truth-log', os.path.join(tmp, tag + '.truth'),
            '--candump', os.path.join(tmp, tag + '.candump')]


def plant_args(argv):
    keep, out, i = {'--timing', '--workpiece', '--start', '--truth-log'}, [], 0
    while i < len(argv):
        if argv[i] in keep:
            out += argv[i:i + 2]
        i += 2
    return out


def fw_args(argv):
    drop, out, i = {'--workpiece', '--start', '--truth-log'}, [], 0
    while i < len(argv):
        if argv[i] not in drop:
            out += argv[i:i + 2]
        i += 2
    return out


def run_sil(BIN, tmp, ticks, workpiece, cpu=None):
    logp = os.path.join(tmp, 'sil.log')
    with open(logp, 'w') as log:
        t0 = time.monotonic()
        p = spawn([os.path.join(BIN, 'scara-sil'), '--transport', 'loopback',
                   *common(tmp, 'sil', ticks, workpiece)], log, cpu)
        ru = wait(p)
        wall = time.monotonic() - t0
    if p.returncode != 0:
        sys.exit(f'bench-hil-speed: scara-sil failed:\n{open(logp).read()[-2000:]}')
    n, rx, tx = ticks_of(logp)
    return {'wall': wall, 'ticks': n, 'frames': (rx + tx) / n, 'csw': {'sil': ru.ru_nvcsw / n},
            'cpu': ru.ru_utime + ru.ru_stime}


def run_lcm(BIN, tmp, ticks, workpiece, cpu=None):
    url = f'lcm:udpm://239.255.76.67:{random.randint(20000, 60000)}?ttl=0'
    argv = common(tmp, 'lcm', ticks, workpiece)
    pl, fl = os.path.join(tmp, 'plant.log'), os.path.join(tmp, 'fw.log')
    with open(pl, 'w') as plog, open(fl, 'w') as flog:
        plant = spawn([os.path.join(BIN, 'scara-plant'), '--transport', url,
                       *plant_args(argv)], plog, cpu)
        t0 = time.monotonic()
        fw = spawn([os.path.join(BIN, 'scara-fc'), '--transport', url, *fw_args(argv)], flog,
                   cpu)
        ru_fw = wait(fw)
        ru_pl = wait(plant)
        wall = time.monotonic() - t0
    if fw.returncode != 0 or plant.returncode != 0:
        sys.exit(f'bench-hil-speed: LCM session failed:\n{open(fl).read()[-2000:]}\n'
                 f'{open(pl).read()[-2000:]}')
    n, rx, tx = ticks_of(fl)
    # the firmware's wall time includes the bring-up (NMT start, heartbeats: up to 100 ms)
    return {'wall': wall, 'ticks': n, 'frames': (rx + tx) / n,
            'csw': {'fw': ru_fw.ru_nvcsw / n, 'plant': ru_pl.ru_nvcsw / n},
            'cpu': ru_fw.ru_utime + ru_fw.ru_stime + ru_pl.ru_utime + ru_pl.ru_stime}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--ticks', type=int, default=10000)
    ap.add_argument('--runs', type=int, default=3)
    ap.add_argument('--workpiece', default='C')
    ap.add_argument('--cpu', type=int, default=min(os.sched_getaffinity(0)),
                    help='the CPU of the pinned sessions (default: the first one allowed)')
    ap.add_argument('--bin', action='append', default=[],
                    help='LABEL=DIR of scara-sil/scara-fc/scara-plant (default: $BUILD/bin)')
    a = ap.parse_args()
    bins = [tuple(b.split('=', 1)) for b in a.bin] or [('', BIN)]
    print(f'bench-hil-speed: {a.ticks} lockstep ticks ({a.ticks / 1000:g} s simulated) per run, '
          f'workpiece {a.workpiece}, all logs on; load average before: {loadavg()} '
          f'({os.cpu_count()} CPUs)')
    c = a.cpu
    kinds = (('sil', lambda *x: run_sil(*x)), (f'sil@{c}', lambda *x: run_sil(*x, cpu=c)),
             ('lcm', lambda *x: run_lcm(*x)), (f'lcm@{c}', lambda *x: run_lcm(*x, cpu=c)))
    res = {(lab, k): [] for lab, _ in bins for k, _ in kinds}
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(tmp, 'bench.params'), 'w') as f:
            f.write(PARAMS)
        for r in range(a.runs):
            for (lab, bdir), (kind, fn) in ((b, k) for k in kinds for b in bins):
                x = fn(bdir, tmp, a.ticks, a.workpiece)
                res[(lab, kind)].append(x)
                sim = x['ticks'] / 1000.0
                csw = ', '.join(f'{k} {v:.2f}' for k, v in x['csw'].items())
                print(f'  run {r + 1} {lab + " " if lab else ""}{kind:5s}: {sim:.1f} s simulated in {x["wall"]:.2f} s wall '
                      f'= {sim / x["wall"]:5.1f}x real time; {x["frames"]:.2f} frames/tick; '
                      f'wake-ups/tick: {csw}; CPU {x["cpu"]:.2f} s; load {loadavg()}')
    for lab, _ in bins:
        for kind, label in (('sil', 'in process (scara-sil, loopback)'),
                            (f'sil@{c}', f'in process, on CPU {c}'),
                            ('lcm', 'two processes over the LCM tunnel'),
                            (f'lcm@{c}', f'two processes over the LCM tunnel, both on CPU {c}')):
            rs = sorted(x['ticks'] / 1000.0 / x['wall'] for x in res[(lab, kind)])
            cpu = sorted(x['cpu'] / x['ticks'] * 1e6 for x in res[(lab, kind)])
            print(f'{lab + ": " if lab else ""}{label}: {rs[0]:.1f}x .. {rs[-1]:.1f}x real time '
                  f'(median {rs[len(rs) // 2]:.1f}x); CPU per tick (all processes) '
                  f'{cpu[0]:.0f} .. {cpu[-1]:.0f} us (median {cpu[len(cpu) // 2]:.0f} us)')
    print(f'load average after: {loadavg()}')


if __name__ == '__main__':
    main()
