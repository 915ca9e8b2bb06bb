"""What an estimator adds to a run (issue 17 asks at most 30 %): doc 002 Task 2 (pole placement, 10 s at 1 kHz,
the law every step) with the state read exactly, against the same run fed by a Luenberger observer and by a
Kalman filter from the cart and pendulum encoders (x and theta, 10000 counts/m and 4096 counts/rev, theta noise).
``simulate.run`` on a plant, law and estimator made beforehand (the designs are not part of it); medians of 5
trials, unlogged. Run: python benchmarks/observer.py
"""

import math
import statistics
import time

from invpend_mj import design, observer, simulate
from invpend_mj.plant import load_plant
from invpend_mj.signals import Noise
from invpend_mj.simulate import RunConfig

TRIALS = 5
rep = design.design("cartpole_katupitiya", "pole-placement")
law, lin = rep.law, rep.design_model
plant = load_plant("cartpole_katupitiya")
h = plant.model.opt.timestep
sensors = observer.Sensors(("x", "theta"), noise={"theta": 1e-3}, counts={"x": 1e4, "theta": 4096.0})
base = dict(duration=10.0, initial={"theta": math.radians(2)}, noise=Noise({"theta": 1e-3}))
cases = {"the state read exactly": RunConfig(duration=10.0, initial={"theta": math.radians(2)})}
for kind in ("luenberger", "kalman"):
    est = observer.Estimator(sensors, observer.design(kind, lin, law, sensors, h))
    cases[f"{kind}, x and theta encoders"] = RunConfig(**base, estimator=est)
times = {}
for name, config in cases.items():
    trials = []
    for _ in range(TRIALS):
        t = time.perf_counter()
        simulate.run(plant, law, config, keep=False)
        trials.append(time.perf_counter() - t)
    times[name] = statistics.median(trials)
reference = times["the state read exactly"]
print("doc 002 Task 2, 10 s at 1 kHz, the law every step (median of 5):")
for name, seconds in times.items():
    print(f"  {name}: {seconds * 1e3:.0f} ms, {seconds / reference:.2f} x the exact-state run "
          f"(+{100 * (seconds / reference - 1):.0f} %; issue 17 asks <= +30 %)")
