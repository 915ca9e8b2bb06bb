"""The region of attraction as a (theta0, theta_dot0) map (a chain's (theta1, theta2)) that follows the boundary
(invpend_mj.analysis.roa's criterion and classification), and the certificate's early decisions checked against
full runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from invpend_mj.analysis import decisions
from invpend_mj.analysis.backends import LOCAL, Dask, Local
from invpend_mj.analysis.bounded_loop import NoCertificate
from invpend_mj.analysis.certify import Certificate
from invpend_mj.analysis.roa import DURATION, brought_back, classify_on, roa_along_theta
from invpend_mj.controllers import StateFeedback
from invpend_mj.model.plant import Plant
from invpend_mj.sim.batch import run_batch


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
    certificate: Certificate | NoCertificate | None = None,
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
    decided = run_batch(plant, law, x0, duration=duration, decide=decisions.Decider(certificate, plant, duration))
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
