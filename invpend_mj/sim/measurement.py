"""What the rig measures: the measured states (``--measure x,theta``) and the model's sensors that read them, with
their noise, encoder counts and delay (``run --measure``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from invpend_mj.errors import InputError
from invpend_mj.inputs.checks import pairs, whole_steps


@dataclass(frozen=True)
class Sensors:
    """The measured states and how they are read: noise std, counts, delay (module docstring)."""

    measured: tuple[str, ...]
    noise: dict[str, float] = field(default_factory=dict)
    counts: dict[str, float] = field(default_factory=dict)
    delay: float = 0.0

    def quantum(self, name: str) -> float:
        """Return the width of one count of a measured state (SI units; 0: not quantised)."""
        n = self.counts.get(name)
        if n is None:
            return 0.0
        return 2 * math.pi / n if name.startswith("theta") and not name.endswith("_dot") else 1.0 / n


def parse_measure(text: str, states: tuple[str, ...]) -> tuple[str, ...]:
    """Parse ``--measure x,theta``: known states, each once, in the given order."""
    names = tuple(n.strip() for n in text.split(","))
    for n in names:
        if n not in states:
            raise InputError(f"--measure {text}: unknown state {n!r} (states: {', '.join(states)})")
    if len(set(names)) < len(names):
        raise InputError(f"--measure {text}: a state is named twice")
    return names


def sensors(
    measure: str, states: tuple[str, ...], *, noise: dict[str, float], counts: str | None, delay: float, h: float
) -> Sensors:
    """Return the sensors of ``--measure``, ``--noise`` (std per state), ``--counts`` and ``--measure-delay-s``."""
    measured = parse_measure(measure, states)
    for name in noise:
        if name not in measured:
            raise InputError(f"--noise: {name} is not measured (--measure {measure})")
    per = pairs("--counts", counts) if counts else {}  # each > 0 and in range (the table of inputs)
    for name in per:
        if name not in measured:
            raise InputError(f"--counts {counts}: {name} is not measured (--measure {measure})")
    return Sensors(measured, dict(noise), per, whole_steps("--measure-delay-s", delay, h) * h)


def find_sensors(plant, measured: tuple[str, ...]) -> tuple[str, ...]:
    """Return the name of the model's sensor of each measured state (a ``jointpos`` of the slide or a hinge for a
    position or angle, a ``jointvel`` for a rate), or raise InputError naming the one to add."""
    import mujoco

    mj = plant.model
    joints = {
        "x": plant.qpos_x,
        **{f"theta{k + 1}" if len(plant.hinges) > 1 else "theta": q for k, q in enumerate(plant.qpos_thetas)},
    }
    out = []
    for name in measured:
        base = name.removesuffix("_dot")
        kind = mujoco.mjtSensor.mjSENS_JOINTVEL if name.endswith("_dot") else mujoco.mjtSensor.mjSENS_JOINTPOS
        found = [
            i
            for i in range(mj.nsensor)
            if mj.sensor_type[i] == kind
            and mj.sensor_objtype[i] == mujoco.mjtObj.mjOBJ_JOINT
            and mj.jnt_qposadr[mj.sensor_objid[i]] == joints[base]
        ]
        if not found:
            joint = plant.slider if base == "x" else plant.hinges[list(joints).index(base) - 1]
            tag = "jointvel" if name.endswith("_dot") else "jointpos"
            raise InputError(
                f"--measure {name}: {plant.source} has no {tag} sensor on joint {joint}; add "
                f'<{tag} joint="{joint}"/> to its <sensor> section'
            )
        out.append(mj.sensor(found[0]).name or f"sensor #{found[0]}")
    return tuple(out)
