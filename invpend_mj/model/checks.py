"""The checks a cart and its links pass before their analytic model is taken (``extract.find_chain`` runs each once):
what the analytic model lacks is refused by name, in one line naming the file (docs/reliability.md). The upright
equilibrium's, the contacts' and the operating point's checks: invpend_mj.model.upright; the actuators':
invpend_mj.model.actuators.
"""

from __future__ import annotations

import mujoco
import numpy as np

from invpend_mj.errors import ModelError
from invpend_mj.model.chain import axis_of, load, off_axis, subtree
from invpend_mj.model.names import JOINT, quoted
from invpend_mj.model.upright import arm

TOL = 1e-9
"""Largest dot product of two axes that counts as perpendicular, and distance of a centre of mass from an axis
that counts as on it (m)."""
MAX_REF = 1e3
"""Largest |ref| of the slide or hinge, m or rad: qpos = ref + state then keeps its last 1e-13 (rounding
at 1e3 is 2e-13, below 1e-7 of the 1e-6 finite-difference step of invpend_mj.linear.linearize)."""


def check_gravity(model: mujoco.MjModel, source: str) -> np.ndarray:
    """Return the unit vector up (against gravity); refuse zero gravity (nothing then stands a pendulum up)."""
    gravity = model.opt.gravity
    if np.linalg.norm(gravity) == 0:
        raise ModelError(f"{source}: gravity is zero; an inverted pendulum needs <option gravity=...>")
    return -gravity / np.linalg.norm(gravity)


def check_rail(model: mujoco.MjModel, data: mujoco.MjData, js: int, hinges: list[int], up, source: str) -> None:
    """Refuse a single pendulum's slide that is not level (its parameters have no gravity along the rail; a chain's
    may lean: ``Chain.g_along``, its holding force)."""
    a_s = axis_of(data, js)
    if len(hinges) == 1 and abs(a_s @ up) > TOL:
        raise ModelError(
            f"{source}: slide {quoted(model, JOINT, js)} axis {np.round(a_s, 6).tolist()} is not "
            f"horizontal (gravity along {np.round(-up, 6).tolist()})"
        )


def check_axes(model: mujoco.MjModel, data: mujoco.MjData, js: int, hinges: list[int], up, source: str) -> None:
    """Refuse a hinge whose axis is not perpendicular to the slide and to gravity (the links swing in the vertical
    plane of the track)."""
    a_s = axis_of(data, js)
    for k, j in enumerate(hinges):
        a_h = axis_of(data, j)
        if abs(a_h @ a_s) > TOL or abs(a_h @ up) > TOL:
            which = "" if len(hinges) == 1 else f"of link {k + 1} "
            raise ModelError(
                f"{source}: hinge {quoted(model, JOINT, j)} {which}axis {np.round(a_h, 6).tolist()} is not "
                f"perpendicular to the slide axis {np.round(a_s, 6).tolist()} and to gravity: the pendulum must "
                f"swing in the vertical plane of the track"
            )


def check_moving_joints(model: mujoco.MjModel, data: mujoco.MjData, js: int, hinges: list[int], source: str) -> None:
    """Refuse a joint, besides the slide and the links' hinges, between the world and the top link, inside the links,
    or moving a load on the cart beside them: only a hinge whose load turns about its own centre of mass (doc 000's
    nozzle), which does not couple with the cart's motion, may ride on the cart."""
    path, b = [], int(model.jnt_bodyid[hinges[-1]])
    while b != 0:
        path.append(b)
        b = model.body_parentid[b]
    links = subtree(model, int(model.jnt_bodyid[hinges[0]]))
    below = subtree(model, int(model.jnt_bodyid[js]))
    s_name, h_names = quoted(model, JOINT, js), " and ".join(quoted(model, JOINT, h) for h in hinges)
    for j in range(model.njnt):
        if j == js or j in hinges:
            continue
        body, kind = int(model.jnt_bodyid[j]), int(model.jnt_type[j])
        coupled = not (kind == mujoco.mjtJoint.mjJNT_HINGE and arm(model, data, j)[1] <= TOL)
        if len(hinges) > 1 and body in below and kind != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"{source}: {_not_a_link(model, j, js)}")
        if body in links or body in path or (body in below and coupled):
            where = (
                "inside the pendulum"
                if body in links
                else "between the world and the pendulum"
                if body in path
                else "moves a load on the cart beside the pendulum"
            )
            raise ModelError(
                f"{source}: {quoted(model, JOINT, j)} {where}: only the slide {s_name} and the "
                f"{'hinge' if len(hinges) == 1 else 'hinges'} {h_names} may move the pendulum"
            )


