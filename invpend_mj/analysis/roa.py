"""Region of attraction: which initial states a design brings back, found on batched MuJoCo runs.

Criterion: a run from (theta0, theta_dot0) (x0 = x_dot0 = 0) is brought back when it does
not fall and |theta| <= 1 deg over the last second of a 20 s run (doc 000's conclusion
speaks of the "small range of regulated angles"; these numbers quantify it).

* :func:`roa_along_theta` finds the largest theta0 > 0 (theta_dot0 = 0) brought back, by
  refining a bracket: each level runs at most ``points`` angles evenly inside the current bracket
  [last success, first failure], so the bracket shrinks (angles + 1) times per level until
  it is narrower than the resolution (each case runs the fewest angles a level that reach it in
  as many levels as ``points`` would take). Every level's bracket is returned, so convergence
  can be read off. It assumes the successes along theta0 form one interval from 0 (each
  level checks that its successes are contiguous and says so).
* :func:`largest_brought_back` is that search over any one-parameter family of initial states (the
  states an impulse leaves, invpend_mj.app.reproduce.doc001.sentences), from a given bracket.
* :func:`invpend_mj.analysis.roa_map.roa_map` classifies a (theta0, theta_dot0) grid. The closed loops are odd-symmetric
  (the law is linear, the limits symmetric), so only the half grid theta0 > 0 (and the
  theta0 = 0 line with theta_dot0 >= 0) is simulated and mirrored.

A chain of links on a cart (invpend_mj.model.chain) is swept the same way along theta1 (the other links
straight, every link within 1 deg for the criterion), and its map spans (theta1, theta2)
(:func:`map_axes`).

Doc 000's five limit cases (``CASES``) are model variants of the aircraft (``bundled.load_spec``):
the lateral force unbounded, no nozzle limits (ideal nozzle, +-90 deg, no rate limit), the +-20 deg
limit, plus the 60 deg/s rate limit (the paper's simulation), plus the nozzle servo's dynamics. The
cases that share a drive run in one batch.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from invpend_mj.analysis import certify, decisions
from invpend_mj.analysis.backends import LOCAL, Dask, Local, shards
from invpend_mj.analysis.bounded_loop import NoCertificate
from invpend_mj.analysis.certify import Certificate
from invpend_mj.analysis.convergence import extrapolate_search
from invpend_mj.controllers import StateFeedback
from invpend_mj.model.plant import Plant
from invpend_mj.sim.batch import run_batch

CASES: dict[str, dict[str, str]] = {
    "force_unbounded": {"nozzle": "ideal", "limits": "force"},
    "no_limits": {"nozzle": "ideal", "limits": "none"},
    "position_limit": {"nozzle": "ideal", "limits": "position"},
    "position_rate_limit": {"nozzle": "ideal", "limits": "position_rate"},
    "nozzle_dynamics": {"nozzle": "servo", "limits": "position_rate"},
}
"""Doc 000's region-of-attraction cases -> the aircraft variant (``load_plant`` switches). "No limits" has two
readings: the lateral force Z unbounded (the document's pendulum model takes Z as its input: any angle below
90 deg can be held) and the nozzle angle unbounded (|Z| <= T: static bound atan(T / (m g)))."""

CASE_LABELS = {
    "force_unbounded": "no limits: force Z unbounded",
    "no_limits": "no limits: nozzle angle unbounded",
    "position_limit": "±20° nozzle limit",
    "position_rate_limit": "±20° and 60°/s (the paper's)",
    "nozzle_dynamics": "±20°, 60°/s and the nozzle servo",
}
"""The cases in words, for figures."""

PLUGIN_CASE = "nozzle_dynamics"
"""The one case with a plugin form (``bundled.load``: the nozzle servo, the file's limits)."""

PAPER_CASE = "position_rate_limit"
"""The paper's own simulation setting (+-20 deg, 60 deg/s): the aircraft's default map."""

DURATION = 20.0


TOLERANCE = math.radians(1.0)


def brought_back(result, tolerance: float = TOLERANCE) -> np.ndarray:
    """Return which simulations of a BatchResult ran to the end and stayed within ``tolerance`` rad over
    their last second, or were proven to (stop "back", analysis.certify); one that fell, reached the end of its
    slide ("end-stop": MuJoCo's joint limit, not the law, held the cart), turned non-finite, was reset by MuJoCo or
    was proven lost is not brought back."""
    return ((result.stop == "finished") & (result.tail_max_abs_theta <= tolerance)) | (result.stop == "back")


@dataclass
class Largest:
    """The largest value brought back per case (:func:`largest_brought_back`; theta0 in rad along theta), with the
    brackets of every refinement level and the number of runs it took."""

    roa: dict[str, float]
    brackets: dict[str, list[tuple[float, float]]]
    resolution: float
    contiguous: dict[str, bool]
    runs: dict[str, int]

    @property
    def middle(self) -> dict[str, float]:
        """Return the middle of each case's last bracket: within half the resolution of its boundary."""
        return {c: (b[-1][0] + b[-1][1]) / 2 for c, b in self.brackets.items()}


def roa_along_theta(
    plants: dict[str, Plant],
    law: StateFeedback,
    *,
    resolution: float = math.radians(0.01),
    certificates: dict[str, Certificate | NoCertificate] | None = None,
    **options: Any,
) -> Largest:
    """Find the largest theta0 (rad) each case brings back, to ``resolution`` rad (all cases in one batch).

    ``certificates`` (:func:`certify_cases`): a bracket starts at [0, the lost bound] where there is one (else
    the fall limit), and runs end at their certified decisions unless ``exhaustive`` (every run to the end:
    the brute force, the same brackets). ``options``: :func:`largest_brought_back`'s (``points``, ``duration``,
    ``exhaustive``, ``backend``, ``progress``; ``backend``, invpend_mj.analysis.backends, runs the batches)."""
    return largest_brought_back(
        plants,
        law,
        along_theta(plants),
        theta_brackets(plants, certificates),
        resolution=resolution,
        certificates=certificates,
        **options,
    )


def along_theta(plants: dict[str, Plant]) -> Callable[[str, np.ndarray], np.ndarray]:
    """Return the family of initial states along theta0 (:func:`largest_brought_back`): the pendulum's theta, a
    chain's first link's, the other states 0."""

    def initial(case: str, theta0: np.ndarray) -> np.ndarray:
        X0 = np.zeros((len(theta0), len(plants[case].state_names)))
        X0[:, 1] = theta0
        return X0

    return initial


def theta_brackets(
    plants: dict[str, Plant], certificates: dict[str, Certificate | NoCertificate] | None
) -> dict[str, tuple[float, float]]:
    """Return each case's bracket along theta0, rad: [0, its lost bound] where a certificate has one, else
    [0, the fall limit]."""
    return {c: (0.0, min(p.fall_limit, _lost_bound((certificates or {}).get(c)))) for c, p in plants.items()}


def largest_brought_back(
    plants: dict[str, Plant],
    law: StateFeedback,
    initial: Callable[[str, np.ndarray], np.ndarray],
    start: dict[str, tuple[float, float]],
    *,
    near: dict[str, tuple[float, float]] | None = None,
    resolution: float,
    points: int = 10,
    duration: float = DURATION,
    certificates: dict[str, Certificate | NoCertificate] | None = None,
    exhaustive: bool = False,
    backend: Local | Dask = LOCAL,
    progress: Callable[[float], None] | None = None,
) -> Largest:
    """Find the largest value of a family of initial states each case brings back, to ``resolution`` (all cases
    in one batch): ``initial(case, values)`` gives the rows of initial states (the plant's ``state_names``) of
    a case's values, and ``start[case]`` the bracket to refine, its low end brought back (or 0) and its high end
    not. ``near[case]``: a narrower bracket (a coarser step's answer, widened) tried first: its ends are run, and
    it replaces ``start`` where they bracket the boundary. The rest as :func:`roa_along_theta`, whose family is
    theta0 along the first angle."""
    names = list(plants)
    if near:
        proofs = None if exhaustive else certificates
        ends = classify_values(
            plants, law, initial, {c: np.array(b) for c, b in near.items()}, duration, proofs, backend
        )
        start = {c: near[c] if c in near and list(ends[c]) == [True, False] else start[c] for c in names}
    brackets = {c: [start[c]] for c in names}
    contiguous = {c: True for c in names}
    width = {c: start[c][1] - start[c][0] for c in names}
    levels = max(1, math.ceil(math.log(max(width.values()) / resolution) / math.log(points + 1)))
    # each case's points per level: the fewest that reach the resolution in those levels (a bracket shrinks by
    # its points + 1 a level)
    count = {
        c: min(points, max(1, math.ceil((width[c] / resolution) ** (1 / levels) * (1 + 1e-12)) - 1)) for c in names
    }
    for level in range(levels + 2):
        if all(b[-1][1] - b[-1][0] <= resolution for b in brackets.values()):
            break
        grids = {c: np.linspace(*brackets[c][-1], count[c] + 2)[1:-1] for c in names}
        oks = classify_values(plants, law, initial, grids, duration, None if exhaustive else certificates, backend)
        for c in names:
            lo, hi = brackets[c][-1]
            good = oks[c]
            first_fail = int(np.argmin(good)) if not good.all() else len(good)
            if good[first_fail:].any():
                contiguous[c] = False
            new_lo = grids[c][first_fail - 1] if first_fail > 0 else lo
            new_hi = grids[c][first_fail] if first_fail < len(good) else hi
            brackets[c].append((float(new_lo), float(new_hi)))
        if progress is not None:
            progress(min(1.0, (level + 1) / levels))
    runs = {c: count[c] * (len(brackets[c]) - 1) + 2 * (c in (near or {})) for c in names}
    return Largest({c: brackets[c][-1][0] for c in names}, brackets, resolution, contiguous, runs)


def classify_values(
    plants: dict[str, Plant],
    law: StateFeedback,
    initial: Callable[[str, np.ndarray], np.ndarray],
    values: dict[str, np.ndarray],
    duration: float,
    certificates: dict[str, Certificate | NoCertificate] | None,
    backend: Local | Dask = LOCAL,
) -> dict[str, np.ndarray]:
    """Return which of each case's values (:func:`largest_brought_back`) are brought back, the cases of one drive
    (and so of one actuator layout) in one batch (certificates None: every run to the end)."""
    out: dict[str, np.ndarray] = {}
    for group in _batches({c: plants[c] for c in values}):
        cases = [c for c in group for _ in values[c]]
        X0 = np.concatenate([initial(c, values[c]) for c in group])
        ok = classify_on(backend, [plants[c] for c in cases], law, X0, duration, _row_certificates(cases, certificates))
        out.update(zip(group, np.split(ok, np.cumsum([len(values[c]) for c in group])[:-1])))
    return out


def certify_cases(plants: dict[str, Plant], law: StateFeedback) -> dict[str, Certificate | NoCertificate]:
    """Return each case's certificate (invpend_mj.analysis.certify), or the NoCertificate that says why it has none
    (one per plant: cases may share one)."""
    out: dict[int, Certificate | NoCertificate] = {}
    for plant in plants.values():
        if id(plant) not in out:
            try:
                out[id(plant)] = certify.certify(plant, law)
            except NoCertificate as e:
                out[id(plant)] = e
    return {case: out[id(plant)] for case, plant in plants.items()}


SEED = 4e-3
"""The second step's search (:func:`converged_largest`) first tries the first's boundary +- this fraction of it
(measured moves from 4 to 2 ms: at most 1.7e-3 of the regions; from 0.5 to 0.25 ms: 1.4e-3 of the pushes)."""


def converged_largest(
    plants_at: Callable[[float], dict[str, Plant]],
    law: StateFeedback,
    initial_at: Callable[[dict[str, Plant]], Callable[[str, np.ndarray], np.ndarray]],
    start: dict[str, tuple[float, float]],
    timesteps: tuple[float, float, float],
    *,
    resolution: float,
    known: tuple[float, dict[str, Certificate | NoCertificate]] | None = None,
    **options: Any,
) -> tuple[list[Largest], dict[str, tuple[float, float]]]:
    """Return :func:`largest_brought_back` at each of three timesteps, each half the one before (s; 4h, 2h, h), and
    each case's h -> 0 value with its error estimate (invpend_mj.analysis.convergence.extrapolate_search).

    ``plants_at(timestep)`` gives the cases' plants at a step, ``initial_at(plants)`` their family of initial
    states; ``start`` the brackets (valid at every step); ``known``: (a timestep, the certificates of its plants)
    where the caller has them (the others are made, :func:`certify_cases`); ``options``: :func:`largest_brought_back`'s
    (``progress``: over the three searches, each its share of the work, 1 / h). A finer step's search is tried
    first about the boundary the coarser ones predict: the coarsest's +- SEED of it, then the last moved on by
    half its move (first order in h) +- half that (what a second-order term leaves is far less: measured, under
    1e-2 of the move) and two resolutions."""
    found: list[Largest] = []
    progress = options.pop("progress", None)
    costs = np.cumsum([0.0] + [timesteps[0] / h for h in timesteps])  # a step's share of the work: 1 / h
    for i, h in enumerate(timesteps):
        if progress is not None:  # this step's share of the bar
            lo, hi = costs[i] / costs[-1], costs[i + 1] / costs[-1]
            options["progress"] = lambda f, lo=lo, hi=hi: progress(lo + f * (hi - lo))
        plants = plants_at(h)
        near = None
        if len(found) == 1:
            near = {c: (v - SEED * abs(v), v + SEED * abs(v)) for c, v in found[0].middle.items()}
        elif found:
            last, move = found[-1].middle, {c: (v - found[-2].middle[c]) / 2 for c, v in found[-1].middle.items()}
            near = {
                c: (v + move[c] - abs(move[c]) / 2 - 2 * resolution, v + move[c] + abs(move[c]) / 2 + 2 * resolution)
                for c, v in last.items()
            }
        found.append(
            largest_brought_back(
                plants,
                law,
                initial_at(plants),
                start,
                near=near,
                resolution=resolution,
                certificates=known[1] if known is not None and known[0] == h else certify_cases(plants, law),
                **options,
            )
        )
    fine, middle, coarse = (f.middle for f in found[::-1])
    return found, {c: extrapolate_search(fine[c], middle[c], coarse[c], resolution) for c in fine}


def _lost_bound(cert: Certificate | NoCertificate | None) -> float:
    """Return a certificate's lost bound theta_L (at rest past it a run is lost), rad; inf if none."""
    return cert.lost.theta if isinstance(cert, Certificate) else math.inf


def _row_certificates(cases: list[str], certificates: dict[str, Certificate | NoCertificate] | None) -> list | None:
    """Return the certificate of each row's case (None where it has none; None for all: the brute force)."""
    if certificates is None:
        return None
    return [c if isinstance(c, Certificate) else None for c in (certificates[case] for case in cases)]


def classify(
    plants: list[Plant],
    law: StateFeedback,
    x0: np.ndarray,
    duration: float,
    certificates: list[Certificate | None] | None,
    nthread: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> np.ndarray:
    """Return which runs from the rows of ``x0`` are brought back: the unit of work of a backend.

    ``plants``: one per row, or one for all; ``certificates``: one per row (None: no decisions for it), or None:
    every run to the end."""
    rows = plants if len(plants) == len(x0) else plants * len(x0)
    decide = None if certificates is None else decisions.decider(certificates, rows, duration)
    one = plants if len(plants) > 1 else plants[0]
    return brought_back(run_batch(one, law, x0, duration=duration, decide=decide, nthread=nthread, progress=progress))


def classify_on(
    backend: Local | Dask,
    plants: list[Plant],
    law: StateFeedback,
    x0: np.ndarray,
    duration: float,
    certificates: list | None,
    progress: Callable[[float], None] | None = None,
) -> np.ndarray:
    """Return :func:`classify` of the rows of ``x0``, run in the backend's shards."""
    tasks = [
        (
            plants[rows] if len(plants) > 1 else plants,
            law,
            x0[rows],
            duration,
            None if certificates is None else certificates[rows],
        )
        for rows in shards(len(x0), backend.shard_size(len(x0)))
    ]
    answers = dict(backend.map(classify, tasks, progress))
    return np.concatenate([answers[i] for i in range(len(tasks))])


def _batches(plants: dict[str, Plant]) -> list[list[str]]:
    """Return the cases grouped by drive and actuator count, in order: each group runs as one batch."""
    groups: dict[tuple, list[str]] = {}
    for case, plant in plants.items():
        groups.setdefault((plant.drive, plant.model.nu), []).append(case)
    return list(groups.values())
