"""Sweeps on a real Dask cluster (invpend_mj.analysis.backends): a scheduler and two single-threaded worker processes that
the test starts itself on 127.0.0.1, the answers (a region of attraction's JSON, a grid's table) equal to the
local ones byte for byte, a worker killed mid-sweep, an unreachable scheduler."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import in_process
from dask.distributed import Client

DASK = str(Path(sys.executable).with_name("dask")) if Path(sys.executable).with_name("dask").exists() else shutil.which("dask")
SWEEP = ["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--limits",
         "position_limit,nozzle_dynamics", "--resolution-deg", "0.5", "--duration-s", "6", "--map", "17", "--quiet"]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two workers (one thread each) over loopback TCP; yields (address, worker processes)."""
    folder = tmp_path_factory.mktemp("dask")
    file = folder / "scheduler.json"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=folder)
    scheduler = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                  "--scheduler-file", str(file)], **quiet)
    workers = []
    try:
        for _ in range(60):
            if file.exists() and file.stat().st_size:
                break
            time.sleep(0.25)
        address = json.loads(file.read_text())["address"]
        workers = [subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                                     "--host", "127.0.0.1"], **quiet) for _ in range(2)]
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for p in [*workers, scheduler]:
            p.kill()
            p.wait()


@pytest.fixture(scope="module")
def local(tmp_path_factory) -> bytes:
    """The sweep's JSON on this machine (runs ending at their certified decisions)."""
    out = tmp_path_factory.mktemp("local") / "local.json"
    assert in_process(*SWEEP, "--json", str(out)).returncode == 0
    return out.read_bytes()


def test_a_sweep_on_a_cluster_equals_the_local_one_byte_for_byte(cluster, local, tmp_path):
    address, _ = cluster
    remote = tmp_path / "remote.json"
    assert in_process(*SWEEP, "--scheduler", address, "--json", str(remote)).returncode == 0
    assert remote.read_bytes() == local
    assert json.loads(local)["map"]["fraction"] > 0.1


GRID = ["sweep", "grid", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--duration-s", "3",
        "--vary", "theta0_deg=0:16:10", "--vary", "servo_omega_radps=10:30:13", "--quiet"]  # 130 points, 13 plants


def test_a_grid_on_a_cluster_equals_the_local_table_byte_for_byte(cluster, tmp_path):
    address, _ = cluster
    here, there = tmp_path / "here.parquet", tmp_path / "there.parquet"
    assert in_process(*GRID, "--out", str(here)).returncode == 0
    r = in_process(*GRID, "--scheduler", address, "--out", str(there))
    assert r.returncode == 0, r.stderr
    assert f"130 points on dask {address}" in r.stdout
    assert there.read_bytes() == here.read_bytes()


def test_a_worker_killed_mid_sweep_has_its_shards_rerun_and_the_table_is_the_same(cluster, tmp_path):
    address, workers = cluster
    grid = [*GRID[:-5], "--vary", "theta0_deg=0:16:20", "--vary", "servo_omega_radps=10:30:26", "--quiet"]
    here, there = tmp_path / "here.parquet", tmp_path / "there.parquet"
    assert in_process(*grid, "--out", str(here)).returncode == 0  # 520 points: 9 shards on two workers
    killed = threading.Event()

    def kill() -> None:
        os.kill(workers[0].pid, signal.SIGKILL)
        killed.set()

    killer = threading.Timer(1.0, kill)
    killer.start()
    try:
        assert in_process(*grid, "--scheduler", address, "--out", str(there)).returncode == 0
        assert killed.is_set()  # before the sweep ended
    finally:
        killer.cancel()
    assert workers[0].wait(timeout=10) == -signal.SIGKILL
    assert there.read_bytes() == here.read_bytes()


def test_an_unreachable_scheduler_is_one_line_exit_2_within_10_s():
    start = time.monotonic()
    r = in_process("sweep", "roa", "cartpole_katupitiya", "--controller", "lqr", "--quiet", "--scheduler",
                   "tcp://127.0.0.1:9")
    assert time.monotonic() - start < 10
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--scheduler tcp://127.0.0.1:9: cannot reach it" in r.stderr


def test_without_dask_the_cluster_flags_say_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # as if the cluster extra were not installed
    for flag, value in (("--cluster", "local:2"), ("--scheduler", "tcp://127.0.0.1:8786")):
        r = in_process("sweep", "roa", "cartpole_katupitiya", "--controller", "lqr", "--quiet", flag, value)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and 'pip install "invpend-mj[cluster]"' in r.stderr


def test_a_cluster_that_is_not_local_n_is_one_line():
    r = in_process("sweep", "roa", "cartpole_katupitiya", "--controller", "lqr", "--quiet", "--cluster", "local:0")
    assert r.returncode == 2 and "--cluster local:0: expected local:N with 1 <= N <=" in r.stderr
