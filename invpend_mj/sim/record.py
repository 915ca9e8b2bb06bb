"""The record of a run: its columns (name, unit, meaning), the MCAP topics that carry them, its version.

One row per physics step k, at t_k = k h: the state at t_k, the command in force over
[t_k, t_k+1), the force the actuator applied in that step, and for the nozzle its command,
rate-limited setpoint and angle at t_k. ``invpend_mj.sim.simulate`` fills it (through
:class:`Recorder`) and streams it, block by block, to its sinks, ``invpend_mj.io.mcaplog``
writes it and ``io.mcapread`` reads it, ``io.video`` draws it; ``docs/records.md`` is this table (a test
keeps the two in step). Units and signs: invpend_mj.conventions.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import mujoco
import numpy as np

from invpend_mj.conventions import STATES
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant
from invpend_mj.sim.signals import Block

SCHEMA = "invpend-mj/record/1"
"""Version of the record's columns and topics, in every log's ``run`` metadata."""


class Column(NamedTuple):
    """One column of the record."""

    name: str
    unit: str
    meaning: str
    topic: str


STATE = (
    Column("t_s", "s", "simulation time of the row, k h", "/state"),
    Column("x_m", "m", "cart (or carriage) position along the slide axis, qpos - ref", "/state"),
    Column("theta_rad", "rad", "pendulum angle from upright, positive toward +x", "/state"),
    Column("x_dot_mps", "m/s", "cart velocity", "/state"),
    Column("theta_dot_radps", "rad/s", "pendulum angular velocity", "/state"),
)
LINKS = (
    Column("theta<k>_rad", "rad", "a chain's link k angle relative to the link below (theta1 from upright)", "/state"),
    Column("theta<k>_dot_radps", "rad/s", "a chain's link k angular velocity relative to the link below", "/state"),
)
"""A chain's columns in place of theta_rad and theta_dot_radps (k = 1..N; invpend_mj.conventions)."""
REFERENCE = Column(
    "r_<unit>",
    "the law's",
    "reference r given to the law, held over each control period "
    "(r_m, r_N, r_rad or r_per_s2 by the law's reference unit)",
    "/reference",
)
CONTROL = (
    Column("u_cmd_N", "N", "the law's force command along +x", "/control"),
    Column(
        "u_applied_N", "N", "force the actuator applied on the cart in the step (MuJoCo's qfrc_actuator)", "/control"
    ),
    Column("saturated", "0/1", "1 where the command is outside the actuator's force range", "/control"),
    Column("rate_limited", "0/1", "1 where the nozzle's setpoint is held back by its rate limit", "/control"),
)
INTEGRAL = Column("xi", "r's unit x s", "integral of the reference error the law integrates (0 if none)", "/reference")
DISTURBANCE = (
    Column("disturbance_cart_N", "N", "push on the cart along +x", "/disturbance"),
    Column("disturbance_pendulum_N", "N", "push at the pendulum's centre of mass along +x", "/disturbance"),
)
NOZZLE = (
    Column("nozzle_cmd_rad", "rad", "nozzle setpoint commanded, asin(Z/T) clipped to the limit", "/control"),
    Column("nozzle_setpoint_rad", "rad", "rate-limited setpoint (the actuator's act)", "/control"),
    Column("nozzle_angle_rad", "rad", "nozzle angle phi, positive pushing toward +x", "/control"),
)
ESTIMATOR = (
    Column(
        "meas_<state>",
        "the state's",
        "a measured state as the estimator read it: the sensor's reading, delayed, "
        "with its noise, rounded to whole counts; held over each control period",
        "/measurement",
    ),
    Column("est_<state>", "the state's", "the estimate the law was fed, held over each control period", "/estimate"),
    Column("err_<state>", "the state's", "estimation error, the estimate less the true state", "/estimation_error"),
)
"""With an estimator (``--measure``, invpend_mj.sim.observer): <state> is a state's column (``meas_theta_rad``); meas_
for the measured states, est_ and err_ for every state."""
QPOS = Column(
    "qpos_<joint>",
    "m or rad",
    "MuJoCo's qpos of every joint (ref included), so that a log replays "
    "into the model exactly; qpos_<joint>_<i> for a joint of several entries",
    "/qpos",
)


def state_column(name: str) -> str:
    """Return the record column of a state (invpend_mj.conventions): its name and SI unit, ``x_m``, ``theta2_rad``."""
    if name.endswith("_dot"):
        return f"{name}_{'mps' if name == 'x_dot' else 'radps'}"
    return f"{name}_{'m' if name == 'x' else 'rad'}"


