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
* :func:`roa_map` classifies a (theta0, theta_dot0) grid. The closed loops are odd-symmetric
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

from invpend_mj.analysis import certify
from invpend_mj.analysis.backends import LOCAL, Dask, Local, shards
from invpend_mj.analysis.certify import Certificate, NoCertificate
from invpend_mj.analysis.convergence import extrapolate_search
from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant, load_plant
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
    certificates: dict[str, Certificate | str] | None = None,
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
    plants: dict[str, Plant], certificates: dict[str, Certificate | str] | None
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
    certificates: dict[str, Certificate | str] | None = None,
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
    certificates: dict[str, Certificate | str] | None,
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


def certify_cases(plants: dict[str, Plant], law: StateFeedback) -> dict[str, Certificate | str]:
    """Return each case's certificate (invpend_mj.analysis.certify), or the reason it has none (one per plant: cases may
    share one)."""
    out: dict[int, Certificate | str] = {}
    for plant in plants.values():
        if id(plant) not in out:
            try:
                out[id(plant)] = certify.certify(plant, law)
            except NoCertificate as e:
                out[id(plant)] = str(e)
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
    known: tuple[float, dict[str, Certificate | str]] | None = None,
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


def _lost_bound(cert: Certificate | str | None) -> float:
    """Return a certificate's lost bound theta_L (at rest past it a run is lost), rad; inf if none."""
    return cert.lost.theta if isinstance(cert, Certificate) else math.inf


def _row_certificates(cases: list[str], certificates: dict[str, Certificate | str] | None) -> list | None:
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
    decide = None if certificates is None else certify.decider(certificates, rows, duration)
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


@dataclass
class RoaMap:
    """A grid of two initial states (``axes``: theta0 and theta_dot0, a chain's theta1 and theta2; SI units)
    and which points were brought back."""

    a: np.ndarray
    b: np.ndarray
    ok: np.ndarray  # (len(b) x len(a)) bool
    axes: tuple[str, str] = ("theta", "theta_dot")


def map_axes(plant: Plant) -> tuple[str, str]:
    """Return the two initial states a map spans: (theta, theta_dot), or a chain's first two link angles."""
    names = plant.state_names
    return (names[1], names[3]) if len(plant.hinges) == 1 else (names[1], names[2])


def axis_key(name: str) -> str:
    """Return the JSON key of a map axis, in degrees: theta0_deg, theta_dot0_degps, theta1_0_deg."""
    base = f"{name}0" if name in ("theta", "theta_dot") else f"{name}_0"
    return base + ("_degps" if name.endswith("_dot") else "_deg")


