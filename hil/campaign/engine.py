"""Where the rows run: a local process pool (concurrent.futures) or an existing Dask distributed
cluster (dask.distributed.Client).  No scheduling of our own: each engine gets every pending row
and hands back the results as they finish (`on_result`).

CPU pinning: a lockstep session runs fastest with its two threads on one CPU (docs/bus.md).  The
runner's `timing.cpu = auto` picks that CPU from the process id, so two concurrent sessions may
land on the same CPU; here each worker gets a slot (local: in the order the pool starts them;
Dask: its rank among the workers of its host) and pins its sessions to CPU slot mod the CPUs it
may use.  The pinning does not change a lockstep session's result.
"""
from __future__ import annotations

import concurrent.futures as cf
import ctypes
import json
import multiprocessing
import os
import signal
import socket
import subprocess
import sys
import threading
import time

from hil.runner.params import ROOT

from . import worker as W


class EngineError(RuntimeError):
    """The engine could not be set up (exit 3)."""


def _cpus() -> list[int]:
    return sorted(os.sched_getaffinity(0))


# ---- local process pool ------------------------------------------------------------------------
_slot: dict = {}


def _pool_init(counter, driver: int) -> None:
    _slot["driver"] = driver
    with counter.get_lock():
        _slot["slot"] = counter.value
        counter.value += 1
    # a terminal's Ctrl-C reaches the driver only; the driver stops the workers (SIGTERM), and a
    # driver killed outright takes them along (PR_SET_PDEATHSIG): their sessions end
    # "interrupted" and leave no result.json, so the next `run` redoes them
    os.setpgrp()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    signal.signal(signal.SIGTERM, _on_term)
    threading.Thread(target=_orphan_watch, args=(driver,), daemon=True).start()


def _orphan_watch(driver: int) -> None:
    """An idle worker whose driver is gone leaves: it would otherwise wait on the pool's task pipe
    forever (it holds that pipe's write end too, so the read never ends), e.g. when the driver is
    killed just as a row ends and the death signal lands while the session's own handler is in
    place.  A busy worker is left to finish its clean-up (_pool_task exits after the row)."""
    while True:
        time.sleep(0.25)
        if os.getppid() != driver and not _slot.get("busy"):
            os._exit(128 + signal.SIGTERM)


def _on_term(signum, _frame):
    _slot["term"] = signum
    if not _slot.get("busy"):
        os._exit(128 + signum)  # idle: nothing to clean up
    raise SystemExit(128 + signum)  # in a row: its session's processes are stopped on the way out


def _pool_task(row_dir: str, build: str, keep_logs: bool) -> dict:
    if os.getppid() != _slot.get("driver", os.getppid()):
        # the driver is gone: a row still queued to this worker is left for the next `run`
        return {"row_id": os.path.basename(row_dir), "status": "interrupted", "error": "driver gone"}
    cpus = _cpus()
    slot = _slot.get("slot", 0)
    _slot["busy"] = True
    try:
        return W.run_row(row_dir, build, cpus[slot % len(cpus)], keep_logs, f"local-{slot}")
    finally:
        _slot["busy"] = False
        # (the session's runner handles SIGTERM itself: a driver that died shows as a new parent)
        if _slot.get("term") or os.getppid() != _slot.get("driver", os.getppid()):
            # stopped (SIGTERM from the driver, or PR_SET_PDEATHSIG when it died): the row's
            # session was ended by run_row's clean-up; leave now.  Returning would put this worker
            # back on the pool's task pipe, and a read there never ends once the driver is gone
            # (the worker holds the pipe's write end too): orphaned workers, seen in the
            # resume-after-SIGKILL test.  os._exit also skips the exit's join of the queues.
            os._exit(128 + _slot["term"])


def run_local(row_dirs: list[str], build: str, keep_logs: bool, workers: int, on_result, on_start=lambda: None) -> int:
    """Runs every row on a pool of `workers` processes; returns the number of workers."""
    ctx = multiprocessing.get_context("fork")
    counter = ctx.Value("i", 0)
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_pool_init,
                                initargs=(counter, os.getpid()))
    futs = {}
    on_start()
    try:
        for d in row_dirs:
            futs[ex.submit(_pool_task, d, build, keep_logs)] = d
        for f in cf.as_completed(futs):
            try:
                res = f.result()
            except cf.process.BrokenProcessPool as e:
                raise EngineError(f"the local pool broke (a worker died): {e}") from None
            except Exception as e:  # a bug in the row code: that row is an error, the rest goes on
                res = {"row_id": os.path.basename(futs[f]), "status": "error",
                       "error": f"{type(e).__name__}: {e}"}
            on_result(res)
    except BaseException:
        ex.shutdown(wait=False, cancel_futures=True)
        for p in list(getattr(ex, "_processes", {}).values()):
            if p.is_alive():
                p.terminate()
        for p in list(getattr(ex, "_processes", {}).values()):
            p.join(10)
        raise
    ex.shutdown(wait=True)
    return workers