STATE_COLUMNS = tuple(state_column(s) for s in STATES)
"""The canonical states' columns, in STATES order."""
NOZZLE_COLUMNS = tuple(c.name for c in NOZZLE)
REFERENCE_SUFFIX = {"m": "m", "N": "N", "rad": "rad", "1/s^2": "per_s2"}
"""A law's reference unit -> the suffix of its record column ``r_<suffix>``."""
TABLE = (*STATE, *LINKS, REFERENCE, *CONTROL, INTEGRAL, *DISTURBANCE, *NOZZLE, *ESTIMATOR, QPOS)
"""Every column, in record order (the nozzle's only on the aircraft)."""


def reference_column(reference_unit: str) -> str:
    """Return the reference column's name for a law's reference unit."""
    return f"r_{REFERENCE_SUFFIX.get(reference_unit, 'unit')}"


def qpos_columns(model: mujoco.MjModel) -> tuple[str, ...]:
    """Return a column name per qpos entry: ``qpos_<joint>`` (``qpos_<joint>_<i>`` for multi-entry joints)."""
    out = []
    for j in range(model.njnt):
        name = model.joint(j).name or f"joint{j}"
        start = model.jnt_qposadr[j]
        stop = model.jnt_qposadr[j + 1] if j + 1 < model.njnt else model.nq
        out += [f"qpos_{name}"] if stop - start == 1 else [f"qpos_{name}_{i}" for i in range(stop - start)]
    return tuple(out)


def reference_index(columns: Sequence[str]) -> int:
    """Return the index of the reference column ``r_<unit>`` in a record's columns (after t_s and the states)."""
    return next(i for i, name in enumerate(columns) if name.startswith("r_"))


def estimator_columns(states: tuple[str, ...], measured: tuple[str, ...] | None) -> dict[str, tuple[str, ...]]:
    """Return the estimator's columns by topic (none without an estimator: ``measured`` None)."""
    if measured is None:
        return {}
    return {
        "/measurement": tuple(f"meas_{state_column(s)}" for s in measured),
        "/estimate": tuple(f"est_{state_column(s)}" for s in states),
        "/estimation_error": tuple(f"err_{state_column(s)}" for s in states),
    }


def columns(
    model: mujoco.MjModel,
    *,
    nozzle: bool,
    reference_unit: str,
    states: tuple[str, ...] = STATES,
    measured: tuple[str, ...] | None = None,
) -> tuple[str, ...]:
    """Return the record's column names, in order, for a model (with a nozzle or not), its states, a law's
    reference unit and the states an estimator measures (None: no estimator)."""
    middle = (
        reference_column(reference_unit),
        *(c.name for c in CONTROL),
        INTEGRAL.name,
        *(c.name for c in DISTURBANCE),
    )
    state = tuple(map(state_column, states))
    estimator = tuple(c for cols in estimator_columns(states, measured).values() for c in cols)
    return ("t_s", *state, *middle, *(NOZZLE_COLUMNS if nozzle else ()), *estimator, *qpos_columns(model))


def topics(
    model: mujoco.MjModel,
    *,
    nozzle: bool,
    reference_unit: str,
    pushed: bool,
    states: tuple[str, ...] = STATES,
    measured: tuple[str, ...] | None = None,
) -> dict[str, tuple[str, ...]]:
    """Return the MCAP topics of a run's log and the columns each carries (``/disturbance`` only if ``pushed``)."""
    out = {
        "/state": ("t_s", *map(state_column, states)),
        "/control": (*(c.name for c in CONTROL), *(NOZZLE_COLUMNS if nozzle else ())),
        "/reference": (reference_column(reference_unit), INTEGRAL.name),
    }
    if pushed:
        out["/disturbance"] = tuple(c.name for c in DISTURBANCE)
    out.update(estimator_columns(states, measured))
    out["/qpos"] = qpos_columns(model)
    return out


def check_memory(rows: int, ncols: int, duration: float) -> None:
    """Raise InputError if a record held in memory (rows x ncols float64) needs more than half this
    machine's memory: say so before the run rather than fail part-way (a streamed run holds one block)."""
    need = rows * ncols * 8
    try:
        have = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # not a POSIX system: nothing to compare with
        return
    if need > have / 2:
        raise InputError(
            f"--duration-s {duration:g}: the record of {rows:.3g} steps needs {need / 2**30:.3g} GiB, "
            f"more than half this machine's {have / 2**30:.3g} GiB; shorten the run, raise --dt-s, "
            f"or stream it to a log (--mcap) without keeping it"
        )


class Sink(Protocol):
    """What a run hands its record to, block by block, in order (an MCAP writer, a summary, the linear twin)."""

    def write(self, block: np.ndarray) -> None:
        """Take a (rows x columns) block of the record; a view of the run's buffer, valid only during the call."""


