"""A grid sweep (``invpend sweep grid``): a closed-loop run at every combination of the varied names, each
summarised as ``invpend run`` summarises it, in a Parquet table with the sweep's definition in its metadata.

Varied names (``--vary NAME=LO:HI:N`` or ``NAME=V1,V2,...``): initial states (``INITIAL``), a model's parameters
(invpend_mj.model.variants, each variant compiled once), the law's design options by their flag names (``omega_z``,
``r``, ``q_theta``, ...; ``poles`` takes sets of poles separated by ``;``) and the noise ``seed`` (with
``--noise``). The law is designed as ``run`` designs it, on the document's analytic model (a user's model: its
MJCF's parameters), with the point's design options; a model parameter changes the plant the law runs on, not
the design (a robustness study). Points are numbered in the order of the ``--vary`` flags, the last varying
fastest.

The runs go in shards (``run_shard``, a ``mujoco.batch`` call each) to a backend (invpend_mj.analysis.backends); the
client checks each model edit (``variants.check``) and designs each law once, and the process that runs a shard
compiles each model variant it meets once (``model_variants``, keyed on the compiled model's content; a user's MJCF
must be at the same path there). Each
finished shard is kept in a checkpoint folder beside the output (``OUT.checkpoint``); an interrupted sweep
(Ctrl-C, SIGTERM) leaves it, ``--resume`` runs only the points it lacks and writes the same table, and the
folder goes once the table is written. A point whose model variant or design cannot be made is a row with its
reason in ``error`` (stop "invalid") and no figures.
"""

from __future__ import annotations

import collections
import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from invpend_mj.analysis.backends import LOCAL, Dask, Local, shards
from invpend_mj.analysis.grid_checkpoint import Checkpoint, short
from invpend_mj.analysis.grid_points import INITIAL, Definition, point_design
from invpend_mj.controllers import StateFeedback
from invpend_mj.design import options
from invpend_mj.design.laws import design_law, design_model
from invpend_mj.errors import InputError
from invpend_mj.io import files
from invpend_mj.model import variants
from invpend_mj.model.plant import Plant, load_plant
from invpend_mj.sim import observer
from invpend_mj.sim.batch import SUMMARY, run_batch
from invpend_mj.sim.observer import Estimator

SCHEMA = "invpend-mj/grid/1"
"""The table's metadata schema (key ``invpend-mj`` of the Parquet file's metadata, JSON)."""

SHARD_MOST = 256
"""Most points of a shard."""

VARIANTS_KEPT = 1024
"""Compiled model variants a process keeps (about 30 kB each)."""

FAILED = {"error": None, **dict.fromkeys(SUMMARY), "stop": "invalid"}
"""The row of a point that could not run (its ``error`` filled in)."""

SHARD_BYTES = 64 * 2**20
"""Most memory of a shard's theta samples (it keeps theta at every step of its runs: 256 x 20 s at 1 ms: 41 MB)."""


