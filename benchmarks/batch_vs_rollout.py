"""Batched closed-loop runs (law in numpy) vs mujoco.rollout open-loop, same model, same threads.

Prints sim-steps per second of each (median of 5 alternating trials, after a warm-up of
each) and their ratio (issue 4: >= 0.8). Run: python benchmarks/batch_vs_rollout.py
"""

import os
import statistics
import time

import mujoco
import numpy as np
from mujoco import rollout

from invpend_mj import batch, scenario
from invpend_mj.plant import load_plant

NSIM, DURATION, TRIALS = 1000, 2.0, 5
THREADS = os.cpu_count() or 1

for model, controller in [("cartpole_katupitiya", "pole-placement"), ("vectored_nozzle_aircraft", "pd-aircraft")]:
    plant = load_plant(model)
    law = scenario.design_law(model, controller, {})
    m = plant.model
    X0 = np.zeros((NSIM, 4))
    X0[:, 1] = np.radians(np.linspace(-5, 5, NSIM))
    nstep = round(DURATION / m.opt.timestep)
    datas = [mujoco.MjData(m) for _ in range(THREADS)]
    d = mujoco.MjData(m)
    if plant.key is not None:
        mujoco.mj_resetDataKeyframe(m, d, plant.key)
    state0 = np.zeros(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.tile(state0, (NSIM, 1))
    ctrl = np.tile(d.ctrl, (NSIM, nstep, 1))
    closed, opened = [], []
    with rollout.Rollout(nthread=THREADS) as r:
        batch.run_batch(plant, law, X0, duration=0.2, nthread=THREADS)  # warm-up: thread pool, pages
        r.rollout(m, datas, states, ctrl[:, :200])
        for _ in range(TRIALS):
            t = time.perf_counter()
            batch.run_batch(plant, law, X0, duration=DURATION, nthread=THREADS)
            closed.append(NSIM * nstep / (time.perf_counter() - t))
            t = time.perf_counter()
            r.rollout(m, datas, states, ctrl)
            opened.append(NSIM * nstep / (time.perf_counter() - t))
    c, o = statistics.median(closed), statistics.median(opened)
    print(f"{model}: batch closed loop {c:.3g} steps/s, rollout open loop {o:.3g} steps/s, "
          f"ratio {c / o:.2f} (need >= 0.8); {NSIM} sims, {THREADS} threads, median of {TRIALS}")
