"""The Dask backend against the local one (issue 16), in the same run on this machine: one ``sweep grid`` of 20 s
runs of doc 000's paper setting (the ±20° and 60°/s limits, the nozzle servo; theta0 spread over 0-20 deg, every
run to the end, each summarised) on ``mujoco.batch`` with this machine's threads, and in shards on a LocalCluster
of as many single-threaded worker processes; the two tables compared byte for byte; the per-shard overhead
measured with shards of one 1-step run (the task ``grid.sweep`` builds for such a run, sent as it sends its
shards). Prints the physics-step rates, their ratio (issue 16 asks >= 0.8 at >= 1e8 steps) and, from the
measured figures, what N workers would give.

Run: python benchmarks/sweep.py [POINTS]   (default 5000 points: 1e8 physics steps; --quick: 16 runs of 1 s, 10 probes)
"""

import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from _timing import arguments

from invpend_mj.analysis import grid, grid_points
from invpend_mj.analysis.backends import LOCAL, Local, backend


def parser():
    p = arguments(__doc__)
    p.add_argument("points", nargs="?", type=int, default=5000, help="runs of the sweep, 2 or more (default 5000)")
    return p


class Recorder(Local):
    """The local backend, keeping the tasks that ``grid.sweep`` hands it."""

    def __init__(self) -> None:
        self.tasks: list[tuple] = []

    def map(self, work, tasks, progress=None):
        self.tasks += tasks
        return super().map(work, tasks, progress)


def shard_task(definition: grid_points.Definition, step: float, out: Path) -> tuple:
    """Return the task ``grid.sweep`` makes of a run of one ``step`` of ``definition``'s first point: the shard
    function's arguments as the sweep builds them, so the probe calls ``grid.run_shard`` as a sweep does."""
    recorder = Recorder()
    axis = definition.axes[0]
    grid.sweep(replace(definition, duration=step, axes=(grid_points.Axis(axis.name, axis.values[:1]),)), out,
               backend=recorder, quiet=True)
    return recorder.tasks[0]


def main(points: int, duration: float, probes: int) -> None:
    workers = os.cpu_count() or 1
    definition = grid_points.Definition(
        "vectored_nozzle_aircraft", "pd-aircraft", duration=duration, axes=(grid_points.Axis("theta0_deg", tuple(
            20.0 * k / (points - 1) for k in range(points))),)
    )
    prepared = grid.prepare(definition)
    steps_per_run = round(definition.duration / prepared.nominal.model.opt.timestep)
    steps = points * steps_per_run
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t = time.perf_counter()
        grid.sweep(definition, folder / "local.parquet", backend=LOCAL, quiet=True)
        wall_local = time.perf_counter() - t
        dask = backend(f"local:{workers}", None)  # a LocalCluster on 127.0.0.1
        try:
            warm = grid_points.Definition("vectored_nozzle_aircraft", "pd-aircraft", duration=0.01,
                                   axes=(grid_points.Axis("theta0_deg", tuple(float(k) for k in range(workers))),))
            grid.sweep(warm, folder / "warm.parquet", backend=dask, quiet=True)  # the workers import and warm up
            t = time.perf_counter()
            grid.sweep(definition, folder / "dask.parquet", backend=dask, quiet=True)
            wall_dask = time.perf_counter() - t
            task = shard_task(definition, prepared.nominal.model.opt.timestep, folder / "probe.parquet")
            t = time.perf_counter()
            rows = [r for _, r in dask.map(grid.run_shard, [task] * probes)]  # as grid.sweep sends its shards
            shard_s = (time.perf_counter() - t) / probes * workers  # a worker's time per 1-step shard
        finally:
            dask.close()
        if any(len(r) != 1 or r[0]["error"] is not None for r in rows):
            raise SystemExit(f"the 1-step probe shards did not run: {rows[0]}")
        same = (folder / "local.parquet").read_bytes() == (folder / "dask.parquet").read_bytes()
    rate_local, rate_dask = steps / wall_local, steps / wall_dask
    dask_shard = min(grid.shard_most(definition.duration, 0.001), max(64, -(-points // (4 * workers))))
    print(f"sweep grid of {points} runs of {duration:g} s, {steps:.3g} physics steps; the same table, byte for byte: "
          f"{same}")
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
    args = parser().parse_args()
    if args.points < 2:
        parser().error(f"POINTS {args.points}: expected 2 or more runs")
    main(16 if args.quick else args.points, 1.0 if args.quick else 20.0, 10 if args.quick else 200)