def roa_map(
    plant: Plant,
    law: StateFeedback,
    a: np.ndarray,
    b: np.ndarray,
    *,
    duration: float = DURATION,
    exhaustive: bool = False,
    certificate: Certificate | str | None = None,
    backend: Local | Dask = LOCAL,
    progress: Callable[[float], None] | None = None,
) -> RoaMap:
    """Classify the grid ``a`` x ``b`` of the plant's ``map_axes`` (rad, rad/s), symmetric about 0, using its
    odd symmetry (the other states 0).

    ``certificate`` (:func:`certify_cases`; not with ``exhaustive``): runs end at their certified decisions.
    ``exhaustive``: run every point (half of them, by the symmetry) to the end. Otherwise the map follows the boundary:
    a coarse grid (a stride of a power of two, at least 8 cells a side) is run first; a cell whose four corners
    agree, and whose eight neighbours' corners agree too, takes its corners' answer for every point inside it;
    the others are refined to half the stride, and so on down to the requested grid, where every point left is
    run. The answer is the brute force's wherever no island of the other answer is smaller than a cell of the
    level that filled it and clear of its neighbours' corners (tests and ``benchmarks/roa.py`` compare the two).
    """
    axes = map_axes(plant)
    names = plant.state_names
    na, nb = len(a), len(b)
    known = np.full((nb, na), -1, dtype=np.int8)  # -1 not known yet, else 0 / 1
    done = [0]  # points run so far
    total = (na * nb + 1) // 2

    def run(points: np.ndarray) -> None:
        """Run the unknown (row, column) ``points``, each pair of mirror images once (the lower index), and record
        the answer for both (over an inferred one: a run is the answer)."""
        i, j = points[:, 0], points[:, 1]
        unknown = known[i, j] < 0
        i, j = i[unknown], j[unknown]
        mirror_first = (nb - 1 - i) * na + (na - 1 - j) < i * na + j
        i, j = np.where(mirror_first, nb - 1 - i, i), np.where(mirror_first, na - 1 - j, j)
        flat = np.unique(i * na + j)
        if not len(flat):
            return
        i, j = flat // na, flat % na
        X0 = np.zeros((len(flat), len(names)))
        X0[:, names.index(axes[0])], X0[:, names.index(axes[1])] = a[j], b[i]

        bar = None if progress is None else lambda f: progress(min(1.0, (done[0] + f * len(flat)) / total))
        proofs = None if exhaustive or not isinstance(certificate, Certificate) else [certificate] * len(flat)
        ok = classify_on(backend, [plant], law, X0, duration, proofs, progress=bar)
        known[i, j] = ok
        known[nb - 1 - i, na - 1 - j] = ok
        done[0] += len(flat)

    if exhaustive:
        run(_product(np.arange(nb), np.arange(na)))
        return RoaMap(np.asarray(a), np.asarray(b), known.astype(bool), axes)
    stride = 1
    while (min(na, nb) - 1) // (2 * stride) >= 8:
        stride *= 2
    ia, ib = _grid_indices(na, stride), _grid_indices(nb, stride)
    run(_product(ib, ia))
    while True:
        corners = known[np.ix_(ib, ia)]
        mixed = (corners[:-1, :-1] != corners[1:, :-1]) | (corners[:-1, :-1] != corners[:-1, 1:])
        mixed |= corners[:-1, :-1] != corners[1:, 1:]
        near = mixed.copy()  # a mixed cell and its eight neighbours are refined
        near[1:, :] |= mixed[:-1, :]
        near[:-1, :] |= mixed[1:, :]
        wide = near.copy()
        wide[:, 1:] |= near[:, :-1]
        wide[:, :-1] |= near[:, 1:]
        for ci, cj in zip(*np.nonzero(~wide)):
            block = known[ib[ci] : ib[ci + 1] + 1, ia[cj] : ia[cj + 1] + 1]
            block[block < 0] = corners[ci, cj]
        if stride == 1:
            break
        stride //= 2
        ia, ib = _grid_indices(na, stride), _grid_indices(nb, stride)
        run(_product(ib, ia))
    if progress is not None:
        progress(1.0)
    assert (known >= 0).all(), "a point of the map was left unclassified"
    return RoaMap(np.asarray(a), np.asarray(b), known.astype(bool), axes)


def _grid_indices(n: int, stride: int) -> np.ndarray:
    """Return the indices 0, stride, 2 stride, ... of a side of n points, and its last, n - 1."""
    return np.unique(np.append(np.arange(0, n, stride), n - 1))


