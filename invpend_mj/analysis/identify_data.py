"""The record ``invpend identify`` fits: time, the measured outputs and the force on the cart, from this package's
MCAP log or from a CSV with a header (docs/identify.md).

An MCAP log gives its ``/measurement`` (``meas_x_m``, ``meas_theta_rad``: what a rig's sensors read) where the run
measured, else its ``/state``'s ``x_m`` and ``theta_rad``; the force is ``/control``'s ``u_applied_N`` (what the
actuator put on the cart, the law's command after its limits). A CSV has the columns ``t_s, x_m, theta_rad,
force_N`` in SI units (any order); a column of another name (another unit, another quantity) is refused naming it,
since a number in degrees or millimetres read as SI would be silently wrong.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from invpend_mj.errors import InputError

OUTPUTS = ("x_m", "theta_rad")
"""The outputs a record may hold, in this order: cart position, m; pendulum angle from upright, rad."""
CSV_COLUMNS = ("t_s", *OUTPUTS, "force_N")
"""The CSV's columns: time, s; the outputs; force on the cart along +x, N."""
LIMITS = {"t_s": 1e6, "x_m": 1e6, "theta_rad": math.pi, "force_N": 1e12}
"""Largest magnitude of each column, in its unit: the run's longest duration; a track no rig has; an angle from
upright (a half turn: an angle past it is a wound angle, or not radians); the table of inputs' largest force."""
MCAP_MAGIC = b"\x89MCAP0\r\n"
"""The first bytes of an MCAP file: a record is read as MCAP by its content, else as a CSV, whatever its name."""
MEASURED = {"x_m": "meas_x_m", "theta_rad": "meas_theta_rad"}
"""An output's field in an MCAP log's ``/measurement``."""


@dataclass(frozen=True)
class Record:
    """A record: ``t`` (n,) s, uniformly spaced by ``h``; ``outputs`` name -> (n,) array (names of OUTPUTS);
    ``force`` (n,) N, the force over [t_k, t_k + h); ``source`` what it was read from (messages); an MCAP log's
    ``model`` (as its run metadata names it) and ``joints`` (its /qpos's joint names; empty for a CSV)."""

    t: np.ndarray
    outputs: dict[str, np.ndarray]
    force: np.ndarray
    source: str
    model: str = ""
    joints: tuple[str, ...] = ()

    @property
    def h(self) -> float:
        return float(self.t[1] - self.t[0])


