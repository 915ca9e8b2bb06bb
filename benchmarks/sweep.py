"""The Dask backend against the local one (issue 16), in the same run on this machine: one ``sweep grid`` of 20 s
runs of doc 000's paper setting (the ±20° and 60°/s limits, the nozzle servo; theta0 spread over 0-20 deg, every
run to the end, each summarised) on ``mujoco.batch`` with this machine's threads, and in shards on a LocalCluster
of as many single-threaded worker processes; the two tables compared byte for byte; the per-shard overhead
measured with shards of one 1-step run. Prints the physics-step rates, their ratio (issue 16 asks >= 0.8 at
>= 1e8 steps) and, from the measured figures, what N workers would give.

Run: python benchmarks/sweep.py [points]   (default 5000 points: 1e8 physics steps)
"""

import os
import sys
import tempfile
import time
from pathlib import Path

from invpend_mj import grid
from invpend_mj.backends import LOCAL, backend


def main() -> None:
    points = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    workers = os.cpu_count() or 1
    definition = grid.Definition(
        "vectored_nozzle_aircraft", "pd-aircraft", duration=20.0, axes=(grid.Axis("theta0_deg", tuple(
            20.0 * k / (points - 1) for k in range(points))),)
    )
    prepared = grid.prepare(definition)
    steps_per_run = round(definition.duration / prepared.nominal.model.opt.timestep)
    steps = points * steps_per_run
    folder = Path(tempfile.mkdtemp())
    t = time.perf_counter()
    grid.sweep(definition, folder / "local.parquet", backend=LOCAL, quiet=True)
    wall_local = time.perf_counter() - t
    dask = backend(f"local:{workers}", None)
    try:
        warm = grid.Definition("vectored_nozzle_aircraft", "pd-aircraft", duration=0.01,
                               axes=(grid.Axis("theta0_deg", tuple(float(k) for k in range(workers))),))
        grid.sweep(warm, folder / "warm.parquet", backend=dask, quiet=True)  # the workers import and warm up
        t = time.perf_counter()
        grid.sweep(definition, folder / "dask.parquet", backend=dask, quiet=True)
        wall_dask = time.perf_counter() - t
        one = ((definition.model, definition.nozzle, definition.limits), [()], [prepared.laws[0]], prepared.x0[:1],
               0.001, None, [0])
        futures = [dask.client.submit(grid.run_shard, *one, nthread=1, pure=False) for _ in range(200)]
        t = time.perf_counter()
        dask.client.gather(futures)
        shard_s = (time.perf_counter() - t) / 200 * workers  # a worker's time per 1-step shard
    finally:
        dask.close()
    same = (folder / "local.parquet").read_bytes() == (folder / "dask.parquet").read_bytes()
    rate_local, rate_dask = steps / wall_local, steps / wall_dask
    dask_shard = min(grid.shard_most(definition.duration, 0.001), max(64, -(-points // (4 * workers))))
    print(f"sweep grid of {points} runs of 20 s, {steps:.3g} physics steps; the same table, byte for byte: {same}")
    print(f"  local mujoco.batch, {workers} threads: {wall_local:.1f} s, {rate_local:.3g} steps/s")
    print(f"  LocalCluster, {workers} single-threaded workers: {wall_dask:.1f} s, {rate_dask:.3g} steps/s, "
          f"{rate_dask / rate_local:.2f} of the local rate (issue 16 asks >= 0.8)")
    print(f"  per-shard overhead (a 1-step shard, per worker): {1e3 * shard_s:.1f} ms")
    per_worker = rate_dask / workers
    work = dask_shard * steps_per_run / per_worker
    print(f"  a shard of {dask_shard} runs: {work:.1f} s of work against {1e3 * shard_s:.1f} ms of overhead")
    print(f"  N workers on a sweep of {points} runs (the measured per-worker rate and overhead, the backend's "
          f"shards): steps/s")
    for n in (1, 2, 4, 8, 16, 32, 64, 100):
        size = min(grid.shard_most(definition.duration, 0.001), max(64, -(-points // (4 * n))))
        shards = -(-points // size)
        work = size * steps_per_run / per_worker
        rounds = -(-shards // n)  # the shards each worker runs, one after another: the last round waits
        print(f"    {n:3d}: {steps / (rounds * (work + shard_s)):.3g}")


if __name__ == "__main__":  # the cluster's worker processes import this file again
    main()
