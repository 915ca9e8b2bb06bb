"""The upright equilibrium of a cart-pendulum: where the hinge stands when gravity's torque on the pendulum
vanishes with its centre of mass above the hinge, wherever qpos0 puts the pole (Gymnasium's tilts it a
little, a swing-up task's hangs it down), that nothing touches the cart-pendulum there, and that the
operating point runs start from (the keyframe ``hover``, else qpos0 at zero control) is that equilibrium
at rest.

``extract.find_chain`` calls them; runs start, and linearisations are taken, at the
angle found (``Chain.theta_refs``), and every command says how far it is from qpos0 (:func:`equilibrium_line`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from invpend_mj.errors import ModelError
from invpend_mj.model.names import JOINT, quoted


def equilibrium_line(offset_deg: float | list[float]) -> str:
    """Return the line that says where the upright equilibrium is (validate, design, run and sweep print it):
    the hinge's offset from qpos0, or each hinge's for a chain, deg."""
    if isinstance(offset_deg, list):
        shown = ", ".join(f"{v:+.6g}" for v in offset_deg)
        return f"upright equilibrium: hinges at {shown} deg from qpos0 (equilibrium_offset_deg)"
    return f"upright equilibrium: hinge at {offset_deg:+.6g} deg from qpos0 (equilibrium_offset_deg)"


def check_contacts(
    model: mujoco.MjModel, hinges: list[int], theta_eq: list[float], bodies: list[int], source: str
) -> None:
    """Refuse a contact on the cart-pendulum at its upright equilibrium (the ``hinges`` at ``theta_eq``): the analytic
    model has none (a cart resting on a floor would feel its friction)."""
    data = mujoco.MjData(model)
    for j, q in zip(hinges, theta_eq):
        data.qpos[model.jnt_qposadr[j]] = q
    mujoco.mj_forward(model, data)
    for c in data.contact[: data.ncon]:
        if model.geom_bodyid[c.geom1] in bodies or model.geom_bodyid[c.geom2] in bodies:
            a, b = (quoted(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in (c.geom1, c.geom2))
            raise ModelError(
                f"{source}: {a} touches {b} at the upright equilibrium; the cart-pendulum model "
                f'has no contacts: set contype and conaffinity to 0 on one of them, or <flag contact="disable"/>'
            )


KEY = "hover"
"""The keyframe that is the operating point (the aircraft's thrust = weight); no other keyframe is read."""
REST = 1e-5
"""Largest |qacc| of the cart-pendulum's joints at the operating point, in units of g: the bundled models give 0,
Gymnasium's double pendulum 1.0e-6 (its gravity has 1e-5 m/s^2 along the rail); a keyframe's 1 N on a 1 kg cart
is 0.1."""


def check_at_rest(model: mujoco.MjModel, slide: int, hinges: list[int], theta_eq: list[float], source: str) -> None:
    """Refuse an operating point that is not the upright equilibrium at rest: the keyframe ``hover`` (its qpos, qvel,
    act and ctrl; runs start from it) with its slide off qpos0 (x = 0), any velocity, or a control that moves the
    cart-pendulum (qacc of the slide or a hinge, the hinges upright at ``theta_eq``, above ``REST`` g)."""
    key = next((i for i in range(model.nkey) if model.key(i).name == KEY), None)
    data = mujoco.MjData(model)
    where = "qpos0 at zero control"
    if key is not None:
        mujoco.mj_resetDataKeyframe(model, data, key)
        where = f"keyframe '{KEY}'"
        x, x0 = data.qpos[model.jnt_qposadr[slide]], model.qpos0[model.jnt_qposadr[slide]]
        if x != x0:
            raise ModelError(
                f"{source}: {where} puts the slide {quoted(model, JOINT, slide)} at qpos {x:g}, not at its qpos0 "
                f"{x0:g} (x = 0), where every run starts and the analytic model is taken: expected {x0:g}"
            )
        if np.any(data.qvel != 0):
            raise ModelError(
                f"{source}: {where} has qvel {np.round(data.qvel, 6).tolist()}: the operating point every run "
                f"starts from must be at rest (expected zeros)"
            )
    for j, q in zip(hinges, theta_eq):
        data.qpos[model.jnt_qposadr[j]] = q
    mujoco.mj_forward(model, data)
    joints = [slide, *hinges]
    qacc = data.qacc[[model.jnt_dofadr[j] for j in joints]]
    if np.any(~(np.abs(qacc) <= REST * np.linalg.norm(model.opt.gravity))):
        names = ", ".join(quoted(model, JOINT, j) for j in joints)
        raise ModelError(
            f"{source}: the cart-pendulum is not at rest at its operating point ({where}, the pendulum upright): "
            f"qacc {np.round(qacc, 6).tolist()} on {names} (its control or forces there); the analytic model is "
            f"taken about an equilibrium: expected 0"
        )


def upright(model: mujoco.MjModel, jh: int, direction: np.ndarray, up: np.ndarray, axis, source: str) -> float:
    """Return the hinge's qpos at the upright equilibrium: qpos0's if the pendulum stands there, else the
    root of gravity's torque on the hinge (MuJoCo's bias force at zero velocity) that Newton's method
    reaches from the angle turning the hinge-to-centre-of-mass ``direction`` onto ``up``."""
    adr, dof = model.jnt_qposadr[jh], model.jnt_dofadr[jh]
    guess = float(np.arctan2(axis @ np.cross(direction, up), direction @ up))
    if abs(guess) <= 1e-12:  # upright at qpos0, to rounding: keep qpos0's number exactly
        return float(model.qpos0[adr])
    data = mujoco.MjData(model)

    def torque(q: float) -> float:
        data.qpos[:] = model.qpos0
        data.qpos[adr] = q
        data.qvel[:] = 0
        mujoco.mj_forward(model, data)
        return float(data.qfrc_bias[dof])

    q = float(model.qpos0[adr]) + guess
    for _ in range(20):
        slope = (torque(q + 1e-6) - torque(q - 1e-6)) / 2e-6
        step = torque(q) / slope if slope else 0.0
        q -= step
        if abs(step) < 1e-15:
            break
    data.qpos[adr] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    r = arm(model, data, jh)[0]
    if not r @ up > 0.999 * np.linalg.norm(r):
        raise ModelError(f"{source}: no upright equilibrium of hinge {quoted(model, JOINT, jh)} found")
    return q


def arm(model: mujoco.MjModel, data: mujoco.MjData, hinge: int) -> tuple[np.ndarray, float]:
    """Return the hinge-to-COM vector perpendicular to the axis, and its length, m."""
    a = data.xaxis[hinge] / np.linalg.norm(data.xaxis[hinge])
    r = data.subtree_com[model.jnt_bodyid[hinge]] - data.xanchor[hinge]
    r_perp = r - (r @ a) * a
    return r_perp, float(np.linalg.norm(r_perp))


def equilibrium_key(model: mujoco.MjModel) -> str | None:
    """Return "hover" if the model has that keyframe (the aircraft's thrust = weight), else None."""
    return "hover" if any(model.key(i).name == "hover" for i in range(model.nkey)) else None