def _product(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Return every (row, column) pair of two index arrays, as an (n x 2) array."""
    r, c = np.meshgrid(rows, cols, indexing="ij")
    return np.column_stack([r.ravel(), c.ravel()])


@dataclass(frozen=True)
class DecisionCheck:
    """Decisions against full runs on random initial states (:func:`check_decisions`)."""

    initial: np.ndarray  # (n x states) the initial states
    full: np.ndarray  # brought back by full runs
    decided: np.ndarray  # brought back with the runs ending at their decisions
    stop: np.ndarray  # the decided runs' stops ("back", "lost", "fell", "finished", ...)
    mean_stop_s: float  # the decided runs' mean length
    edge: float  # the boundary along theta0 the near samples lie about, rad

    @property
    def mismatches(self) -> int:
        return int((self.full != self.decided).sum())


def check_decisions(
    plant: Plant, law: StateFeedback, certificate: Certificate, n: int, duration: float, seed: int
) -> DecisionCheck:
    """Run n random initial states (at rest but for theta and theta_dot, a chain's first link's) to the end and
    with decisions.

    Three quarters lie over the region's surroundings (|theta0| <= 1.3 x the boundary along theta0,
    |theta_dot0| <= 1.5 x it per second), a quarter within 0.05 deg of that boundary, theta_dot0 = 0, either sign;
    the boundary is found first by the decided search to 0.02 deg."""
    rng = np.random.default_rng(seed)
    along = roa_along_theta(
        {"case": plant}, law, resolution=math.radians(0.02), duration=duration, certificates={"case": certificate}
    )
    edge = along.roa["case"]
    x0 = np.zeros((n, len(plant.state_names)))
    near = n // 4
    wide = n - near
    x0[:wide, 1] = rng.uniform(-1.3, 1.3, wide) * edge
    x0[:wide, plant.state_names.index(f"{plant.angle}_dot")] = rng.uniform(-1.5, 1.5, wide) * edge
    x0[wide:, 1] = rng.choice([-1, 1], near) * (edge + rng.uniform(-1, 1, near) * math.radians(0.05))
    full = brought_back(run_batch(plant, law, x0, duration=duration))
    decided = run_batch(plant, law, x0, duration=duration, decide=certify.Decider(certificate, plant, duration))
    length = float(np.where(np.isnan(decided.stop_time), duration, decided.stop_time).mean())
    return DecisionCheck(x0, full, brought_back(decided), decided.stop, length, edge)


MAX_MAP = 1001
"""Largest map side: 1001 x 1001 is about 2 h of 20 s runs on 2 cores (101 x 101: 75 s)."""
MIN_RESOLUTION_DEG, MAX_RESOLUTION_DEG = 1e-6, 10.0
"""Resolution along theta0: finer than 1e-6 deg is past the float resolution of the brackets' ends;
coarser than 10 deg says nothing of a range of at most 89 deg."""
MAP_SPAN = (1.6, 2.6)
"""A map spans +-1.6 x the largest theta0 brought back, and +-2.6 x that in deg/s of theta_dot0 (a chain's
map +-1.6 x of both link angles)."""
CRITERION = "not fallen and |theta| <= 1 deg over the last 1 s"


@dataclass(frozen=True)
class Sweep:
    """A region-of-attraction sweep (``invpend sweep roa``): per case the largest theta0 brought back, deg,
    the brackets of every refinement level, deg, and whether the successes were contiguous; and a map. Asked for
    an error estimate, per case its h -> 0 value and the discretisation error of the one at the model's step,
    deg (:func:`sweep`)."""

    model: str
    controller: str
    duration_s: float
    resolution_deg: float
    roa_deg: dict[str, float]
    brackets_deg: dict[str, list[list[float]]]
    contiguous: dict[str, bool]
    equilibrium_offset_deg: float | list[float]
    links: int = 1
    map_case: str | None = None
    map: RoaMap | None = None
    certificates: dict[str, dict] | None = None
    converged_deg: dict[str, float] | None = None
    error_est_deg: dict[str, float] | None = None

    def to_json(self) -> dict:
        """Return the sweep as ``--json`` writes it (degrees, the map's points brought back as 0/1)."""
        out = {
            "model": self.model,
            "controller": self.controller,
            "criterion": CRITERION,
            "duration_s": self.duration_s,
            "resolution_deg": self.resolution_deg,
            "roa_deg": self.roa_deg,
            "brackets_deg": self.brackets_deg,
            "contiguous": self.contiguous,
            "equilibrium_offset_deg": self.equilibrium_offset_deg,
            "links": self.links,
        }
        if self.error_est_deg is not None:
            out["roa_error_est_deg"] = self.error_est_deg
            out["roa_converged_deg"] = self.converged_deg
        if self.map is not None:
            axes = self.map.axes
            grid = {
                "case": self.map_case,
                "axes": [axis_key(a) for a in axes],
                axis_key(axes[0]): np.degrees(self.map.a),
                axis_key(axes[1]): np.degrees(self.map.b),
                "brought_back": self.map.ok.astype(int),
                "fraction": float(self.map.ok.mean()),
            }
            cert = (self.certificates or {}).get(self.map_case or "", {})
            if "boundary_deg" in cert:
                grid["certified_boundary_deg"] = cert["boundary_deg"]
            out["map"] = grid
        if self.certificates is not None:
            out["certificate"] = {
                c: {k: v for k, v in j.items() if k != "boundary_deg"} for c, j in self.certificates.items()
            }
        return out


def certificate_json(
    cert: Certificate | str, sampled: float, axes: tuple[str, str] = ("theta", "theta_dot"), duration: float = DURATION
) -> dict:
    """Return a case's certificate as the JSON reports it (degrees): its reach along theta0 (a chain's first link;
    the other states 0: the nozzle at its command, at rest) beside the sampled one ``sampled`` (rad), its states,
    decay rates, the time bound from its edge, the lost bound; its boundary in the plane of the map's ``axes``
    (:func:`map_axes`); or why none.

    The reach and the boundary are those of the set a run of ``duration`` s is decided brought back from at its
    start: the level whose time bound to the innermost one fits before the criterion's last second
    (``Certificate.level_within``), the whole region only where its own bound (``time_from_edge_s``) fits."""
    if isinstance(cert, str):
        return {"none": cert}
    level = cert.level_within(duration - 1.0)  # the criterion's last second (certify.Decider's tail)
    extent = cert.extent(cert.loop.angles[0], level)
    angles = np.linspace(0, 2 * np.pi, 73)
    radius = cert.slice_radius(*axes, angles, level)
    return {
        "theta0_deg": math.degrees(extent),
        "fraction_of_sampled": extent / sampled if sampled > 0 else None,
        "states": list(cert.loop.states),
        "decay_per_s": [float(cert.decay.min()), float(cert.decay.max())],
        "time_from_edge_s": float(cert.time_to_criterion(cert.levels[0])),
        "theta_lost_deg": math.degrees(cert.lost.theta) if math.isfinite(cert.lost.theta) else None,
        "boundary_deg": np.degrees(np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])).tolist(),
    }


