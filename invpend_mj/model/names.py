"""How an MJCF element is named in messages and records: its name, or "joint #1" when it has none."""

from __future__ import annotations

import mujoco

_KIND = {mujoco.mjtObj.mjOBJ_JOINT: "joint", mujoco.mjtObj.mjOBJ_ACTUATOR: "actuator", mujoco.mjtObj.mjOBJ_GEOM: "geom"}
JOINT, ACTUATOR = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR


def label(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    """Return an element's name, or "joint #i" / "actuator #i" for an unnamed one."""
    return mujoco.mj_id2name(model, obj, i) or f"{_KIND[obj]} #{i}"


def quoted(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    """Return "joint 'hinge'" for a named element, "joint #1" for an unnamed one (for messages)."""
    name = mujoco.mj_id2name(model, obj, i)
    return f"{_KIND[obj]} '{name}'" if name else f"{_KIND[obj]} #{i}"
