"""--cpu N of scara-fc and scara-plant (hil/rt/affinity.c): every thread of the process on
one CPU, liblcm's receive thread included; the same session bits as without it; bad values
refused with the value and what is allowed.
"""
import os
import subprocess
import tempfile
import time

import busenv

BIN = os.path.join(busenv.BUILD, 'bin')
FW, PLANT, SIL = (os.path.join(BIN, n) for n in ('scara-fc', 'scara-plant', 'scara-sil'))
TICKS = 3000


def cpus_allowed(pid):
    """{tid: Cpus_allowed_list} of every thread of pid"""
    out = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{tid}/status') as f:
                for line in f:
                    if line.startswith('Cpus_allowed_list:'):
                        out[tid] = line.split(':', 1)[1].strip()
        except FileNotFoundError:
            pass
    return out


def session(tmp, tag, cpu):
    url = 'lcm:' + busenv.private_lcm_url()
    pin = [] if cpu is None else ['--cpu', str(cpu)]
    p = subprocess.Popen([PLANT, '--transport', url, '--workpiece', 'A', '--truth-log',
                          os.path.join(tmp, tag + '.truth'), *pin],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    f = subprocess.Popen([FW, '--transport', url, '--max-ticks', str(TICKS), '--telemetry-log',
                          os.path.join(tmp, tag + '.tlog'), *pin],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    seen = {}
    try:
        # while the session runs: the threads of both processes (liblcm's receive thread starts
        # when the transport opens, after the pinning)
        t_end = time.monotonic() + 20
        while f.poll() is None and time.monotonic() < t_end:
            for name, proc in (('fw', f), ('plant', p)):
                a = cpus_allowed(proc.pid) if proc.poll() is None else {}
                if len(a) >= 2:
                    seen[name] = a
            if len(seen) == 2:
                break
            time.sleep(0.005)
        fout, _ = f.communicate(timeout=60)
        pout, _ = p.communicate(timeout=30)
    finally:
        for proc in (f, p):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert f.returncode == 0 and p.returncode == 0, fout + pout
    return seen


def test_cpu_pins_every_thread_and_keeps_the_bits():
    cpu = max(os.sched_getaffinity(0))
    with tempfile.TemporaryDirectory() as tmp:
        seen = session(tmp, 'pinned', cpu)
        assert set(seen) == {'fw', 'plant'}, seen
        for name, threads in seen.items():
            assert len(threads) >= 2, (name, threads)  # main + liblcm's receive thread
            assert set(threads.values()) == {str(cpu)}, (name, threads)
        session(tmp, 'free', None)
        for ext in ('tlog', 'truth'):
            with open(os.path.join(tmp, 'pinned.' + ext), 'rb') as a, \
                    open(os.path.join(tmp, 'free.' + ext), 'rb') as b:
                da, db_ = a.read(), b.read()
            assert len(da) > 10000 and da == db_, ext


def test_bad_cpu_values_refused():
    n = os.cpu_count() or 1
    for prog, extra in ((FW, []), (PLANT, ['--workpiece', 'A']), (SIL, ['--workpiece', 'A'])):
        for bad, expect in (('x', "--cpu 'x': expected a CPU number 0..1023"),
                            ('-1', "--cpu '-1': expected a CPU number 0..1023"),
                            (str(n + 100), f'--cpu {n + 100}: no such CPU (this process may '
                                           'use CPUs ')):
            r = subprocess.run([prog, '--transport', 'loopback', *extra, '--cpu', bad],
                               capture_output=True, text=True, timeout=30)
            assert r.returncode == 2, (prog, bad, r.stdout + r.stderr)
            assert expect in r.stderr, (prog, bad, r.stderr)