# ---- Dask distributed --------------------------------------------------------------------------
def _python() -> str:
    venv = os.path.join(ROOT, ".venv", "bin", "python")
    return venv if os.path.isfile(venv) else sys.executable


_servers: dict = {}  # thread id -> (the Popen of `python -m hil.campaign _serve`, build)


def _server(build: str):
    import threading
    tid = threading.get_ident()
    srv = _servers.get(tid)
    if srv is not None and (srv[0].poll() is not None or srv[1] != build):
        srv[0].kill()
        srv = None
    if srv is None:
        env = dict(os.environ, PYTHONPATH=ROOT + (os.pathsep + os.environ["PYTHONPATH"]
                                                  if os.environ.get("PYTHONPATH") else ""))
        p = subprocess.Popen([_python(), "-m", "hil.campaign", "_serve", "--build", build], cwd=ROOT, env=env,
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        srv = _servers[tid] = (p, build)
    return srv[0]


def _dask_task(row_dir: str, build: str, keep_logs: bool, slots: dict) -> dict:
    """On a Dask worker: the row in a child process of the worker (`python -m hil.campaign
    _serve`, one per worker thread, kept for the next rows), so that the session supervisor has
    a main thread for its signal handlers and the imports are paid once per worker."""
    from distributed import get_worker
    w = get_worker()
    cpus = _cpus()
    slot = slots.get(w.address, 0)
    name = f"dask:{w.name}@{socket.gethostname()}"
    job = {"row_dir": row_dir, "cpu": cpus[slot % len(cpus)], "worker": name, "keep_logs": keep_logs}
    p = _server(build)
    try:
        p.stdin.write(json.dumps(job) + "\n")
        p.stdin.flush()
        while True:
            ln = p.stdout.readline()
            if not ln:
                break
            if ln.startswith("CAMPAIGN-RESULT "):
                return json.loads(ln.split(" ", 1)[1])
    except (OSError, ValueError) as e:
        p.kill()
        return {"row_id": os.path.basename(row_dir), "status": "error", "worker": name,
                "error": f"{name}: lost the row process: {e}"}
    rc = p.wait()
    return {"row_id": os.path.basename(row_dir), "status": "error", "worker": name,
            "error": f"{name}: the row process ended without a result (exit {rc})"}


def run_dask(row_dirs: list[str], build: str, keep_logs: bool, scheduler: str, on_result,
             tag: str, on_start=lambda: None) -> int:
    """Runs every row on the Dask cluster at `scheduler`; returns its number of worker threads."""
    try:
        from distributed import Client, as_completed
    except ImportError as e:
        raise EngineError(f"--scheduler needs the `distributed` package ({e}); run `make deps`") from None
    try:
        client = Client(scheduler, timeout="15s")
    except (OSError, TimeoutError) as e:
        raise EngineError(f"--scheduler {scheduler}: cannot connect to the Dask scheduler: {e}") from None
    try:
        info = client.scheduler_info()["workers"]
        if not info:
            client.wait_for_workers(1, timeout=30)
            info = client.scheduler_info()["workers"]
        by_host: dict[str, list[str]] = {}
        for addr, w in info.items():
            by_host.setdefault(w.get("host", addr), []).append(addr)
        slots = {a: i for addrs in by_host.values() for i, a in enumerate(sorted(addrs))}
        threads = sum(int(w.get("nthreads", 1)) for w in info.values())
        on_start()
        futs = {client.submit(_dask_task, d, build, keep_logs, slots, pure=False,
                              key=f"campaign-{tag}-{os.path.basename(d)}-{time.time_ns()}"): d
                for d in row_dirs}
        try:
            for f in as_completed(futs):
                try:
                    res = f.result()
                except Exception as e:  # the task itself raised (e.g. the module is not importable)
                    res = {"row_id": os.path.basename(futs[f]), "status": "error", "error": f"dask task {f.key}: {type(e).__name__}: {e}"}
                on_result(res)
        except BaseException:
            client.cancel(list(futs))
            raise
        return threads
    finally:
        client.close()
