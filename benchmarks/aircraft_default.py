"""Why the aircraft keeps implicitfast at 1 ms (issue 13, item 2): each candidate default's error and cost.

For the aircraft's two headline runs (pd-aircraft from theta0 = 2 deg, and doc 000's step U = 50932 N; 10 s,
the law held over 1 ms), each candidate's largest |theta error| against a reference, and its logged run's cost
(run + MCAP) as a ratio against today's default in the same trial, median of 5 trials. The reference is the same
run at 10 and 20 us extrapolated to h -> 0 (2 theta(h) - theta(2h): the error is first order in the physics
step, the nozzle's rate limiter moving its setpoint once per step). Candidates: RK4 at 1 ms; implicitfast at
0.25 and 0.1 ms with the law kept at 1 kHz (a run records a row per physics step).
Run: python benchmarks/aircraft_default.py (about 1 minute; --quick: runs of 0.2 s, one trial)
"""

import math
import statistics
import tempfile
from pathlib import Path

import mujoco
import numpy as np
from _timing import arguments, logged_run

from invpend_mj.app import scenario
from invpend_mj.sim import simulate
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig

MODEL, CONTROLLER, PERIOD = "vectored_nozzle_aircraft", "pd-aircraft", 1e-3
RUNS = {"from 2 deg": dict(initial={"theta": math.radians(2)}), "doc 000's step": dict(reference=Reference(50932.0))}
IMPLICITFAST, RK4 = mujoco.mjtIntegrator.mjINT_IMPLICITFAST, mujoco.mjtIntegrator.mjINT_RK4
CANDIDATES = [("implicitfast 1 ms (today)", IMPLICITFAST, 1e-3), ("RK4 1 ms", RK4, 1e-3),
              ("implicitfast 0.25 ms", IMPLICITFAST, 2.5e-4), ("implicitfast 0.1 ms", IMPLICITFAST, 1e-4)]


def use(plant, integrator, h: float) -> None:
    """Set the plant's model to the given integrator and physics step."""
    plant.model.opt.integrator, plant.model.opt.timestep = integrator, h


def theta_at_control_instants(plant, law, config: RunConfig, integrator, h: float) -> np.ndarray:
    """theta at each 1 ms instant of the run on ``plant`` with the given integrator and physics step."""
    use(plant, integrator, h)
    return simulate.run(plant, law, config)["theta_rad"][:: round(PERIOD / h)]


def parser():
    return arguments(__doc__)


def main(duration: float, trials: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name, kwargs in RUNS.items():
            config = RunConfig(duration=duration, control_period=PERIOD, **kwargs)
            sc = scenario.Scenario(MODEL, CONTROLLER, config=config)
            out = scenario.execute(sc, with_twin=False)  # the plant and law (design is not timed)
            plant, law = out.plant, out.law
            fine, finer = (theta_at_control_instants(plant, law, config, IMPLICITFAST, h) for h in (2e-5, 1e-5))
            reference = 2 * finer - fine
            errors = [np.abs(theta_at_control_instants(plant, law, config, integrator, h) - reference).max()
                      for _, integrator, h in CANDIDATES]
            costs = [[] for _ in CANDIDATES]
            for _ in range(trials):  # each trial runs every candidate, so a trial's ratios share the machine's state
                for (_, integrator, h), cost in zip(CANDIDATES, costs):
                    use(plant, integrator, h)
                    cost.append(logged_run(Path(tmp) / "run.mcap", sc, plant, law, config))
            for (label, _, _), error, cost in zip(CANDIDATES, errors, costs):
                ratios = [c / today for c, today in zip(cost, costs[0])]
                print(f"{name}: {label}: error {error:.2e} rad (need <= 1e-5), run + MCAP "
                      f"{statistics.median(cost) * 1e3:.0f} ms, {statistics.median(ratios):.2f}x today's, "
                      f"trial by trial {min(ratios):.2f}-{max(ratios):.2f}x (need <= 2)", flush=True)
            print(f"{name}: reference's own first-order step (theta(10 us) - theta(20 us)): "
                  f"{np.abs(finer - fine).max():.1e} rad")


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(0.2 if quick else 10.0, 1 if quick else 5)
