"""What the benchmarks share (imported by this folder's scripts, not one itself): their command line, a bare
Python loop of mj_step on a model, and a run logged to MCAP with its writer's setup and close."""

import argparse
import time
from pathlib import Path

import mujoco

from invpend_mj.app import scenario
from invpend_mj.sim import simulate


def arguments(doc: str | None) -> argparse.ArgumentParser:
    """Return a benchmark's argument parser: its docstring as the help, and ``--quick``."""
    p = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help="a size that runs in seconds and takes every path of the full run (CI: figures not judged)")
    return p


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
