"""What an estimator adds to a run (issue 17 asks at most 30 %): doc 002 Task 2 (pole placement, 10 s, the law at
1 kHz) reading the state with noise on theta, against the same run fed by a Luenberger observer and by a Kalman
filter from the cart and pendulum encoders (x and theta, 10000 counts/m and 4096 counts/rev, the same noise on
theta); with physics at the model's 1 ms step and at reproduce's 0.25 ms.
``simulate.run`` on a plant, law and estimator made beforehand (the designs are not part of it); medians of 5
trials, unlogged. Run: python benchmarks/observer.py (--quick: one trial of 0.5 s runs)
"""

import math
import statistics
import time

from _timing import arguments

from invpend_mj.design import laws
from invpend_mj.model.plant import load_plant
from invpend_mj.sim import measurement, observer, simulate
from invpend_mj.sim.signals import Noise
from invpend_mj.sim.simulate import RunConfig

sensors = measurement.Sensors(("x", "theta"), noise={"theta": 1e-3}, counts={"x": 1e4, "theta": 4096.0})


def median_run(plant, law, config, trials: int) -> float:
    """Return the median wall time of ``trials`` unlogged runs, s."""
    seconds = []
    for _ in range(trials):
        t = time.perf_counter()
        simulate.run(plant, law, config, keep=False)
        seconds.append(time.perf_counter() - t)
    return statistics.median(seconds)


def parser():
    return arguments(__doc__)


def main(duration: float, trials: int) -> None:
    rep = laws.design("cartpole_katupitiya", "pole-placement")
    law, lin = rep.law, rep.design_model
    for step, label in ((1e-3, "physics at 1 ms (the model's step), the law every step"),
                        (2.5e-4, "physics at 0.25 ms (reproduce's step), the law at 1 kHz")):
        plant = load_plant("cartpole_katupitiya", timestep=step)
        base = dict(duration=duration, initial={"theta": math.radians(2)}, noise=Noise({"theta": 1e-3}),
                    control_period=1e-3)
        times = {"the state read, with the same noise": median_run(plant, law, RunConfig(**base), trials)}
        for kind in ("luenberger", "kalman"):
            est = observer.Estimator(sensors, observer.design(kind, lin, law, sensors, 1e-3))
            config = RunConfig(**base, estimator=est)
            times[f"{kind} from the x and theta encoders"] = median_run(plant, law, config, trials)
        reference = times["the state read, with the same noise"]
        print(f"doc 002 Task 2, {duration:g} s, {label} (median of {trials}):")
        for name, seconds in times.items():
            print(f"  {name}: {seconds * 1e3:.0f} ms, {seconds / reference:.2f} x "
                  f"(+{100 * (seconds / reference - 1):.0f} %; issue 17 asks <= +30 %)")


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(0.5 if quick else 10.0, 1 if quick else 5)
