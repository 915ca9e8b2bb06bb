"""Region of attraction: which initial states a design brings back, found on batched MuJoCo runs.

Criterion: a run from (theta0, theta_dot0) (x0 = x_dot0 = 0) is brought back when it does
not fall and |theta| <= 1 deg over the last second of a 20 s run (doc 000's conclusion
speaks of the "small range of regulated angles"; these numbers quantify it).

* :func:`roa_along_theta` finds the largest theta0 > 0 (theta_dot0 = 0) brought back, by
  refining a bracket: each level runs ``points`` angles evenly inside the current bracket
  [last success, first failure], so the bracket shrinks ~(points + 1) times per level until
  it is narrower than the resolution. Every level's bracket is returned, so convergence
  can be read off. It assumes the successes along theta0 form one interval from 0 (each
  level checks that its successes are contiguous and says so).
* :func:`roa_map` classifies a (theta0, theta_dot0) grid. The closed loops are odd-symmetric
  (the law is linear, the limits symmetric), so only the half grid theta0 > 0 (and the
  theta0 = 0 line with theta_dot0 >= 0) is simulated and mirrored.

Doc 000's four limit cases (``CASES``) are model variants of the aircraft (``bundled.load_spec``):
no limits (ideal nozzle, +-90 deg, no rate limit), the +-20 deg limit, plus the 60 deg/s rate
limit (the paper's simulation), plus the nozzle servo's dynamics.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .batch import run_batch
from .controllers import StateFeedback
from .plant import Plant, load_plant

CASES = {
    "no_limits": {"nozzle": "ideal", "limits": "none"},
    "position_limit": {"nozzle": "ideal", "limits": "position"},
    "position_rate_limit": {"nozzle": "ideal", "limits": "position_rate"},
    "nozzle_dynamics": {"nozzle": "servo", "limits": "position_rate"},
}
"""Doc 000's region-of-attraction cases -> the aircraft variant (``load_plant`` switches)."""

DURATION = 20.0
TOLERANCE = math.radians(1.0)


def case_plants(model: str = "vectored_nozzle_aircraft") -> dict[str, Plant]:
    """Return the plant of each limit case of ``CASES``."""
    return {name: load_plant(model, **switches) for name, switches in CASES.items()}


def brought_back(result, tolerance: float = TOLERANCE) -> np.ndarray:
    """Return which simulations of a BatchResult ran to the end and stayed within ``tolerance`` rad over
    their last second (one that fell, turned non-finite or was reset by MuJoCo is not brought back)."""
    return (result.stop == "finished") & (result.tail_max_abs_theta <= tolerance)


@dataclass
class AlongTheta:
    """The largest theta0 brought back per case, with the brackets of every refinement level (rad)."""

    roa: dict[str, float]
    brackets: dict[str, list[tuple[float, float]]]
    resolution: float
    contiguous: dict[str, bool]


def roa_along_theta(plants: dict[str, Plant], law: StateFeedback, *, resolution: float = math.radians(0.01),
                    points: int = 10, duration: float = DURATION,
                    progress: Callable[[float], None] | None = None) -> AlongTheta:
    """Find the largest theta0 (rad) each case brings back, to ``resolution`` rad (all cases in one batch)."""
    names = list(plants)
    upper = min(p.fall_limit for p in plants.values())
    brackets = {c: [(0.0, upper)] for c in names}
    contiguous = {c: True for c in names}
    levels = max(1, math.ceil(math.log(upper / resolution) / math.log(points + 1)))
    for level in range(levels + 2):
        if all(b[-1][1] - b[-1][0] <= resolution for b in brackets.values()):
            break
        grids = {c: np.linspace(*brackets[c][-1], points + 2)[1:-1] for c in names}
        case_of = [c for c in names for _ in grids[c]]
        theta0 = np.concatenate([grids[c] for c in names])
        X0 = np.column_stack([np.zeros_like(theta0), theta0, np.zeros_like(theta0), np.zeros_like(theta0)])
        ok = brought_back(run_batch([plants[c] for c in case_of], law, X0, duration=duration))
        for c in names:
            mask = np.array([cc == c for cc in case_of])
            lo, hi = brackets[c][-1]
            good = ok[mask]
            first_fail = int(np.argmin(good)) if not good.all() else len(good)
            if good[first_fail:].any():
                contiguous[c] = False
            new_lo = grids[c][first_fail - 1] if first_fail > 0 else lo
            new_hi = grids[c][first_fail] if first_fail < len(good) else hi
            brackets[c].append((float(new_lo), float(new_hi)))
        if progress is not None:
            progress(min(1.0, (level + 1) / levels))
    return AlongTheta({c: brackets[c][-1][0] for c in names}, brackets, resolution, contiguous)


@dataclass
class RoaMap:
    """A (theta0, theta_dot0) grid and which points were brought back."""

    theta0: np.ndarray
    theta_dot0: np.ndarray
    ok: np.ndarray  # (len(theta_dot0) x len(theta0)) bool


def roa_map(plant: Plant, law: StateFeedback, theta0: np.ndarray, theta_dot0: np.ndarray, *,
            duration: float = DURATION, progress: Callable[[float], None] | None = None) -> RoaMap:
    """Classify the grid theta0 (rad) x theta_dot0 (rad/s), symmetric about 0, using its odd symmetry."""
    T, W = np.meshgrid(theta0, theta_dot0)
    half = (T > 0) | ((T == 0) & (W >= 0))
    X0 = np.column_stack([np.zeros(half.sum()), T[half], np.zeros(half.sum()), W[half]])
    ok_half = brought_back(run_batch(plant, law, X0, duration=duration, progress=progress))
    ok = np.zeros(T.shape, dtype=bool)
    ok[half] = ok_half
    mirror = ~half
    # (theta0, theta_dot0) -> (-theta0, -theta_dot0): index reversal on a grid symmetric about 0
    ok[mirror] = ok[::-1, ::-1][mirror]
    return RoaMap(np.asarray(theta0), np.asarray(theta_dot0), ok)
