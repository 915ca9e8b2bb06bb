"""What a ``sweep grid`` varies: its axes (``--vary NAME=FROM:TO:COUNT``), the definition of the sweep (the model, the
law and its fixed design options, the initial state), which names a point may vary, and each point's design options.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection
from dataclasses import dataclass, field, replace

import numpy as np

from invpend_mj.design import options
from invpend_mj.errors import InputError
from invpend_mj.inputs import checks, table
from invpend_mj.model import variants
from invpend_mj.model.plant import Plant

INITIAL = {"theta0_deg": ("theta", math.pi / 180), "theta_dot0_degps": ("theta_dot", math.pi / 180), "x0_m": ("x", 1.0)}
"""Initial-state names -> (state, SI per unit)."""

DESIGN = ("omega_z", "z", "omega_n", "xi", "r", "poles")
"""Design options a grid varies (each where ``options.TAKEN_BY`` says the controller takes it), and ``q_STATE``."""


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


def point_design(definition: Definition, point: dict) -> dict[str, object]:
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
