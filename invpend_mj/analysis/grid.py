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
compiles each model variant it meets once (``model_variant``: a user's MJCF must be at the same path there). Each
finished shard is kept in a checkpoint folder beside the output (``OUT.checkpoint``); an interrupted sweep
(Ctrl-C, SIGTERM) leaves it, ``--resume`` runs only the points it lacks and writes the same table, and the
folder goes once the table is written. A point whose model variant or design cannot be made is a row with its
reason in ``error`` (stop "invalid") and no figures.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import sys
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from invpend_mj import interrupts
from invpend_mj.analysis.backends import LOCAL, Dask, Local, shards
from invpend_mj.controllers import StateFeedback
from invpend_mj.design import options
from invpend_mj.design.laws import design_law, design_model
from invpend_mj.errors import InputError
from invpend_mj.inputs import checks, table
from invpend_mj.io import files
from invpend_mj.model import variants
from invpend_mj.model.plant import Plant, load_plant
from invpend_mj.sim import observer
from invpend_mj.sim.batch import SUMMARY, run_batch
from invpend_mj.sim.observer import Estimator

SCHEMA = "invpend-mj/grid/1"
"""The table's metadata schema (key ``invpend-mj`` of the Parquet file's metadata, JSON)."""
INITIAL = {"theta0_deg": ("theta", math.pi / 180), "theta_dot0_degps": ("theta_dot", math.pi / 180), "x0_m": ("x", 1.0)}
"""Initial-state names -> (state, SI per unit)."""
DESIGN = ("omega_z", "z", "omega_n", "xi", "r", "poles")
"""Design options a grid varies (each where ``options.TAKEN_BY`` says the controller takes it), and ``q_STATE``."""
SHARD_MOST = 256
"""Most points of a shard."""
VARIANTS_KEPT = 1024
"""Compiled model variants a process keeps (about 30 kB each)."""
FAILED = {"error": None, **dict.fromkeys(SUMMARY), "stop": "invalid"}
"""The row of a point that could not run (its ``error`` filled in)."""
SHARD_BYTES = 64 * 2**20
"""Most memory of a shard's theta samples (it keeps theta at every step of its runs: 256 x 20 s at 1 ms: 41 MB)."""


@dataclass(frozen=True)
class Axis:
    """One varied name and its values (floats; ``seed`` ints; ``poles`` text)."""

    name: str
    values: tuple


def parse_vary(text: str, valid: tuple[str, ...], plant: Plant) -> Axis:
    """Parse ``NAME=LO:HI:N`` (N evenly spaced values from LO to HI) or ``NAME=V1,V2,...`` (``poles``: pole sets
    separated by ``;``), each value in the range of the option of its name (the table of inputs, as ``run``
    checks it; an initial state inside ``plant``'s joints)."""
    name, eq, spec = text.partition("=")
    name = name.strip()
    if not eq or not spec:
        raise InputError(f"--vary {text!r}: expected NAME=LO:HI:N or NAME=V1,V2,...")
    if name == "seed" and name not in valid:
        raise InputError("--vary seed: a seed draws the measurement noise; give --noise STATE=STD,...")
    if name not in valid:
        raise InputError(f"--vary {name}: not a name this sweep varies; valid: {', '.join(valid)}")
    if name == "poles":
        sets = tuple(s.strip() for s in spec.split(";"))
        if any(not s for s in sets):
            raise InputError(
                f"--vary {text!r}: expected pole sets separated by ';', like poles=-1,-2,-3,-4;-2,-3,-4,-5"
            )
        for poles in sets:
            checks.check_value(table.OPTIONS["poles"], poles, name=f"--vary {name}")
        return Axis(name, sets)
    if spec.count(":") == 2:
        lo, hi, count = spec.split(":")
        try:
            a, b, n = float(lo), float(hi), int(count)
        except ValueError:
            raise InputError(f"--vary {text!r}: expected LO:HI:N with numbers LO, HI and a whole N") from None
        if not (math.isfinite(a) and math.isfinite(b)) or n < 1 or b < a or (n == 1 and b != a) or (n > 1 and b == a):
            raise InputError(f"--vary {text!r}: expected LO <= HI, finite, and N >= 1 values (N = 1 only for LO = HI)")
        values = tuple(float(v) for v in np.linspace(a, b, n))
    else:
        try:
            values = tuple(float(v) for v in spec.split(","))
        except ValueError:
            raise InputError(f"--vary {text!r}: expected numbers separated by commas") from None
        if not all(map(math.isfinite, values)) or len(set(values)) != len(values):
            raise InputError(f"--vary {text!r}: expected distinct finite numbers")
    if name == "seed":
        if any(v != int(v) for v in values):
            raise InputError(f"--vary {text!r}: seeds are whole numbers")
        values = tuple(int(v) for v in values)
    option = table.OPTIONS.get("q" if name.startswith("q_") else name)
    if option is not None:  # a model parameter's range is the model's (variants.check)
        as_number = replace(option, kind="number") if option.kind == "pairs" else option  # q_STATE: one weight
        for v in values:
            checks.check_value(as_number, v, name=f"--vary {name}")
    checks.check_initial(
        {name: values}, x_range=plant.x_range, fall_limit_deg=math.degrees(plant.fall_limit), flag=f"--vary {name}"
    )
    return Axis(name, values)


@dataclass(frozen=True)
class Definition:
    """What a grid sweep runs: the model and its switches, the law and its fixed design options, the initial
    state, run length and noise the points share, and the axes."""

    model: str
    controller: str
    given: dict = field(default_factory=dict)
    nozzle: str = "servo"
    limits: str = "position_rate"
    initial: dict = field(default_factory=dict)
    duration: float = 10.0
    noise: dict = field(default_factory=dict)
    seed: int = 0
    axes: tuple[Axis, ...] = ()
    estimator: dict = field(default_factory=dict)  # observer.from_options' keywords ({}: the law reads the state)
    slider: str | None = None  # the joints that pick the plant in the model (--slider, --hinge; None: the only one)
    hinge: str | None = None

    @property
    def pick(self) -> dict:
        return {"slider": self.slider, "hinge": self.hinge}

    def to_json(self) -> dict:
        return {
            "model": self.model,
            "controller": self.controller,
            "design_options": dict(self.given),
            "nozzle": self.nozzle,
            "limits": self.limits,
            "initial": dict(self.initial),
            "duration_s": self.duration,
            "noise_std": dict(self.noise),
            "seed": self.seed,
            "estimator": dict(self.estimator),
            "vary": {a.name: list(a.values) for a in self.axes},
            **{k: v for k, v in self.pick.items() if v is not None},
        }

    def points(self) -> list[dict]:
        """Every point, name -> value, in order (the last axis fastest)."""
        names = [a.name for a in self.axes]
        return [dict(zip(names, combo)) for combo in itertools.product(*(a.values for a in self.axes))]


def shard_most(duration: float, h: float) -> int:
    """Return the most points of a shard of runs of ``duration`` s at step ``h`` (SHARD_MOST, SHARD_BYTES)."""
    return max(1, min(SHARD_MOST, SHARD_BYTES // (8 * (round(duration / h) + 1))))


def valid_names(plant: Plant, definition: Definition) -> tuple[str, ...]:
    """Return the names a grid of ``definition`` may vary on ``plant``."""
    design = tuple(n for n in DESIGN if definition.controller in options.TAKEN_BY[n])
    if definition.controller in options.TAKEN_BY["q"]:
        design += tuple(f"q_{s}" for s in plant.state_names)
    seed = ("seed",) if definition.noise else ()
    model = variants.names(plant, nozzle=definition.nozzle, limits=definition.limits)
    return tuple(INITIAL) + model + design + seed


def check_fixed(axes: tuple[Axis, ...], given: Collection[str], q: str | None) -> None:
    """Refuse a varied name also given as a fixed option (``given``: the options given; ``q``: ``--q``'s weights):
    the varied values would silently replace the fixed one."""
    for axis in axes:
        if axis.name in given:
            raise InputError(f"--vary {axis.name} and {table.OPTIONS[axis.name].flag}: give one of them")
        weight = axis.name[2:]
        if axis.name.startswith("q_") and q and weight in checks.pairs("--q", q):
            raise InputError(f"--vary {axis.name} and --q {q}: give the weight of {weight} in one of them")


def _design(definition: Definition, point: dict) -> dict[str, object]:
    """Return the design options (as a user gives them) of a point: the fixed ones with the point's (a varied LQR
    weight joins ``--q``'s weights, :func:`check_fixed`; a weight named by neither keeps its default, as in
    ``run``: controllers.lqr)."""
    given = dict(definition.given)
    for name, value in point.items():
        if name in DESIGN:
            given[name] = value
    varied = {name[2:]: value for name, value in point.items() if name.startswith("q_")}
    if varied:
        q = checks.pairs("--q", str(given["q"])) if "q" in given else {}
        given["q"] = ",".join(f"{k}={v!r}" for k, v in (q | varied).items())
    return given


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
    made_laws: dict[tuple, StateFeedback | str] = {}
    made_estimators: dict[tuple, Estimator | str | None] = {}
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
        given = _design(definition, point)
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
                made_laws[key] = str(exc)
        law = made_laws[key]
        if key not in made_estimators:
            made_estimators[key] = _estimator(definition, nominal, law, given)
        est = made_estimators[key]
        for name, value in point.items():
            if name in INITIAL:
                x0[i, column[name]] = value * INITIAL[name][1]
        error = checked[edits] or next((e for e in (law, est) if isinstance(e, str)), None)
        all_edits.append(edits)
        laws.append(law if isinstance(law, StateFeedback) and error is None else None)
        estimators.append(est if isinstance(est, Estimator) and error is None else None)
        errors.append(error)
        seeds.append(int(point.get("seed", definition.seed)))
    return Prepared(points, all_edits, laws, estimators, x0, seeds, errors, nominal)


def _estimator(definition: Definition, nominal: Plant, law: StateFeedback | str, given: dict) -> Estimator | str | None:
    """Return the estimator that feeds ``law`` (designed on the law's own model, at the model's step: a grid's law
    runs every step), None if the definition has none, or why it cannot be made."""
    if not definition.estimator or isinstance(law, str):
        return None
    try:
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
    except InputError as exc:
        return str(exc)


@functools.lru_cache(maxsize=VARIANTS_KEPT)
def model_variant(
    model: str, nozzle: str, limits: str, slider: str | None, hinge: str | None, edits: tuple
) -> Plant | str:
    """Return ``model`` with the switches, its plant picked by ``slider`` and ``hinge``, and ``edits`` ((name,
    value), ...) compiled (``variants.variant``), or why it cannot be: each variant compiled once in each process
    that runs it (a worker, or this one)."""
    if edits:
        nominal = model_variant(model, nozzle, limits, slider, hinge, ())
    else:
        nominal = load_plant(model, nozzle=nozzle, limits=limits, slider=slider, hinge=hinge)
    if not edits:
        return nominal
    assert isinstance(nominal, Plant)
    try:
        return variants.variant(model, nominal, dict(edits), nozzle=nozzle, limits=limits)
    except InputError as exc:
        return str(exc)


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
    with its edits (:func:`model_variant`), its law and its estimator: the summary, ``error`` None; or, where the
    variant does not compile, the reason and no figures. The runs that share an estimator (or have none) run as
    one batch. The unit of work of a backend."""
    plants = [model_variant(*model, e) for e in edits]
    rows: list[dict] = [dict(FAILED, error=p) if isinstance(p, str) else {} for p in plants]
    groups: dict[int, list[int]] = {}
    for i, p in enumerate(plants):
        if isinstance(p, Plant):
            groups.setdefault(id(estimators[i]), []).append(i)
    for ok in groups.values():
        runs = [plants[i] for i in ok]
        one_plant = runs if len({id(p) for p in runs}) > 1 else runs[0]
        chosen = [laws[i] for i in ok]
        one_law = chosen if len({id(lw) for lw in chosen}) > 1 else chosen[0]
        result = run_batch(
            one_plant,  # type: ignore[arg-type]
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


class Checkpoint:
    """The finished shards of a sweep, kept beside its output (``OUT.checkpoint``): the definition and one JSON
    file per shard (floats exactly, nan as NaN), each written whole (files.write_atomic)."""

    def __init__(self, out: Path, definition: dict, *, resume: bool, points: int):
        self.folder = checkpoint_folder(out)
        self.definition = definition
        self.rows: dict[int, dict] = {}
        self.created = False
        exists = self.folder.exists() or self.folder.is_symlink()
        if exists and (self.folder.is_symlink() or not self.folder.is_dir()):
            raise InputError(f"--out {out}: {self.folder}, where its checkpoint goes, is not one; move it away")
        if exists and not resume:
            raise InputError(f"{self.folder}: an interrupted sweep's checkpoint; --resume finishes it (or remove it)")
        if resume and not exists:
            raise InputError(f"--resume: no checkpoint {self.folder} to resume")
        if resume:
            kept = _read_json(self.folder / "definition.json", self.folder)
            if kept != definition:
                raise InputError(f"--resume: {self.folder} holds another sweep ({_difference(kept, definition)})")
            stranger = next((p for p in sorted(self.folder.iterdir()) if not _ours(p)), None)
            if stranger is not None:
                raise InputError(f"--resume: {stranger} is not the sweep's; move it out of {self.folder}")
            for path in sorted(self.folder.glob("shard-*.json")):
                shard = _read_json(path, self.folder)
                ids, rows = shard.get("points"), shard.get("rows")
                if not (
                    isinstance(ids, list)
                    and isinstance(rows, list)
                    and len(ids) == len(rows)
                    and all(isinstance(i, int) and 0 <= i < points for i in ids)
                    and all(isinstance(r, dict) for r in rows)
                ):
                    raise InputError(f"--resume: {path} is not a shard of this sweep's {points} points; {_DAMAGED}")
                self.rows.update(zip(ids, rows))
        else:
            self.folder.mkdir()
            self.created = True
            files.write_json(self.folder / "definition.json", definition)

    def keep(self, points: list[int], rows: list[dict]) -> None:
        with interrupts.deferred():
            text = json.dumps({"points": points, "rows": rows})  # NaN kept as NaN: the rows read back are the same
            files.write_atomic(self.folder / f"shard-{points[0]:09d}.json", lambda tmp: _write_text(tmp, text))
            self.rows.update(zip(points, rows))

    def remove(self) -> None:
        """Remove the checkpoint's files (this sweep's own) and its folder."""
        for path in self.folder.glob("shard-*.json"):
            path.unlink()
        (self.folder / "definition.json").unlink()
        self.folder.rmdir()


def checkpoint_folder(out: Path) -> Path:
    """Return where the checkpoint of a sweep writing ``out`` goes (``OUT.checkpoint``)."""
    return out.with_name(out.name + ".checkpoint")


def check_clear(out: Path, outputs: dict[str, str | None]) -> None:
    """Refuse an output (flag -> path) at or inside the checkpoint of ``out``, links followed."""
    folder = files.real_target(checkpoint_folder(out))
    for flag, path in outputs.items():
        if path and folder in (real := files.real_target(path), *real.parents):
            raise InputError(f"{flag} {path}: is where --out {out} keeps its checkpoint; give another file")


def _ours(path: Path) -> bool:
    """Whether a checkpoint's entry is one it writes: its definition or a shard, a regular file."""
    name = path.name
    shard = name.startswith("shard-") and name.endswith(".json") and name[6:-5].isdigit()
    return (name == "definition.json" or shard) and path.is_file() and not path.is_symlink()


_DAMAGED = "remove the checkpoint folder to run the sweep again from the start (without --resume)"


def _read_json(path: Path, folder: Path) -> dict:
    """Return a checkpoint file's JSON object, or refuse a file that is missing, truncated or not an object."""
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"--resume: {path} cannot be read ({' '.join(str(exc).split())}); {_DAMAGED}") from None
    if not isinstance(value, dict):
        raise InputError(f"--resume: {path} is not a JSON object; {_DAMAGED}")
    return value


def _write_text(path: Path, text: str) -> None:
    path.write_text(text)


def _difference(kept: dict, now: dict) -> str:
    """Name the first entry where two definitions differ (inside ``vary``: the varied name)."""
    key = next(k for k in sorted(set(kept) | set(now)) if kept.get(k) != now.get(k))
    there, here = kept.get(key), now.get(key)
    if isinstance(there, dict) and isinstance(here, dict):
        return f"{key} {_difference(there, here)}"
    return f"{key}: {_short(there)} there, {_short(here)} now"


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:57]}..."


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
        point = ", ".join(f"{k}={_short(v)}" for k, v in prepared.points[0].items())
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
