"""Tiny sweeps for the tests: a two-vehicle convoy over 100 m at a 2 ms grid (a case in ~20 ms),
and a Dask cluster of one scheduler and two worker processes on 127.0.0.1, always stopped."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent

TINY_BASE = """\
description: tiny sweep base
extends: fig16
profile: {kind: smooth, distance: 100.0, vmax: 10.0}
platoon: {vehicles: 2}
simulation: {dt: 0.002}
"""


def write_spec(folder: Path, body: str, name: str = "sweep.yaml") -> Path:
    """A spec file beside the tiny base scenario (``base: tiny.yaml``)."""
    (folder / "tiny.yaml").write_text(TINY_BASE)
    path = folder / name
    path.write_text(body)
    return path


GRID = """\
base: tiny.yaml
axes:
  platoon.controller.kp: [0.1609, 0.5, 4.0]
  platoon.controller.kd: [0.6575, 2.0]
  platoon.controller.headway: [0.6, 1.5]
stability: fast
chunk_size: 2
"""


@pytest.fixture
def grid_spec(tmp_path: Path) -> Path:
    return write_spec(tmp_path, GRID)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(address, [worker pids]) of `dask scheduler` + two `dask worker` processes on 127.0.0.1,
    each process in its own session; killed (by pid) at the end whatever happens."""
    tmp = tmp_path_factory.mktemp("cluster")
    sched_file = tmp / "scheduler.json"
    env = {**os.environ, "PLATOON_THREADS": "1", "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = []
    try:
        procs.append(subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                       "--no-dashboard", "--scheduler-file", str(sched_file)],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                                      start_new_session=True))
        deadline = time.monotonic() + 30
        while not sched_file.is_file():
            assert time.monotonic() < deadline, "scheduler did not start"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = []
        for _ in range(2):
            w = subprocess.Popen([str(BIN / "dask"), "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                                  "--no-nanny", "--no-dashboard"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True)
            procs.append(w)
            workers.append(w.pid)
        from distributed import Client

        with Client(address, timeout=20) as c:
            c.wait_for_workers(2, timeout=30)
        yield address, workers
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGKILL)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