def sweep_plants(
    model: str = "vectored_nozzle_aircraft",
    limits: str | None = None,
    rate_limiter: str = "native",
    timestep: float | None = None,
    *,
    slider: str | None = None,
    hinge: str | None = None,
) -> dict[str, Plant]:
    """Return the plants a sweep runs: doc 000's limit cases (``limits``: comma-separated, default all) for a
    nozzle model, the model with its force limit for a cart (``timestep``: in place of the model's, s; ``slider``,
    ``hinge``: the joints that pick the plant in the model, None: the only ones)."""
    pick: dict = {"slider": slider, "hinge": hinge}
    if load_plant(model, rate_limiter=rate_limiter, **pick).drive != "nozzle":
        if limits:
            raise InputError("--limits applies to the nozzle aircraft; a cart model keeps its force limit")
        return {"force_limit": load_plant(model, timestep=timestep, **pick)}
    cases = limits.split(",") if limits else list(CASES)
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        raise InputError(f"--limits {limits}: unknown case {unknown[0]!r} (cases: {', '.join(CASES)})")
    other = [c for c in cases if rate_limiter == "plugin" and c != PLUGIN_CASE]
    if other:
        raise InputError(
            f"--rate-limiter plugin: case {other[0]} has no plugin form (only the nozzle servo with the file's "
            f"limits has one); pass --limits {PLUGIN_CASE}"
        )
    return {
        c: load_plant(
            model,
            nozzle=CASES[c]["nozzle"],
            limits=CASES[c]["limits"],
            rate_limiter=rate_limiter,
            timestep=timestep,
            **pick,
        )
        for c in cases
    }


def check_sweep(*, resolution_deg: float, duration: float, map_points: int | None) -> None:
    """Raise InputError unless a sweep's resolution, duration and map size are in range."""
    if not (math.isfinite(resolution_deg) and MIN_RESOLUTION_DEG <= resolution_deg <= MAX_RESOLUTION_DEG):
        raise InputError(
            f"--resolution-deg {resolution_deg:g}: expected {MIN_RESOLUTION_DEG:g} to {MAX_RESOLUTION_DEG:g} deg"
        )
    if not (math.isfinite(duration) and duration > 1.0):
        raise InputError(f"--duration-s {duration:g}: expected more than the criterion's last 1 s")
    if map_points is not None and not 2 <= map_points <= MAX_MAP:
        raise InputError(f"--map {map_points}: expected a grid of 2 to {MAX_MAP} points a side")


