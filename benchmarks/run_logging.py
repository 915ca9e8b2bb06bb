"""One 10 s run at 1 kHz: with MCAP logging every step vs a bare Python loop of mj_step, and vs the same run unlogged.

The run is ``simulate.run`` on a plant and law made beforehand (the design is not part of it).

Prints the ratios the issues bound (issue 4: logged run <= 4x the bare loop; logging adds
<= 50 %; issue 13: the carts' RK4 default costs <= 2x the implicitfast default they had, contacts on,
logged run against logged run in the same trial), medians of 5 trials, for each bundled document model.
Run: python benchmarks/run_logging.py (--quick: one trial of 0.5 s runs)
"""

import math
import statistics
import tempfile
import time
from pathlib import Path

import mujoco
from _timing import arguments, bare_steps, logged_run

from invpend_mj.app import scenario
from invpend_mj.sim import simulate
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig

CASES = [("cartpole_katupitiya", "pole-placement", dict(initial={"theta": math.radians(2)})),
         ("cartpole_hamidi1973", "three-state", dict(reference=Reference(1.0))),
         ("vectored_nozzle_aircraft", "pd-aircraft", dict(reference=Reference(50932.0)))]


def parser():
    return arguments(__doc__)


def main(duration: float, trials: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for model, controller, kwargs in CASES:
            config = RunConfig(duration=duration, **kwargs)
            sc = scenario.Scenario(model, controller, config=config)
            out = scenario.execute(sc, with_twin=False)  # warm-up, and the plant and law (design is not timed)
            plant, law, m = out.plant, out.law, out.plant.model
            n = round(config.duration / m.opt.timestep)
            flags, contact = m.opt.disableflags, int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
            rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
            bare, plain, logged, earlier = [], [], [], []
            for i in range(trials):
                bare.append(bare_steps(m, n))
                t = time.perf_counter()
                simulate.run(plant, law, config)
                plain.append(time.perf_counter() - t)
                logged.append(logged_run(Path(tmp) / f"{model}{i}.mcap", sc, plant, law, config))
                if rk4:  # the earlier default in the same trial: implicitfast, contacts on, same run and log
                    m.opt.integrator, m.opt.disableflags = mujoco.mjtIntegrator.mjINT_IMPLICITFAST, flags & ~contact
                    earlier.append(logged_run(Path(tmp) / f"{model}{i}.mcap", sc, plant, law, config))
                    m.opt.integrator, m.opt.disableflags = mujoco.mjtIntegrator.mjINT_RK4, flags
            b, p, lg = (statistics.median(v) for v in (bare, plain, logged))
            print(f"{model}: bare mj_step loop {b * 1e3:.1f} ms, run {p * 1e3:.1f} ms, run + MCAP {lg * 1e3:.1f} ms; "
                  f"logged/bare {lg / b:.2f} (need <= 4), logging adds {100 * (lg / p - 1):.0f} % (need <= 50 %)")
            if rk4:
                ratios = [a / e for a, e in zip(logged, earlier)]
                print(f"  {model}: RK4 default run + MCAP {lg * 1e3:.1f} ms vs implicitfast with contacts (the earlier "
                      f"default) {statistics.median(earlier) * 1e3:.1f} ms: {statistics.median(ratios):.2f}x, trial by "
                      f"trial {min(ratios):.2f}-{max(ratios):.2f}x (need <= 2)")


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(0.5 if quick else 10.0, 1 if quick else 5)
