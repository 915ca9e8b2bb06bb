"""A three-link chain on a cart (dm_control's three_poles, at its own RK4 timestep) run closed loop with MCAP
logging, against real time and against a bare Python loop of mj_step on the same model.

Prints the ratio the issue bounds (issue 12: the three-link chain runs >= 100x faster than real time with MCAP
logging), median of 5 trials of a 60 s run, the design not timed.
Run: python benchmarks/chain.py (--quick: one trial of a 1 s run)
"""

import math
import statistics
import tempfile
from pathlib import Path

import mujoco
from _timing import arguments, bare_steps, logged_run

from invpend_mj.app import scenario
from invpend_mj.sim.simulate import RunConfig

MODEL = str(Path(__file__).resolve().parents[1] / "tests" / "data" / "dm_control_cartpole_three_poles.xml")


def parser():
    return arguments(__doc__)


def main(duration: float, trials: int) -> None:
    config = RunConfig(duration=duration, initial={"theta1": math.radians(2)})
    with tempfile.TemporaryDirectory() as tmp:
        sc = scenario.Scenario(MODEL, "lqr", config=config)
        out = scenario.execute(sc, with_twin=False)  # warm-up, and the plant and law (design is not timed)
        plant, law, m = out.plant, out.law, out.plant.model
        if out.result.stop != "finished":
            raise SystemExit(f"the chain's run did not finish: {out.result.message}")
        n = round(config.duration / m.opt.timestep)
        bare = [bare_steps(m, n) for _ in range(trials)]
        logged = [logged_run(Path(tmp) / f"chain{i}.mcap", sc, plant, law, config, keep=False) for i in range(trials)]
        b, lg = statistics.median(bare), statistics.median(logged)
        print(f"three-link chain ({m.opt.timestep:g} s, {mujoco.mjtIntegrator(m.opt.integrator).name}): "
              f"{config.duration:g} s simulated; bare mj_step loop {b * 1e3:.1f} ms, run + MCAP {lg * 1e3:.1f} ms; "
              f"real time / logged run {config.duration / lg:.0f}x (need >= 100), logged/bare {lg / b:.2f}")


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(1.0 if quick else 60.0, 1 if quick else 5)
