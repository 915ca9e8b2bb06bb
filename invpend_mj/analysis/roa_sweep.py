"""``invpend sweep roa``: the searches of invpend_mj.analysis.roa and the map of invpend_mj.analysis.roa_map run for a
model and law (doc 000's five limit cases for the aircraft), with their certificates, as one result and its JSON.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from invpend_mj.analysis.backends import LOCAL, Dask, Local
from invpend_mj.analysis.bounded_loop import NoCertificate
from invpend_mj.analysis.certify import Certificate
from invpend_mj.analysis.roa import (
    CASES,
    DURATION,
    PAPER_CASE,
    PLUGIN_CASE,
    along_theta,
    certify_cases,
    converged_largest,
    roa_along_theta,
    theta_brackets,
)
from invpend_mj.analysis.roa_map import (
    MAP_SPAN,
    MAX_MAP,
    MAX_RESOLUTION_DEG,
    MIN_RESOLUTION_DEG,
    RoaMap,
    axis_key,
    map_axes,
    roa_map,
)
from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant, load_plant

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
    cert: Certificate | NoCertificate,
    sampled: float,
    axes: tuple[str, str] = ("theta", "theta_dot"),
    duration: float = DURATION,
) -> dict:
    """Return a case's certificate as the JSON reports it (degrees): its reach along theta0 (a chain's first link;
    the other states 0: the nozzle at its command, at rest) beside the sampled one ``sampled`` (rad), its states,
    decay rates, the time bound from its edge, the lost bound; its boundary in the plane of the map's ``axes``
    (:func:`map_axes`); or why none.

    The reach and the boundary are those of the set a run of ``duration`` s is decided brought back from at its
    start: the level whose time bound to the innermost one fits before the criterion's last second
    (``Certificate.level_within``), the whole region only where its own bound (``time_from_edge_s``) fits."""
    if isinstance(cert, NoCertificate):
        return {"none": str(cert)}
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
