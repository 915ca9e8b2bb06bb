"""Find the cart-pendulum in any MJCF model and extract its parameters (M, m, l, I, b, c, g).

Works for any names (or none: an unnamed element is "joint #1", "actuator #0" in messages),
compiler angle units, hinge axis direction, joint ``ref``, pole geometry (point mass, capsule,
several geoms or bodies), damping and armature: everything is read from the compiled model
at qpos0 through MuJoCo's own kinematics (``mj_kinematics``, ``mj_comPos``). Units, signs:
invpend_mj.conventions.

What changes the answer is honoured or refused by name (docs/reliability.md; the actuators'
part is invpend_mj.model.actuators):

* the upright equilibrium is found wherever qpos0 puts the pole (invpend_mj.model.upright): x = qpos - ref
  (the slide's qpos0), theta = sign (qpos - the equilibrium's hinge qpos), which is the hinge's ``ref``
  when qpos0 is upright; ``springref`` acts only through a stiffness, which is refused;
* a contact on the cart-pendulum at the equilibrium (a cart resting on a floor): refused, naming the
  geoms (the analytic model has no contacts; dm_control's and Gymnasium's files have none);
* joint ``stiffness`` and ``frictionloss``: refused (the analytic model has neither); a joint
  ``range`` of the slide or hinge that does not contain the equilibrium: refused;
* actuators whose force reaches the slide or the hinge: only force actuators (``motor``, or
  ``general`` with a fixed gain, no bias, no dynamics) are modelled; ``position``, ``velocity``,
  ``intvelocity``, ``damper``, biased or filtered ``general``, ``pid``, ``muscle`` and plugin actuators are
  refused, naming the actuator and its kind;
* the operating point (the keyframe ``hover``, else qpos0 at zero control) must be the upright equilibrium at
  rest (invpend_mj.model.upright.check_at_rest): a keyframe off x = 0, with a velocity or with a control that moves the
  cart-pendulum is refused;
* the force on the cart is limited by the tightest of the actuator's ctrlrange (times gain and
  gear), its forcerange (times gear) and the slide joint's actuatorfrcrange.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from invpend_mj.errors import ChainError, ModelError
from invpend_mj.model.actuators import slide_actuator
from invpend_mj.model.names import ACTUATOR, JOINT, label, quoted
from invpend_mj.model.upright import arm, check_at_rest, check_contacts, upright
from invpend_mj.params import PlantParams

_TOL = 1e-9
MAX_REF = 1e3
"""Largest |ref| of the slide or hinge, m or rad: qpos = ref + state then keeps its last 1e-13 (rounding
at 1e3 is 2e-13, below 1e-7 of the 1e-6 finite-difference step of invpend_mj.linear.linearize)."""


@dataclass(frozen=True)
class CartPole:
    """A cart-pendulum found in an MJCF model.

    Attributes
    ----------
    source : str
        The model's name or file, for messages.
    slider, hinge : str
        Labels of the slide joint (its axis defines +x) and the pendulum's hinge: the joint's
        name, or "joint #i" for an unnamed one.
    slider_id, hinge_id : int
        Their joint ids.
    theta_sign : float
        +1 or -1: theta = theta_sign * (qpos[hinge] - ref) (hinge axis +y or -y for a +x slide).
    x_ref, theta_ref : float
        The slide's qpos0 (its ``ref``), m, and the hinge's qpos at the upright equilibrium, rad.
    equilibrium_offset : float
        theta_ref less the hinge's qpos0, rad: 0 when qpos0 is upright, pi for a pole that hangs there.
    params : PlantParams
        Extracted parameters; slide armature counts in M, hinge armature in I.
    actuator : str or None
        Label of the force actuator driving the slide joint, if there is exactly one.
    actuator_id : int or None
        Its id.
    force_per_ctrl : float or None
        Force on the cart per unit of that actuator's ctrl, N (gain times gear).
    force_range : tuple of float or None
        (min, max) force that can reach the cart, N: the tightest of the ctrlrange (times gain
        and gear), the forcerange (times gear) and the slide's actuatorfrcrange; None if unlimited.
    """

    source: str
    slider: str
    hinge: str
    slider_id: int
    hinge_id: int
    theta_sign: float
    x_ref: float
    theta_ref: float
    equilibrium_offset: float
    params: PlantParams
    actuator: str | None
    actuator_id: int | None
    force_per_ctrl: float | None
    force_range: tuple[float, float] | None


def subtree(model: mujoco.MjModel, body: int) -> list[int]:
    """Return the ids of ``body`` and all its descendants."""
    out = [body]
    for b in range(body + 1, model.nbody):
        if model.body_parentid[b] in out:
            out.append(b)
    return out


_TYPES = {"slide": mujoco.mjtJoint.mjJNT_SLIDE, "hinge": mujoco.mjtJoint.mjJNT_HINGE}


def _pick(model, kind: str, ids: list[int], requested: str | None, flag: str, source: str, where: str = "") -> int:
    """Return the joint of ``ids`` named ``requested`` (a name, or "#i" / "joint #i"), or the only one (``where``:
    what puts a joint of ``kind`` among ``ids``, such as "under the slide joint 'slider'")."""
    names = [label(model, JOINT, j) for j in ids]
    all_joints = ", ".join(label(model, JOINT, j) for j in range(model.njnt)) or "none"
    if requested is not None:
        for j, n in zip(ids, names):
            if requested in (n, f"#{j}", f"joint #{j}"):
                return j
        named = [j for j in range(model.njnt) if requested in (label(model, JOINT, j), f"#{j}", f"joint #{j}")]
        if where and named and model.jnt_type[named[0]] == _TYPES[kind]:
            raise ModelError(
                f"{source}: {flag} {requested}: {quoted(model, JOINT, named[0])} is a {kind} joint but not {where} "
                f"({kind} joints {where}: {', '.join(names) or 'none'}); pass --slider NAME for the slide it is under"
            )
        raise ModelError(
            f"{source}: {flag} {requested}: no {kind} joint of that name "
            f"({kind} joints: {', '.join(names) or 'none'}; all joints: {all_joints})"
        )
    if not ids:
        raise ModelError(
            f"{source}: no {kind} joint found (joints: {all_joints}); "
            f"a cart-pendulum needs one slide joint and one hinge under it"
        )
    if len(ids) > 1:
        raise ModelError(
            f"{source}: {len(ids)} candidate {kind} joints ({', '.join(names)}); pass {flag} NAME to choose one"
        )
    return ids[0]


def find_cartpole(
    model: mujoco.MjModel, source: str, *, slider: str | None = None, hinge: str | None = None
) -> CartPole:
    """Find the slide and hinge joints of a cart-pendulum and extract its parameters.

    Parameters
    ----------
    model
        Compiled model; its pendulum may stand at any angle at qpos0 (the upright equilibrium is found).
    source
        Name or file of the model, used in error messages.
    slider, hinge
        Joint names; when omitted, the model's only slide joint, and the only hinge under
        it whose subtree's centre of mass lies off the hinge axis (a pendulum, not a nozzle);
        a cart with several such hinges (a chain, or pendulums side by side) is refused.

    Raises
    ------
    ModelError
        Naming the file and what is missing or unsupported.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)

    slides = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
    js = _pick(model, "slide", slides, slider, "--slider", source)
    cart_body = model.jnt_bodyid[js]
    below = subtree(model, cart_body)
    hinges = [
        j
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        and model.jnt_bodyid[j] in below
        and model.jnt_bodyid[j] != cart_body
    ]
    if hinge is None:
        hinges = [j for j in hinges if arm(model, data, j)[1] > _TOL]
        _refuse_several_pendulums(model, hinges, source)
        if not hinges:
            _refuse_no_pendulum(model, data, js, source)
    jh = _pick(model, "hinge", hinges, hinge, "--hinge", source, f"under the slide {quoted(model, JOINT, js)}")
    s_name, h_name = quoted(model, JOINT, js), quoted(model, JOINT, jh)
    pole_body = model.jnt_bodyid[jh]

    gravity = model.opt.gravity
    if np.linalg.norm(gravity) == 0:
        raise ModelError(f"{source}: gravity is zero; an inverted pendulum needs <option gravity=...>")
    up = -gravity / np.linalg.norm(gravity)
    a_s = data.xaxis[js] / np.linalg.norm(data.xaxis[js])
    a_h = data.xaxis[jh] / np.linalg.norm(data.xaxis[jh])
    if abs(a_s @ up) > _TOL:
        raise ModelError(
            f"{source}: slide {s_name} axis {np.round(a_s, 6).tolist()} is not "
            f"horizontal (gravity along {np.round(-up, 6).tolist()})"
        )
    if abs(a_h @ a_s) > _TOL or abs(a_h @ up) > _TOL:
        raise ModelError(
            f"{source}: hinge {h_name} axis {np.round(a_h, 6).tolist()} is not "
            f"perpendicular to the slide axis and to gravity: the pendulum must "
            f"swing in the vertical plane of the track"
        )

    # The chain world -> cart -> pendulum may hold no other joints, and the pendulum is rigid.
    path, b = [], pole_body
    while b != 0:
        path.append(b)
        b = model.body_parentid[b]
    pole = subtree(model, pole_body)
    for j in range(model.njnt):
        on_chain = model.jnt_bodyid[j] in path and j not in (js, jh)
        in_pole = model.jnt_bodyid[j] in pole and j != jh
        # beside the pendulum on the cart: only a hinge whose load turns about its own centre of mass
        # (doc 000's nozzle), which does not couple with the cart's motion
        beside = (
            model.jnt_bodyid[j] in below
            and j not in (js, jh)
            and not (model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and arm(model, data, j)[1] <= _TOL)
        )
        if on_chain or in_pole or beside:
            where = (
                "inside the pendulum"
                if in_pole
                else "between the world and the pendulum"
                if on_chain
                else "moves a load on the cart beside the pendulum"
            )
            raise ModelError(
                f"{source}: {quoted(model, JOINT, j)} {where}: only the slide "
                f"{s_name} and the hinge {h_name} may move the pendulum"
            )
    r_perp, length = arm(model, data, jh)
    if length <= _TOL:
        raise ModelError(f"{source}: hinge {h_name} carries no pendulum: its centre of mass is on the axis")
    theta_eq = upright(model, jh, r_perp / length, up, a_h, source)
    for j, q in ((js, float(model.qpos0[model.jnt_qposadr[js]])), (jh, theta_eq)):
        check_joint(model, j, q, source)
    if np.any(model.body_gravcomp[below] != 0):
        raise ModelError(f"{source}: gravcomp is set on a body of the cart-pendulum; remove it")
    check_contacts(model, jh, theta_eq, below, source)

    m = float(model.body_subtreemass[pole_body])
    com = data.subtree_com[pole_body]
    inertia = inertia_about(model, data, pole, com, a_h) + model.dof_armature[model.jnt_dofadr[jh]]
    M = float(model.body_subtreemass[cart_body] - m + model.dof_armature[model.jnt_dofadr[js]])

    params = PlantParams(
        M=M,
        m=m,
        l=float(length),
        I=float(inertia),
        b=float(model.dof_damping[model.jnt_dofadr[js]]),
        g=float(np.linalg.norm(gravity)),
        c=float(model.dof_damping[model.jnt_dofadr[jh]]),
    )
    theta_sign = float(np.sign(np.cross(a_h, up) @ a_s))
    actuator, per_ctrl, force_range = slide_actuator(model, data, js, [jh], source)
    check_at_rest(model, js, [jh], [theta_eq], source)
    return CartPole(
        source,
        label(model, JOINT, js),
        label(model, JOINT, jh),
        int(js),
        int(jh),
        theta_sign,
        float(model.qpos0[model.jnt_qposadr[js]]),
        theta_eq,
        theta_eq - float(model.qpos0[model.jnt_qposadr[jh]]),
        params,
        None if actuator is None else label(model, ACTUATOR, actuator),
        actuator,
        per_ctrl,
        force_range,
    )


