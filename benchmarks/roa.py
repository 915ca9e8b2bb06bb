"""Region of attraction of doc 000's PD: the limit cases (roa.CASES: the four of issue 4 and force_unbounded) along
theta0 at 0.01 deg, and a 101 x 101 map of case (iii), by brute force and following the boundary.

Issue 4: the cases in under 10 s and the map in under 120 s on 2 cores. As the
baseline, the same number of simulated steps as the search used, run open-loop by
mujoco.rollout in the same process; prints wall times, the budgets and the ratios.
Run: python benchmarks/roa.py [--skip-map]
"""

import math
import os
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

from invpend_mj import roa, scenario

THREADS = os.cpu_count() or 1
law = scenario.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
plants = roa.sweep_plants()


def rollout_seconds(nsim: int, nstep: int) -> float:
    m = plants["position_rate_limit"].model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    state = np.zeros(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    with rollout.Rollout(nthread=THREADS) as r:
        datas = [mujoco.MjData(m) for _ in range(THREADS)]
        t = time.perf_counter()
        for start in range(0, nsim, 500):  # chunks of 500: the recorded trajectories fit in memory
            k = min(500, nsim - start)
            r.rollout(m, datas, np.tile(state, (k, 1)), np.tile(d.ctrl, (k, nstep, 1)))
        return time.perf_counter() - t


t = time.perf_counter()
along = roa.roa_along_theta(plants, law, resolution=math.radians(0.01))
wall = time.perf_counter() - t
levels = len(next(iter(along.brackets.values()))) - 1
base = rollout_seconds(4 * 10 * levels, 20000)
print(f"ROA along theta0, {len(plants)} cases, 0.01 deg: {wall:.1f} s (need < 10 s); open-loop rollout of the same "
      f"{4 * 10 * levels} x 20 s: {base:.1f} s, ratio {wall / base:.2f}")
for case, value in along.roa.items():
    print(f"  {case}: {math.degrees(value):.3f} deg")
if "--skip-map" not in sys.argv:
    th = np.radians(np.linspace(-25, 25, 101))
    w = np.radians(np.linspace(-40, 40, 101))
    plant = plants["position_rate_limit"]
    t = time.perf_counter()
    brute = roa.roa_map(plant, law, th, w, exhaustive=True)
    wall_brute = time.perf_counter() - t
    t = time.perf_counter()
    grid = roa.roa_map(plant, law, th, w)
    wall = time.perf_counter() - t
    base = rollout_seconds(5151, 20000)
    same = bool(np.array_equal(grid.ok, brute.ok))
    print(f"ROA map, case position_rate_limit, 101 x 101, {100 * grid.ok.mean():.1f} % brought back:")
    print(f"  brute force (--exhaustive, 5151 runs by symmetry): {wall_brute:.1f} s; open-loop rollout of the same "
          f"5151 x 20 s: {base:.1f} s, ratio {wall_brute / base:.2f}")
    print(f"  following the boundary: {wall:.1f} s, {wall_brute / wall:.2f}x faster than the brute force "
          f"(issue 15 asks 7x, under 10 s); equal to it point by point: {same}")