def sweep(
    model: str,
    plants: dict[str, Plant],
    law: StateFeedback,
    *,
    resolution_deg: float = 0.01,
    duration: float = DURATION,
    map_points: int | None = None,
    map_case: str | None = None,
    exhaustive: bool = False,
    plants_at: Callable[[float], dict[str, Plant]] | None = None,
    backend: Local | Dask = LOCAL,
    progress: Callable[[str], Callable[[float], None]] | None = None,
) -> Sweep:
    """Run a sweep: the largest theta0 per case (:func:`roa_along_theta`), and a ``map_points``-square map of
    ``map_case`` (default the paper's setting for the aircraft, PAPER_CASE; the last case otherwise) if asked.

    Each case's certificate (:func:`certify_cases`) ends runs at their certified decisions and is reported
    (:func:`certificate_json`); ``exhaustive``: every run goes to the end and the map runs every point (the
    brute force: the same answers, the same certificate reported). ``plants_at(timestep)``, the cases at another
    step (``invpend sweep roa --error-estimate``): the search is repeated at half and a quarter of the model's
    step (:func:`converged_largest`), and each case's error at the model's step estimated as its distance from the
    h -> 0 value plus that value's estimate. ``backend`` (invpend_mj.analysis.backends) runs the batches.
    ``progress(label)`` returns the progress callback of each stage.
    """
    check_sweep(resolution_deg=resolution_deg, duration=duration, map_points=map_points)
    case = (PAPER_CASE if PAPER_CASE in plants else list(plants)[-1]) if map_case is None else map_case
    if map_points is not None and case not in plants:
        raise InputError(f"--map-case {case}: not among the swept cases ({', '.join(plants)})")
    certificates = certify_cases(plants, law)
    search = {"duration": duration, "exhaustive": exhaustive, "backend": backend}
    converged_deg = error_est_deg = None
    if plants_at is None:
        along = roa_along_theta(
            plants,
            law,
            resolution=math.radians(resolution_deg),
            certificates=certificates,
            progress=progress("roa") if progress else None,
            **search,
        )
    else:
        h = next(iter(plants.values())).model.opt.timestep
        found, converged = converged_largest(
            lambda step: plants if step == h else plants_at(step),
            law,
            along_theta,
            theta_brackets(plants, certificates),
            (h, h / 2, h / 4),
            resolution=math.radians(resolution_deg),
            known=(h, certificates),
            progress=progress("roa") if progress else None,
            **search,
        )
        along = found[0]
        converged_deg = {c: math.degrees(v) for c, (v, _) in converged.items()}
        error_est_deg = {c: math.degrees(abs(along.roa[c] - v) + e) for c, (v, e) in converged.items()}
    roa_deg = {c: math.degrees(v) for c, v in along.roa.items()}
    grid = None
    if map_points is not None:
        reach = max(roa_deg.values())
        span = MAP_SPAN[1] if map_axes(plants[case])[1].endswith("_dot") else MAP_SPAN[0]
        th = np.radians(np.linspace(-MAP_SPAN[0] * reach, MAP_SPAN[0] * reach, map_points))
        w = np.radians(np.linspace(-span * reach, span * reach, map_points))
        grid = roa_map(
            plants[case],
            law,
            th,
            w,
            duration=duration,
            exhaustive=exhaustive,
            certificate=certificates[case],
            backend=backend,
            progress=progress(f"map {case}") if progress else None,
        )
    return Sweep(
        model,
        law.name,
        duration,
        resolution_deg,
        roa_deg,
        {c: [[math.degrees(a), math.degrees(b)] for a, b in br] for c, br in along.brackets.items()},
        along.contiguous,
        next(iter(plants.values())).equilibrium_offset_deg,
        len(next(iter(plants.values())).hinges),
        case if grid is not None else None,
        grid,
        {c: certificate_json(cert, along.roa[c], map_axes(plants[c]), duration) for c, cert in certificates.items()},
        converged_deg,
        error_est_deg,
    )