class Recorder:
    """Turns a run's raw rows (``simulate.run``'s loop) into the record: derived columns filled in numpy,
    blocks handed to the sinks at each flush. Holds the whole record if ``keep``, else one block at a time."""

    def __init__(self, plant: Plant, names, h: float, nc: int, capacity: int, sinks: Sequence[Sink], keep: bool):
        self.plant, self.names, self.h, self.nc = plant, names, h, nc
        self.sinks, self.keep = sinks, keep
        self.data = np.empty((capacity, len(names)))
        self.start = self.flushed = 0  # rows in the buffer: recorded, handed to the sinks
        self.rows = 0  # rows recorded in all
        self.inputs: Block | None = None
        self.k0 = 0
        self.measured = [c for c in names if c.startswith("meas_")]
        self.estimated = any(c.startswith("est_") for c in names)
        if self.estimated:
            self.meas_at = names.index(self.measured[0]) if self.measured else 0
            self.est_at = next(i for i, c in enumerate(names) if c.startswith("est_"))
            self.err_at = next(i for i, c in enumerate(names) if c.startswith("err_"))

    def begin(self, k0: int, inputs: Block) -> None:
        """Start the block of steps from ``k0`` (a control instant), given to the run as ``inputs``."""
        self.k0, self.inputs = k0, inputs

    def add(self, rows: list[tuple], act_after: float, seen: Sequence[tuple] = ()) -> None:
        """Record ``rows`` (the loop's raw rows of the current block, from row ``self.rows`` on); ``act_after``
        is the nozzle setpoint after the last of them; ``seen``: with an estimator, the measurement and the
        estimate at each control instant of the block. The sinks see them at the next :meth:`flush`."""
        if not rows or self.inputs is None:
            return
        raw = np.array(rows, dtype=float)
        k = np.arange(self.rows, self.rows + len(rows))
        out = self.data[self.start : self.start + len(rows)]
        col = {name: out[:, i] for i, name in enumerate(self.names)}
        col["t_s"][:] = k * self.h
        n = len(self.plant.state_names)
        out[:, 1 : n + 1] = raw[:, :n]
        col[self.names[n + 1]][:] = self.inputs.r[k // self.nc - self.k0 // self.nc]
        u = raw[:, n]
        col["u_cmd_N"][:], col["u_applied_N"][:], col["xi"][:] = u, raw[:, n + 1], raw[:, n + 2]
        lo, hi = self.plant.force_range
        col["saturated"][:] = (u < lo) | (u > hi)
        push = self.inputs.push
        for target in ("cart", "pendulum"):
            col[f"disturbance_{target}_N"][:] = push[target][k - self.k0] if push is not None else 0.0
        if self.plant.drive == "nozzle":
            cmd = self.plant.ctrl(u)
            col["nozzle_cmd_rad"][:], col["nozzle_setpoint_rad"][:] = cmd, raw[:, n + 3]
            col["nozzle_angle_rad"][:] = raw[:, n + 4]
            after = np.append(raw[1:, n + 3], act_after)  # the setpoint each step reached
            col["rate_limited"][:] = (np.abs(after - cmd) > 1e-12) & (self.plant.slewmax > 0)
        else:
            col["rate_limited"][:] = 0.0
        if self.estimated:  # held over each control period, as the reference
            held = np.array(seen, dtype=float)[k // self.nc - self.k0 // self.nc]
            m = len(self.measured)
            out[:, self.meas_at : self.meas_at + m] = held[:, :m]
            out[:, self.est_at : self.est_at + n] = held[:, m:]
            out[:, self.err_at : self.err_at + n] = held[:, m:] - raw[:, :n]
        nq = self.plant.model.nq
        out[:, len(self.names) - nq :] = raw[:, raw.shape[1] - nq :]
        self.start += len(rows)
        self.rows += len(rows)

    def flush(self) -> None:
        """Hand the rows recorded since the last flush to the sinks (then reuse the buffer unless ``keep``)."""
        if self.start > self.flushed:
            block = self.data[self.flushed : self.start]
            for sink in self.sinks:
                sink.write(block)
        self.flushed = self.start
        if not self.keep:
            self.start = self.flushed = 0

    def result(self) -> np.ndarray | None:
        """Return the whole record if kept, else None."""
        return self.data[: self.start] if self.keep else None


def from_log(log) -> dict[str, np.ndarray]:
    """Return every field of every topic of a read log (``mcapread.Log``) as one column dict (names are unique)."""
    return {name: values for fields in log.topics.values() for name, values in fields.items()}
