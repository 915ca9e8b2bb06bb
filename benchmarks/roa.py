"""Region of attraction of doc 000's PD, brute force against certified decisions (issue 15), in the same run:

* the five limit cases (roa.CASES) along theta0 at 0.01 deg: every run to the end (--exhaustive) against runs
  that end at their certified decisions (docs/certificate.md); issue 15 asks 1 s (its brute force: 4.3 s);
* the 101 x 101 map of case (iii): every point to the end against the map that follows the boundary with
  decisions; issue 15 asks 7x, under 10 s; the two equal point by point;
* the 1001 x 1001 map with decisions (issue 15: under 5 minutes), against the brute force's time scaled from
  the 101 x 101 map (100x the points);
* as the ceiling of the brute force (issue 4), the same number of 20 s runs open-loop by mujoco.rollout.

Run: python benchmarks/roa.py [--skip-map] [--skip-1001]
(--quick: 5 deg along theta0, maps of 11 x 11 and 21 x 21, runs of 6 s)
"""

import math
import os
import time

import mujoco
import numpy as np
from _timing import arguments
from mujoco import rollout

from invpend_mj.analysis import roa, roa_map, roa_sweep
from invpend_mj.design import laws

THREADS = os.cpu_count() or 1


def parser():
    p = arguments(__doc__)
    p.add_argument("--skip-map", action="store_true", help="only the searches along theta0")
    p.add_argument("--skip-1001", action="store_true", help="not the 1001 x 1001 map")
    return p


def rollout_seconds(plants, nsim: int, nstep: int) -> float:
    """Return the wall time of ``nsim`` open-loop runs of ``nstep`` steps of case (iii) by mujoco.rollout, s."""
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


def main(resolution: float, side: int, big: int | None, maps: bool, duration: float = roa.DURATION) -> None:
    """Time the searches along theta0 to ``resolution`` (rad), then (``maps``) the ``side`` x ``side`` map and, if
    ``big``, the ``big`` x ``big`` one; every run at most ``duration`` s."""
    law = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
    plants = roa_sweep.sweep_plants()
    nstep = round(duration / plants[roa.PAPER_CASE].model.opt.timestep)
    t = time.perf_counter()
    certificates = roa.certify_cases(plants, law)
    wall_cert = time.perf_counter() - t
    four = {c: p for c, p in plants.items() if c != "force_unbounded"}  # the four cases (its 4.3 s)
    for label, cases in (("the paper's four cases", four), (f"all {len(plants)} cases", plants)):
        proofs = {c: certificates[c] for c in cases}
        t = time.perf_counter()
        brute = roa.roa_along_theta(cases, law, resolution=resolution, certificates=proofs, exhaustive=True,
                                     duration=duration)
        wall_brute = time.perf_counter() - t
        t = time.perf_counter()
        fast = roa.roa_along_theta(cases, law, resolution=resolution, certificates=proofs, duration=duration)
        wall = time.perf_counter() - t
        runs = sum(brute.runs.values())
        base = rollout_seconds(plants, runs, nstep)
        print(f"ROA along theta0, {label}, {math.degrees(resolution):g} deg ({runs} runs):")
        print(f"  brute force (every run {duration:g} s): {wall_brute:.2f} s; open-loop rollout of the same {runs} x "
              f"{duration:g} s: "
              f"{base:.2f} s, ratio {wall_brute / base:.2f}")
        print(f"  certified decisions: {wall:.2f} s, {wall_brute / wall:.2f}x faster (issue 15 asks 1 s for the four "
              f"cases where its brute force took 4.3 s: 4.3x); the same brackets: {fast.brackets == brute.brackets}")
    print(f"certificates of the {len(plants)} cases: {wall_cert:.2f} s")
    for case, value in fast.roa.items():
        cert = certificates[case]
        level = None if isinstance(cert, str) else cert.level_within(duration - 1.0)  # what a run this long decides
        reach = cert if level is None else f"certified {math.degrees(cert.extent('theta', level)):.3f} deg"
        print(f"  {case}: {math.degrees(value):.3f} deg; {reach}")
    if not maps:
        return
    th = np.radians(np.linspace(-25, 25, side))
    w = np.radians(np.linspace(-40, 40, side))
    case = "position_rate_limit"
    plant, cert = plants[case], certificates[case]
    t = time.perf_counter()
    full = roa_map.roa_map(plant, law, th, w, exhaustive=True, duration=duration)
    wall_brute = time.perf_counter() - t
    t = time.perf_counter()
    grid = roa_map.roa_map(plant, law, th, w, certificate=cert, duration=duration)
    wall = time.perf_counter() - t
    runs = (side * side + 1) // 2  # the map is symmetric about the origin
    base = rollout_seconds(plants, runs, nstep)
    print(f"ROA map, case {case}, {side} x {side}, {100 * grid.ok.mean():.1f} % brought back:")
    print(f"  brute force (--exhaustive, {runs} runs by symmetry): {wall_brute:.1f} s; open-loop rollout of the same "
          f"{runs} x {duration:g} s: {base:.1f} s, ratio {wall_brute / base:.2f}")
    print(f"  following the boundary, certified decisions: {wall:.2f} s, {wall_brute / wall:.1f}x faster (issue 15 "
          f"asks 7x, under 10 s); equal to the brute force point by point: {np.array_equal(grid.ok, full.ok)}")
    if big is None:
        return
    th, w = np.radians(np.linspace(-25, 25, big)), np.radians(np.linspace(-40, 40, big))
    t = time.perf_counter()
    large = roa_map.roa_map(plant, law, th, w, certificate=cert, duration=duration)
    wall = time.perf_counter() - t
    scale = (big / side) ** 2
    print(f"ROA map {big} x {big}: {wall:.1f} s (issue 15 asks under 300 s for 1001 x 1001), "
          f"{100 * large.ok.mean():.1f} % brought back; the brute force scaled from {side} x {side} ({scale:.0f}x the "
          f"points): {scale * wall_brute:.0f} s, {scale * wall_brute / wall:.0f}x")


if __name__ == "__main__":
    args = parser().parse_args()
    if args.quick:
        main(math.radians(5.0), 11, None if args.skip_1001 else 21, not args.skip_map, duration=6.0)
    else:
        main(math.radians(0.01), 101, None if args.skip_1001 else 1001, not args.skip_map)
