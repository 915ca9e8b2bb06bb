"""The Dask backend against the local one (issue 16), in the same run on this machine: the same brute-force
batch of 20 s runs of doc 000's paper setting (position_rate_limit, initial theta0 spread over +-20 deg, every run
to the end) classified by ``mujoco.batch`` on this machine's threads, and in shards on a LocalCluster of as many
single-threaded worker processes; the answers compared; the per-shard overhead measured with shards of one
1-step run. Prints the physics-step rates, their ratio (issue 16 asks >= 0.8 at >= 1e8 steps) and, from the
measured figures, what N workers would give.

Run: python benchmarks/sweep.py [runs]   (default 5000 runs: 1e8 physics steps)
"""

import os
import sys
import time

import numpy as np

from invpend_mj import roa, scenario
from invpend_mj.backends import LOCAL, backend

def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    workers = os.cpu_count() or 1
    law = scenario.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
    plant = roa.sweep_plants(limits="position_rate_limit")["position_rate_limit"]
    x0 = np.zeros((runs, 4))
    x0[:, 1] = np.radians(np.linspace(-20, 20, runs))
    steps = runs * round(roa.DURATION / plant.model.opt.timestep)

    t = time.perf_counter()
    local = roa.classify_on(LOCAL, [plant], law, x0, roa.DURATION, None)
    wall_local = time.perf_counter() - t
    dask = backend(f"local:{workers}", None)
    try:
        roa.classify_on(dask, [plant], law, x0[:workers], 0.01, None)  # the workers import and warm up
        t = time.perf_counter()
        remote = roa.classify_on(dask, [plant], law, x0, roa.DURATION, None)
        wall_dask = time.perf_counter() - t
        futures = [dask.client.submit(roa.classify, [plant], law, x0[:1], 0.001, None, nthread=1, pure=False)
                   for _ in range(200)]
        t = time.perf_counter()
        dask.client.gather(futures)
        shard_s = (time.perf_counter() - t) / 200 * workers  # a worker's time per 1-step shard
    finally:
        dask.close()
    rate_local, rate_dask = steps / wall_local, steps / wall_dask
    print(f"{runs} runs of 20 s, {steps:.3g} physics steps; the same answers: {np.array_equal(local, remote)}")
    print(f"  local mujoco.batch, {workers} threads: {wall_local:.1f} s, {rate_local:.3g} steps/s")
    print(f"  LocalCluster, {workers} single-threaded workers: {wall_dask:.1f} s, {rate_dask:.3g} steps/s, "
          f"{rate_dask / rate_local:.2f} of the local rate (issue 16 asks >= 0.8)")
    print(f"  per-shard overhead (a 1-step shard, per worker): {1e3 * shard_s:.1f} ms")
    per_worker = rate_dask / workers
    shard_runs = max(64, runs // (4 * workers))
    shard_work = shard_runs * round(roa.DURATION / plant.model.opt.timestep) / per_worker
    print(f"  a shard of {shard_runs} runs: {shard_work:.1f} s of work against {1e3 * shard_s:.1f} ms of overhead")
    print(f"  N workers on a batch of {runs} runs (the measured per-worker rate and overhead, the backend's shards): steps/s")
    for n in (1, 2, 4, 8, 16, 32, 64, 100):
        size = max(64, -(-runs // (4 * n)))
        work = size * round(roa.DURATION / plant.model.opt.timestep) / per_worker
        busy = min(n, -(-runs // size))  # workers with a shard to run
        print(f"    {n:3d}: {busy * per_worker * work / (work + shard_s):.3g}")


if __name__ == "__main__":  # the cluster's worker processes import this file again
    main()