def read(path: str | Path) -> Record:
    """Read an MCAP log of ``invpend run --mcap`` (by its first bytes, MCAP_MAGIC) or else a CSV into a checked
    Record."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path}: a folder; expected an MCAP log of invpend run --mcap or a CSV")
    try:
        with open(path, "rb") as f:
            magic = f.read(len(MCAP_MAGIC))
    except OSError as exc:
        raise InputError(f"{path}: cannot read it: {exc.strerror}") from None
    return _checked(_read_mcap(path) if magic == MCAP_MAGIC else _read_csv(path))


def _read_mcap(path: Path) -> Record:
    from invpend_mj.io.mcapread import read_log

    log = read_log(path)
    state, control = log.topics.get("/state", {}), log.topics.get("/control", {})
    if "t_s" not in state or "u_applied_N" not in control:
        raise InputError(f"{path}: no /state t_s or /control u_applied_N; is it a log of invpend run --mcap?")
    if any(k.startswith("theta1") for k in state):
        raise InputError(f"{path}: a chain's record; identify fits a single pendulum on a cart")
    if "nozzle_angle_rad" in control:
        raise InputError(f"{path}: an aircraft's record; identify fits a cart driven by a force on it")
    pushes = log.topics.get("/disturbance", {})
    if any(np.any(v != 0) for v in pushes.values()):
        raise InputError(
            f"{path}: the run was pushed (/disturbance); the pushes are not in the force on the cart, "
            "so the fit would explain them by wrong parameters: record without --disturbance"
        )
    measured = log.topics.get("/measurement", {})
    if measured:
        _check_sensors(path, log.metadata.get("run", {}))
        outputs = {name: measured[field] for name, field in MEASURED.items() if field in measured}
    else:
        outputs = {name: state[name] for name in OUTPUTS}
    if not outputs:
        raise InputError(f"{path}: its /measurement holds neither x nor theta; identify fits those")
    joints = tuple(k.removeprefix("qpos_") for k in log.topics.get("/qpos", {}))
    model = str(log.metadata.get("run", {}).get("model", ""))
    return Record(state["t_s"], outputs, control["u_applied_N"], str(path), model, joints)


def _check_sensors(path: Path, run: dict[str, str]) -> None:
    """Refuse a log whose measurements are delayed or held over several rows: the fit takes each row's
    measurement as the outputs at that row's time, with noise of its own."""
    try:
        estimator, step = json.loads(run["estimator"]), float(run["timestep_s"])
        period, delay = float(estimator["period_s"]), float(estimator["measure_delay_s"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: its run metadata does not say how its measurements were taken") from None
    if delay > 0:
        raise InputError(f"{path}: its measurements are delayed by {delay:g} s; identify takes each at its row's time")
    if period > step * (1 + 1e-9):
        raise InputError(
            f"{path}: its measurements are held over the {period:g} s control period, several {step:g} s rows with "
            "the same noise, which would make the reported std too small; record with the control period one step"
        )


def _read_csv(path: Path) -> Record:
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(
            f"{path}: neither an MCAP log nor a CSV it can read ({getattr(exc, 'strerror', None) or exc}); "
            "expected an MCAP log of invpend run --mcap or a CSV with a header"
        ) from None
    if not rows:
        raise InputError(f"{path}: empty; expected a header {', '.join(CSV_COLUMNS)}")
    header = [c.strip() for c in rows[0]]
    for name in header:
        if name not in CSV_COLUMNS:
            raise InputError(
                f"{path}: column {name!r} is not one identify reads; expected the columns "
                f"{', '.join(CSV_COLUMNS)} in SI units (convert other units first)"
            )
        if header.count(name) > 1:
            raise InputError(f"{path}: column {name!r} is given twice")
    missing = [c for c in ("t_s", "force_N") if c not in header]
    if missing or not set(OUTPUTS) & set(header):
        raise InputError(
            f"{path}: no column {missing[0] if missing else 'x_m or theta_rad'}; expected {', '.join(CSV_COLUMNS)}"
        )
    body = [(k, row) for k, row in enumerate(rows[1:], start=2) if row]
    if not body:
        raise InputError(f"{path}: a header and no rows; expected at least 100 rows of values")
    for k, row in body:
        if len(row) != len(header):
            raise InputError(f"{path}: row {k} has {len(row)} values; the header has {len(header)} columns")
        for name, v in zip(header, row):
            try:
                float(v)
            except ValueError:
                raise InputError(f"{path}: row {k}, column {name}: {v!r} is not a number") from None
    values = np.array([[float(v) for v in row] for _, row in body], dtype=float)
    column = {name: values[:, i] for i, name in enumerate(header)}
    return Record(column["t_s"], {n: column[n] for n in OUTPUTS if n in column}, column["force_N"], str(path))


def _checked(record: Record) -> Record:
    """Return ``record`` if its numbers are finite and its time uniform and long enough to fit, else refuse it."""
    src, t = record.source, record.t
    for name, values in {"t_s": t, **record.outputs, "force_N": record.force}.items():
        if not np.all(np.isfinite(values)):
            raise InputError(f"{src}: {name} holds a value that is not finite")
        if np.max(np.abs(values)) > LIMITS[name]:
            raise InputError(
                f"{src}: {name} holds {values[np.argmax(np.abs(values))]:g}; expected |{name}| <= {LIMITS[name]:g}"
            )
    if t.size < 100:
        raise InputError(f"{src}: {t.size} samples; expected at least 100 to fit and validate")
    steps = np.diff(t)
    h = float(steps[0])
    if not h > 0 or not np.allclose(steps, h, rtol=1e-6, atol=1e-12):
        raise InputError(f"{src}: t_s is not uniformly spaced; expected one row per fixed step")
    if not math.isfinite(h):
        raise InputError(f"{src}: t_s step {h}: expected a finite step")
    return record
