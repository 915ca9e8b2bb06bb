"""Certified decisions against full 20 s runs (issue 15): 2000 random initial states per case, a quarter within
0.05 deg of the boundary along theta0 (roa.check_decisions), for doc 000's four limit cases and the LQR design of
doc 002's cart-pendulum; prints the disagreements (there must be none) and the decided runs' mean length against
the 20 s of a full run.

Run: python benchmarks/roa_decisions.py [samples]
"""

import sys
import time

from invpend_mj import certify, roa, scenario
from invpend_mj.plant import load_plant

n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
aircraft = scenario.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
plants = roa.sweep_plants()
subjects = [(c, plants[c], aircraft) for c in ("force_unbounded", "position_limit", "position_rate_limit",
                                                "nozzle_dynamics")]
subjects.append(("cartpole_katupitiya lqr", load_plant("cartpole_katupitiya"),
                 scenario.design_law("cartpole_katupitiya", "lqr", {})))
total = 0
for name, plant, law in subjects:
    t = time.perf_counter()
    check = roa.check_decisions(plant, law, certify.certify(plant, law), n, 20.0, seed=2026)
    total += check.mismatches
    print(f"{name}: {n} samples ({n // 4} within 0.05 deg of {check.edge * 57.29577951308232:.3f} deg), "
          f"{check.mismatches} disagree with the full runs; {int(check.full.sum())} brought back; decided: "
          f"{int((check.stop == 'back').sum())} back, {int((check.stop == 'lost').sum())} lost; mean length "
          f"{check.mean_stop_s:.2f} s of 20 s ({20 / check.mean_stop_s:.1f}x shorter); {time.perf_counter() - t:.0f} s",
          flush=True)
print(f"disagreements in all: {total}")