def check_straight(model: mujoco.MjModel, data: mujoco.MjData, hinges: list[int], up, source: str) -> None:
    """Refuse a chain whose links do not stand straight upright at qpos0: each link's centre of mass and the next
    hinge on the vertical through its hinge, above it."""
    for k, j in enumerate(hinges):
        tip = data.xanchor[hinges[k + 1]] if k + 1 < len(hinges) else data.xanchor[j]
        for what, point in (("centre of mass", load(model, data, hinges, k)[2]), ("next hinge", tip)):
            r = off_axis(data, j, point)
            if np.linalg.norm(r - (r @ up) * up) > 1e-6 * max(1.0, float(np.linalg.norm(r))) or r @ up < -TOL:
                raise ModelError(
                    f"{source}: link {k + 1} ({quoted(model, JOINT, j)}): its {what} is not straight above its "
                    f"hinge at qpos0; a chain's links must stand straight upright there"
                )


def check_gravcomp(model: mujoco.MjModel, carried: list[int], source: str) -> None:
    """Refuse gravity compensation on a body the cart carries (the analytic model has none)."""
    if np.any(model.body_gravcomp[carried] != 0):
        raise ModelError(f"{source}: gravcomp is set on a body of the cart-pendulum; remove it")


def check_joint(model: mujoco.MjModel, j: int, q0: float, source: str) -> None:
    """Refuse what the analytic model of a joint does not have: a spring, dry friction, a range off its
    equilibrium ``q0`` (the slide's qpos0, the hinge's upright angle)."""
    name, dof = quoted(model, JOINT, j), model.jnt_dofadr[j]
    if model.jnt_stiffness[j] != 0:
        raise ModelError(
            f"{source}: {name} has stiffness {model.jnt_stiffness[j]:g}; springs (and their "
            f"springref) are not part of the cart-pendulum model"
        )
    if model.dof_frictionloss[dof] != 0:
        raise ModelError(
            f"{source}: {name} has frictionloss {model.dof_frictionloss[dof]:g}; only viscous damping is modelled"
        )
    if not abs(q0) <= MAX_REF:
        raise ModelError(
            f"{source}: {name} has ref (qpos0) {q0:g}; expected |ref| <= {MAX_REF:g}: further out, "
            f"rounding of qpos = ref + state spoils the 1e-6 finite differences of the linearisation"
        )
    lo, hi = model.jnt_range[j]
    if model.jnt_limited[j] and not lo < q0 < hi:
        raise ModelError(
            f"{source}: {name} range [{lo:g}, {hi:g}] does not hold its upright equilibrium at qpos {q0:.6g}: "
            f"the equilibrium must lie inside the joint's range"
        )


def _not_a_link(model: mujoco.MjModel, j: int, js: int) -> str:
    """Say why joint ``j`` under the cart, which is no hinge, is not a link's, and what a chain expects."""
    name = quoted(model, JOINT, j)
    if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
        return f"{name} is a second slide: a chain on a cart has one slide, {quoted(model, JOINT, js)}"
    kind = "a ball joint" if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL else "a free joint"
    return f'{name} is {kind}: a chain\'s links turn on hinges (type="hinge")'
