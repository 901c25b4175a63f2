"""A Dask distributed cluster on this machine from separate processes: `dask scheduler` and N
`dask worker` processes on 127.0.0.1 (for the tests and the benchmark; a real cluster is started
by hand, docs/campaigns.md)."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

from hil.runner.params import ROOT


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LocalCluster:
    def __init__(self, workers: int, log_dir: str):
        self.workers = workers
        self.log_dir = log_dir
        self.procs: list[subprocess.Popen] = []
        self.address = ""

    def __enter__(self) -> "LocalCluster":
        dask = os.path.join(os.path.dirname(sys.executable), "dask")
        env = dict(os.environ, PYTHONPATH=ROOT)
        os.makedirs(self.log_dir, exist_ok=True)
        port = free_port()
        self.address = f"tcp://127.0.0.1:{port}"

        def start(name, argv):
            log = open(os.path.join(self.log_dir, f"{name}.log"), "w")
            self.procs.append(subprocess.Popen(argv, env=env, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT))
            log.close()
        try:
            start("scheduler", [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"])
            for i in range(self.workers):
                start(f"worker{i}", [dask, "worker", self.address, "--nworkers", "1", "--nthreads", "1",
                                     "--name", f"w{i}", "--no-dashboard",
                                     "--local-directory", os.path.join(self.log_dir, f"w{i}")])
            from distributed import Client
            t0 = time.monotonic()
            while True:
                try:
                    with Client(self.address, timeout="5s") as c:
                        c.wait_for_workers(self.workers, timeout=60)
                    break
                except OSError:
                    if time.monotonic() - t0 > 60:
                        raise
                    time.sleep(0.5)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        self.procs = []
