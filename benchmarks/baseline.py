"""What the run benchmarks time (imported by run_logging.py and chain.py, run from this folder's scripts):
a bare Python loop of mj_step on a model, and a run logged to MCAP with its writer's setup and close."""

import time
from pathlib import Path

import mujoco

from invpend_mj import scenario, simulate


def bare_steps(m: mujoco.MjModel, n: int) -> float:
    """Return the wall time of n mj_step calls from a fresh MjData, s."""
    d = mujoco.MjData(m)
    t = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return time.perf_counter() - t


def logged_run(path: Path, sc, plant, law, config, *, keep: bool = True) -> float:
    """Return the wall time of one run logged to MCAP at ``path`` (the writer's setup and close included), s."""
    t = time.perf_counter()
    with scenario.open_log(path, sc, plant, law) as w:
        simulate.run(plant, law, config, sinks=[w], keep=keep)
    return time.perf_counter() - t
