"""Batched closed-loop runs (law in numpy) vs mujoco.rollout open-loop, same model, same threads.

The open-loop baseline does the same physics: each of its simulations starts from the same
state as the closed loop's and is fed the controls that the closed loop computed (taken from
one-by-one runs, which equal the batch bit for bit), so the two differ only in closing the
loop. Prints sim-steps per second of each (median of 5 alternating trials, after a warm-up of
each) and their ratio (issue 4: >= 0.8).
Run: python benchmarks/batch_vs_rollout.py (--quick: 16 sims of 0.2 s, one trial)
"""

import os
import statistics
import time

import mujoco
import numpy as np
from _timing import arguments
from mujoco import rollout

from invpend_mj.conventions import STATES
from invpend_mj.design import laws
from invpend_mj.model.plant import load_plant
from invpend_mj.sim import batch, simulate

THREADS = os.cpu_count() or 1
SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def open_loop_inputs(plant, law, X0, nstep, duration):
    """Return (initial states (NSIM x nstate), controls (NSIM x nstep x nu)) that replay the closed loop."""
    m = plant.model
    states = np.zeros((len(X0), mujoco.mj_stateSize(m, SPEC)))
    ctrl = np.zeros((len(X0), nstep, m.nu))
    for i, x0 in enumerate(X0):
        initial = dict(zip(STATES, x0))
        d = simulate.initial_data(plant, m, initial)
        mujoco.mj_getState(m, d, states[i], SPEC)
        r = simulate.run(plant, law, simulate.RunConfig(duration=duration, initial=initial))
        ctrl[i] = d.ctrl
        ctrl[i, :, plant.actuator] = plant.ctrl(r["u_cmd_N"][:nstep])
    return states, ctrl


def parser():
    return arguments(__doc__)


def main(nsim: int, duration: float, trials: int) -> None:
    for model, controller in [("cartpole_katupitiya", "pole-placement"), ("vectored_nozzle_aircraft", "pd-aircraft")]:
        plant = load_plant(model)
        law = laws.design_law(model, controller, {})
        m = plant.model
        X0 = np.zeros((nsim, 4))
        X0[:, 1] = np.radians(np.linspace(-5, 5, nsim))
        nstep = round(duration / m.opt.timestep)
        states, ctrl = open_loop_inputs(plant, law, X0, nstep, duration)
        datas = [mujoco.MjData(m) for _ in range(THREADS)]
        closed, opened = [], []
        with rollout.Rollout(nthread=THREADS) as r:
            batch.run_batch(plant, law, X0, duration=duration / 10, nthread=THREADS)  # warm-up: thread pool, pages
            r.rollout(m, datas, states, ctrl[:, : nstep // 10])
            for _ in range(trials):
                t = time.perf_counter()
                out = batch.run_batch(plant, law, X0, duration=duration, nthread=THREADS)
                closed.append(nsim * nstep / (time.perf_counter() - t))
                t = time.perf_counter()
                final, _ = r.rollout(m, datas, states, ctrl)
                opened.append(nsim * nstep / (time.perf_counter() - t))
        replayed = final[:, -1, 1:1 + m.nq][:, plant.qpos_thetas[0]] * plant.theta_signs[0]  # time, then qpos
        c, o = statistics.median(closed), statistics.median(opened)
        print(f"{model}: batch closed loop {c:.3g} steps/s, rollout open loop {o:.3g} steps/s, "
              f"ratio {c / o:.2f} (need >= 0.8); {nsim} sims, {THREADS} threads, median of {trials}; "
              f"open loop replays the closed loop: max |theta difference| at the end "
              f"{np.max(np.abs(replayed - out.final[:, 1])):.1e} rad")


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(16 if quick else 1000, 0.2 if quick else 2.0, 1 if quick else 5)