def _refuse_several_pendulums(model: mujoco.MjModel, hinges: list[int], source: str) -> None:
    """Refuse a cart that carries more than one pendulum, a chain (a hinge under another's body) or
    several side by side: choosing one hinge would leave the rest free, so --hinge is no answer."""
    if len(hinges) < 2:
        return
    names = ", ".join(label(model, JOINT, j) for j in hinges)
    chain = any(model.jnt_bodyid[j] in subtree(model, model.jnt_bodyid[k]) for j in hinges for k in hinges if k != j)
    if chain:
        raise ChainError(
            f"{source}: the cart carries a chain of {len(hinges)} hinges ({names}); a chain is modelled whole "
            f"(invpend_mj.model.chain): leave out --slider and --hinge"
        )
    raise ModelError(
        f"{source}: the cart carries {len(hinges)} pendulums side by side ({names}); only a single pendulum "
        f"on a cart is modelled"
    )


def _refuse_no_pendulum(model: mujoco.MjModel, data: mujoco.MjData, js: int, source: str) -> None:
    """Refuse a cart without a pendulum naming the joint that is not one and what was expected: a ball or free joint
    under the slide, a hinge whose axis runs through its load's centre of mass (a vertical hinge), a hinge on the
    cart's own body, or one not under the slide (no message here when the model has no joint but the slide)."""
    cart = model.jnt_bodyid[js]
    below, s_name = subtree(model, cart), quoted(model, JOINT, js)
    kinds = {int(mujoco.mjtJoint.mjJNT_BALL): "a ball joint", int(mujoco.mjtJoint.mjJNT_FREE): "a free joint"}
    expected = f'a hinge (type="hinge") with a horizontal axis across the slide {s_name}'
    problems = []
    for j in range(model.njnt):
        name, body, kind = quoted(model, JOINT, j), int(model.jnt_bodyid[j]), int(model.jnt_type[j])
        if j == js or kind == mujoco.mjtJoint.mjJNT_SLIDE:
            continue
        if kind in kinds and body in below:
            problems.append(f"{name} under the slide is {kinds[kind]}: the pendulum must turn on {expected}")
        elif body == cart:
            problems.append(f"{name} is on the cart's own body: the pendulum's hinge must be on a body below it")
        elif body in below:
            axis = np.round(data.xaxis[j] / np.linalg.norm(data.xaxis[j]), 6).tolist()
            problems.append(
                f"{name} axis {axis} runs through its load's centre of mass (a vertical hinge carries no pendulum): "
                f"expected {expected}"
            )
        else:
            problems.append(
                f"{name} is not under the slide {s_name}: the pendulum's hinge must be on a body the cart carries"
            )
    if problems:
        raise ModelError(f"{source}: no pendulum on the slide {s_name}: {problems[0]}")


def inertia_about(model: mujoco.MjModel, data: mujoco.MjData, bodies, point: np.ndarray, axis: np.ndarray) -> float:
    """Return the moment of inertia of ``bodies`` about the line through ``point`` along the unit ``axis``, kg m^2."""
    inertia = 0.0
    for k in bodies:
        d = data.xipos[k] - point
        d_perp = d - (d @ axis) * axis
        R = data.ximat[k].reshape(3, 3)
        inertia += model.body_mass[k] * d_perp @ d_perp + axis @ R @ np.diag(model.body_inertia[k]) @ R.T @ axis
    return float(inertia)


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