def shard_most(duration: float, h: float) -> int:
    """Return the most points of a shard of runs of ``duration`` s at step ``h`` (SHARD_MOST, SHARD_BYTES)."""
    return max(1, min(SHARD_MOST, SHARD_BYTES // (8 * (round(duration / h) + 1))))


@dataclass
class Prepared:
    """A grid's points made ready: the model edits (name, value), law (and its estimator, if the law is fed one),
    initial state and seed of each, or why it cannot run."""

    points: list[dict]
    edits: list[tuple]
    laws: list[StateFeedback | None]
    estimators: list[Estimator | None]
    x0: np.ndarray
    seeds: list[int]
    errors: list[str | None]
    nominal: Plant


def prepare(definition: Definition) -> Prepared:
    """Check every point's model edits (``variants.check``; the variants are compiled where the runs go, by
    :func:`run_shard`) and design its law (each design once); a point that cannot be made gets its reason."""
    nominal = load_plant(definition.model, nozzle=definition.nozzle, limits=definition.limits, **definition.pick)
    points = definition.points()
    checked: dict[tuple, str | None] = {}
    made_laws: dict[tuple, StateFeedback | InputError] = {}
    made_estimators: dict[tuple, Estimator | InputError | None] = {}
    states = nominal.state_names
    x0 = np.zeros((len(points), len(states)))
    column = {n: states.index(s.replace("theta", nominal.angle)) for n, (s, _) in INITIAL.items()}  # a chain: link 1
    for name, value in definition.initial.items():
        x0[:, column[name]] = value * INITIAL[name][1]
    all_edits, laws, estimators, errors, seeds = [], [], [], [], []
    for i, point in enumerate(points):
        edits = tuple((n, v) for n, v in point.items() if n in variants.PARAMETERS)
        if edits not in checked:
            try:
                variants.check(nominal, dict(edits))
                checked[edits] = None
            except InputError as exc:
                checked[edits] = str(exc)
        given = point_design(definition, point)
        key = tuple(sorted(given.items()))
        if key not in made_laws:
            try:
                with options.naming(given):
                    made_laws[key] = design_law(
                        definition.model,
                        definition.controller,
                        options.design_options(definition.controller, given),
                        **definition.pick,
                    )
            except InputError as exc:
                made_laws[key] = exc
        law = made_laws[key]
        if key not in made_estimators:
            try:
                made_estimators[key] = (
                    None if isinstance(law, InputError) else _estimator(definition, nominal, law, given)
                )
            except InputError as exc:
                made_estimators[key] = exc
        est = made_estimators[key]
        for name, value in point.items():
            if name in INITIAL:
                x0[i, column[name]] = value * INITIAL[name][1]
        error = checked[edits] or next((str(e) for e in (law, est) if isinstance(e, InputError)), None)
        all_edits.append(edits)
        laws.append(law if isinstance(law, StateFeedback) and error is None else None)
        estimators.append(est if isinstance(est, Estimator) and error is None else None)
        errors.append(error)
        seeds.append(int(point.get("seed", definition.seed)))
    return Prepared(points, all_edits, laws, estimators, x0, seeds, errors, nominal)


def _estimator(definition: Definition, nominal: Plant, law: StateFeedback, given: dict) -> Estimator | None:
    """Return the estimator that feeds ``law`` (designed on the law's own model, at the model's step: a grid's law
    runs every step), None if the definition has none; raise InputError if it cannot be made."""
    if not definition.estimator:
        return None
    with options.naming(given):
        lin = design_model(
            definition.model,
            definition.controller,
            options.design_options(definition.controller, given),
            **definition.pick,
        )
    return observer.from_options(
        nominal, law, lin, noise=definition.noise, tc=nominal.model.opt.timestep, **definition.estimator
    )


_VARIANTS: collections.OrderedDict[tuple, Plant] = collections.OrderedDict()
"""Model variants compiled in this process, keyed on the compiled nominal model's content (:func:`digest`), the
switches and the edits; the VARIANTS_KEPT most recent kept. A long-lived worker given a changed file at the same path
compiles it anew."""


def digest(model: mujoco.MjModel) -> str:
    """Return the SHA-256 of the compiled model (``mj_saveModel``'s bytes): equal for equal models, whatever path."""
    buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return hashlib.sha256(buffer.tobytes()).hexdigest()


def model_variants(model: tuple[str, str, str, str | None, str | None], edits: list[tuple]) -> list[Plant | InputError]:
    """Return ``model`` ((name or path, nozzle, limits, slider, hinge)) with each entry of ``edits`` ((name, value),
    ...) compiled (``variants.variant``), or the InputError that says why it cannot be: the nominal model loaded
    once, each variant compiled once in each process that runs it (a worker, or this one)."""
    name, nozzle, limits, slider, hinge = model
    nominal = load_plant(name, nozzle=nozzle, limits=limits, slider=slider, hinge=hinge)
    key = (digest(nominal.model), model[1:])
    out: list[Plant | InputError] = []
    for e in edits:
        if not e:
            out.append(nominal)
            continue
        if (key, e) not in _VARIANTS:
            try:
                _VARIANTS[key, e] = variants.variant(name, nominal, dict(e), nozzle=nozzle, limits=limits)
            except InputError as exc:
                out.append(exc)
                continue
            if len(_VARIANTS) > VARIANTS_KEPT:
                _VARIANTS.popitem(last=False)
        _VARIANTS.move_to_end((key, e))
        out.append(_VARIANTS[key, e])
    return out


def run_shard(
    model: tuple[str, str, str, str | None, str | None],
    edits: list[tuple],
    laws: list[StateFeedback],
    estimators: list[Estimator | None],
    x0: np.ndarray,
    duration: float,
    noise: np.ndarray | None,
    seeds: list[int],
    nthread: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[dict]:
    """Return the rows of the runs from the rows of ``x0``, each on ``model`` ((name or path, nozzle, limits, slider,
    hinge))
    with its edits (:func:`model_variants`), its law and its estimator: the summary, ``error`` None; or, where the
    variant does not compile, the reason and no figures. The runs that share an estimator (or have none) run as
    one batch. The unit of work of a backend."""
    plants = model_variants(model, edits)
    rows: list[dict] = [dict(FAILED, error=str(p)) if isinstance(p, InputError) else {} for p in plants]
    compiled = {i: p for i, p in enumerate(plants) if isinstance(p, Plant)}
    groups: dict[int, list[int]] = {}
    for i in compiled:
        groups.setdefault(id(estimators[i]), []).append(i)
    for ok in groups.values():
        runs = [compiled[i] for i in ok]
        one_plant: Plant | list[Plant] = runs if len({id(p) for p in runs}) > 1 else runs[0]
        chosen = [laws[i] for i in ok]
        one_law = chosen if len({id(lw) for lw in chosen}) > 1 else chosen[0]
        result = run_batch(
            one_plant,
            one_law,
            x0[ok],
            duration=duration,
            noise=noise,
            seeds=[seeds[i] for i in ok] if noise is not None else None,
            estimator=estimators[ok[0]],
            summarise=True,
            nthread=nthread,
            progress=progress,
        )
        assert result.summaries is not None
        for i, summary in zip(ok, result.summaries):
            rows[i] = {"error": None, **summary}
    return rows


@dataclass
class Grid:
    """A finished grid sweep: its definition, points and rows (the table's columns)."""

    definition: Definition
    points: list[dict]
    rows: list[dict]
    laws: list[StateFeedback | None]
    backend: str

    def columns(self) -> dict[str, list]:
        """Return the table's columns: ``point``, each varied name, ``error``, the summary's figures and the
        point's gains ``K_<state>`` (null for a point that could not run)."""
        out: dict[str, list] = {"point": list(range(len(self.points)))}
        for axis in self.definition.axes:
            out[axis.name] = [p[axis.name] for p in self.points]
        for key in ("error", *SUMMARY):
            out[key] = [row.get(key) for row in self.rows]
        states = next(lw.states for lw in self.laws if lw is not None)
        for k, state in enumerate(states):
            out[f"K_{state}"] = [None if lw is None else float(np.ravel(lw.K)[k]) for lw in self.laws]
        return out

    def metadata(self) -> dict:
        law = next(lw for lw in self.laws if lw is not None)
        return {
            "schema": SCHEMA,
            "definition": self.definition.to_json(),
            "law": {"name": law.name, "law": law.law, "states": list(law.states), "K_unit": "N per SI unit"},
            "versions": versions(),
        }


def versions() -> dict[str, str]:
    import pyarrow

    return {**files.versions(), "pyarrow": pyarrow.__version__}


def sweep(
    definition: Definition, out: Path, *, backend: Local | Dask = LOCAL, resume: bool = False, quiet: bool = False
) -> Grid:
    """Run every point of ``definition`` on ``backend`` and write the table to ``out`` (Parquet); finished shards
    are kept in a checkpoint beside it until the table is written (module docstring)."""
    prepared = prepare(definition)
    n = len(prepared.points)
    most = shard_most(definition.duration, prepared.nominal.model.opt.timestep)
    noise = None
    if definition.noise:
        from invpend_mj.sim.signals import Noise

        noise = Noise(definition.noise).vector(prepared.nominal.state_names)
    checkpoint = Checkpoint(out, definition.to_json(), resume=resume, points=n)
    try:
        return _run(definition, prepared, checkpoint, out, most, noise, backend, quiet)
    except KeyboardInterrupt:
        raise
    except BaseException:
        if checkpoint.created:  # a sweep that failed leaves no checkpoint of its own to block the next try
            checkpoint.remove()
        raise


def _run(
    definition: Definition,
    prepared: Prepared,
    checkpoint: Checkpoint,
    out: Path,
    most: int,
    noise: np.ndarray | None,
    backend: Local | Dask,
    quiet: bool,
) -> Grid:
    """Run the points the checkpoint lacks, keep each shard in it, write the table and remove the checkpoint."""
    n = len(prepared.points)
    todo = [i for i in range(n) if prepared.errors[i] is None and i not in checkpoint.rows]
    tasks, index = [], []
    for rows in shards(len(todo), backend.shard_size(len(todo), most)) if todo else []:
        ids = todo[rows]
        index.append(ids)
        tasks.append(
            (
                (definition.model, definition.nozzle, definition.limits, definition.slider, definition.hinge),
                [prepared.edits[i] for i in ids],
                [prepared.laws[i] for i in ids],
                [prepared.estimators[i] for i in ids],
                prepared.x0[ids],
                definition.duration,
                noise,
                [prepared.seeds[i] for i in ids],
            )
        )
    report = Report(len(todo), n - len(todo), quiet=quiet)
    try:
        for k, summaries in backend.map(run_shard, tasks):
            checkpoint.keep(index[k], summaries)
            report.shard(len(index[k]))
    except KeyboardInterrupt:
        report.close()
        print(
            f"invpend: {len(checkpoint.rows)} of {n} points kept in {checkpoint.folder}; --resume finishes the sweep",
            file=sys.stderr,
        )
        raise
    report.close()
    table = [
        checkpoint.rows[i] if prepared.errors[i] is None else dict(FAILED, error=prepared.errors[i]) for i in range(n)
    ]
    if all(row["error"] is not None for row in table):  # refused here, where a variant MuJoCo cannot compile shows
        point = ", ".join(f"{k}={short(v)}" for k, v in prepared.points[0].items())
        raise InputError(f"every point of the sweep is invalid; the first: {table[0]['error']} (point {point})")
    grid = Grid(definition, prepared.points, table, prepared.laws, backend.name)
    write_table(grid, out)
    checkpoint.remove()
    return grid


class Report:
    """Progress over shards on stderr: points done, their rate and the time left (silent if ``quiet``)."""

    def __init__(self, todo: int, done_before: int, *, quiet: bool):
        self.todo, self.before, self.done, self.quiet = todo, done_before, 0, quiet
        self.start = time.monotonic()
        self.drawn = False

    def shard(self, points: int) -> None:
        self.done += points
        if self.quiet:
            return
        elapsed = time.monotonic() - self.start
        rate = self.done / elapsed if elapsed > 0 else math.inf
        left = (self.todo - self.done) / rate if rate > 0 else math.inf
        total = self.todo + self.before
        sys.stderr.write(
            f"\rsweep grid: {self.done + self.before}/{total} points, {rate:.3g} points/s, {left:.0f} s left   "
        )
        sys.stderr.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self.drawn = False


def write_table(grid: Grid, out: Path) -> None:
    """Write the grid's table to ``out`` as Parquet, whole or not at all, its metadata under ``invpend-mj``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table(grid.columns())
    table = table.replace_schema_metadata({"invpend-mj": json.dumps(files.to_jsonable(grid.metadata()))})
    files.write_atomic(out, lambda tmp: pq.write_table(table, tmp))
