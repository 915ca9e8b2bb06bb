"""Find the cart-pendulum in any MJCF model and extract its parameters (M, m, l, I, b, c, g).

Works for any names, compiler angle units, hinge axis direction, pole geometry (point mass,
capsule, several geoms or bodies) and damping: everything is read from the compiled model at
qpos0 through MuJoCo's own kinematics (``mj_kinematics``, ``mj_comPos``). Units, signs:
invpend_mj.conventions.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from .errors import ModelError
from .params import PlantParams

_TOL = 1e-9


@dataclass(frozen=True)
class CartPole:
    """A cart-pendulum found in an MJCF model.

    Attributes
    ----------
    source : str
        The model's name or file, for messages.
    slider, hinge : str
        Names of the slide joint (its axis defines +x) and the pendulum's hinge.
    theta_sign : float
        +1 or -1: theta = theta_sign * qpos[hinge] (hinge axis +y or -y for a +x slide).
    params : PlantParams
        Extracted parameters; slide armature counts in M, hinge armature in I.
    actuator : str or None
        The motor-like actuator driving the slide joint, if there is exactly one.
    force_per_ctrl : float or None
        Force on the cart per unit of that actuator's ctrl, N (gain times gear).
    force_range : tuple of float or None
        (min, max) force the actuator can apply, N, from its ctrlrange.
    """

    source: str
    slider: str
    hinge: str
    theta_sign: float
    params: PlantParams
    actuator: str | None
    force_per_ctrl: float | None
    force_range: tuple[float, float] | None


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"#{i}"


def _subtree(model: mujoco.MjModel, body: int) -> list[int]:
    """Return the ids of ``body`` and all its descendants."""
    out = [body]
    for b in range(body + 1, model.nbody):
        if model.body_parentid[b] in out:
            out.append(b)
    return out


def _pick(model, kind: str, names: list[str], ids: list[int], requested: str | None,
          flag: str, source: str) -> int:
    obj = mujoco.mjtObj.mjOBJ_JOINT
    all_joints = ", ".join(_name(model, obj, j) for j in range(model.njnt)) or "none"
    if requested is not None:
        for j, n in zip(ids, names):
            if n == requested:
                return j
        raise ModelError(f"{source}: {flag} {requested}: no {kind} joint of that name "
                         f"({kind} joints: {', '.join(names) or 'none'}; all joints: {all_joints})")
    if not ids:
        raise ModelError(f"{source}: no {kind} joint found (joints: {all_joints}); "
                         f"a cart-pendulum needs one slide joint and one hinge under it")
    if len(ids) > 1:
        raise ModelError(f"{source}: {len(ids)} candidate {kind} joints ({', '.join(names)}); "
                         f"pass {flag} NAME to choose one")
    return ids[0]


def find_cartpole(model: mujoco.MjModel, source: str, *, slider: str | None = None,
                  hinge: str | None = None) -> CartPole:
    """Find the slide and hinge joints of a cart-pendulum and extract its parameters.

    Parameters
    ----------
    model
        Compiled model; qpos0 must be the upright equilibrium.
    source
        Name or file of the model, used in error messages.
    slider, hinge
        Joint names; when omitted, the model's only slide joint, and the only hinge under
        it whose subtree's centre of mass lies off the hinge axis (a pendulum, not a nozzle).

    Raises
    ------
    ModelError
        Naming the file and what is missing or unsupported.
    """
    obj = mujoco.mjtObj.mjOBJ_JOINT
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)

    slides = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
    js = _pick(model, "slide", [_name(model, obj, j) for j in slides], slides, slider,
               "--slider", source)
    cart_body = model.jnt_bodyid[js]
    below = _subtree(model, cart_body)
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
              and model.jnt_bodyid[j] in below and model.jnt_bodyid[j] != cart_body]
    if hinge is None:
        hinges = [j for j in hinges if _arm(model, data, j)[1] > _TOL]
    jh = _pick(model, "hinge", [_name(model, obj, j) for j in hinges], hinges, hinge,
               "--hinge", source)
    s_name, h_name = _name(model, obj, js), _name(model, obj, jh)
    pole_body = model.jnt_bodyid[jh]

    gravity = model.opt.gravity
    if np.linalg.norm(gravity) == 0:
        raise ModelError(f"{source}: gravity is zero; an inverted pendulum needs <option gravity=...>")
    up = -gravity / np.linalg.norm(gravity)
    a_s = data.xaxis[js] / np.linalg.norm(data.xaxis[js])
    a_h = data.xaxis[jh] / np.linalg.norm(data.xaxis[jh])
    if abs(a_s @ up) > _TOL:
        raise ModelError(f"{source}: slide joint '{s_name}' axis {np.round(a_s, 6).tolist()} is not "
                         f"horizontal (gravity along {np.round(-up, 6).tolist()})")
    if abs(a_h @ a_s) > _TOL or abs(a_h @ up) > _TOL:
        raise ModelError(f"{source}: hinge '{h_name}' axis {np.round(a_h, 6).tolist()} is not "
                         f"perpendicular to the slide axis and to gravity: the pendulum must "
                         f"swing in the vertical plane of the track")

    # The chain world -> cart -> pendulum may hold no other joints, and the pendulum is rigid.
    path, b = [], pole_body
    while b != 0:
        path.append(b)
        b = model.body_parentid[b]
    for j in range(model.njnt):
        on_chain = model.jnt_bodyid[j] in path and j not in (js, jh)
        in_pole = model.jnt_bodyid[j] in _subtree(model, pole_body) and j != jh
        if on_chain or in_pole:
            where = "inside the pendulum" if in_pole else "between the world and the pendulum"
            raise ModelError(f"{source}: joint '{_name(model, obj, j)}' {where}: only the slide "
                             f"'{s_name}' and the hinge '{h_name}' may move the pendulum")
    for j in (js, jh):
        if model.jnt_stiffness[j] != 0:
            raise ModelError(f"{source}: joint '{_name(model, obj, j)}' has stiffness "
                             f"{model.jnt_stiffness[j]}; springs are not part of the cart-pendulum model")
        if model.dof_frictionloss[model.jnt_dofadr[j]] != 0:
            raise ModelError(f"{source}: joint '{_name(model, obj, j)}' has frictionloss "
                             f"{model.dof_frictionloss[model.jnt_dofadr[j]]}; only viscous damping is modelled")
    if np.any(model.body_gravcomp[below] != 0):
        raise ModelError(f"{source}: gravcomp is set on a body of the cart-pendulum; remove it")

    r_perp, length = _arm(model, data, jh)
    if length <= _TOL:
        raise ModelError(f"{source}: hinge '{h_name}' carries no pendulum: its centre of mass is on the axis")
    if np.linalg.norm(r_perp / length - up) > 1e-6:
        angle = np.degrees(np.arccos(np.clip(r_perp @ up / length, -1, 1)))
        raise ModelError(f"{source}: the pendulum on '{h_name}' is {angle:.3f} deg from upright at "
                         f"qpos0; qpos0 must be the upright equilibrium (set the body's pose or ref)")

    pole = _subtree(model, pole_body)
    m = float(model.body_subtreemass[pole_body])
    com = data.subtree_com[pole_body]
    inertia = 0.0
    for k in pole:
        d = data.xipos[k] - com
        d_perp = d - (d @ a_h) * a_h
        R = data.ximat[k].reshape(3, 3)
        inertia += model.body_mass[k] * d_perp @ d_perp + a_h @ R @ np.diag(model.body_inertia[k]) @ R.T @ a_h
    inertia += model.dof_armature[model.jnt_dofadr[jh]]
    M = float(model.body_subtreemass[cart_body] - m + model.dof_armature[model.jnt_dofadr[js]])

    params = PlantParams(M=M, m=m, l=float(length), I=float(inertia),
                         b=float(model.dof_damping[model.jnt_dofadr[js]]),
                         g=float(np.linalg.norm(gravity)),
                         c=float(model.dof_damping[model.jnt_dofadr[jh]]))
    theta_sign = float(np.sign(np.cross(a_h, up) @ a_s))
    actuator, per_ctrl, force_range = _slide_actuator(model, js)
    return CartPole(source, s_name, h_name, theta_sign, params, actuator, per_ctrl, force_range)


def _arm(model: mujoco.MjModel, data: mujoco.MjData, hinge: int) -> tuple[np.ndarray, float]:
    """Return the hinge-to-COM vector perpendicular to the axis, and its length, m."""
    a = data.xaxis[hinge] / np.linalg.norm(data.xaxis[hinge])
    r = data.subtree_com[model.jnt_bodyid[hinge]] - data.xanchor[hinge]
    r_perp = r - (r @ a) * a
    return r_perp, float(np.linalg.norm(r_perp))


def _slide_actuator(model: mujoco.MjModel, slide: int):
    """Return (name, N per ctrl, force range) of the one plain force actuator on the slide."""
    found = [i for i in range(model.nu)
             if model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
             and model.actuator_trnid[i, 0] == slide
             and model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_NONE
             and model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_FIXED
             and model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_NONE]
    if len(found) != 1:
        return None, None, None
    i = found[0]
    per_ctrl = float(model.actuator_gainprm[i, 0] * model.actuator_gear[i, 0])
    force_range = None
    if model.actuator_ctrllimited[i]:
        ends = sorted(per_ctrl * model.actuator_ctrlrange[i])
        force_range = (float(ends[0]), float(ends[1]))
    return _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i), per_ctrl, force_range
