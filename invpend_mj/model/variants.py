"""A model's parameters changed by MjSpec edits, for sweeps: each variant compiled once from the model's spec.

The names (``PARAMETERS``) and what each edit does, SI units:

* ``M_kg``: the mass moving with the cart but not with the pendulum (``chain.Chain``'s M): the cart body's own
  mass is set so that M takes the value (what else rides on the cart, such as doc 000's nozzle, is kept).
* ``m_kg``: the pendulum's mass: every body of the pendulum scaled in mass and inertia by m / m0 (its shape and
  centre of mass kept, as a denser or lighter pendulum).
* ``l_m``: the hinge-to-centre-of-mass distance: the pendulum (one body) stretched along its length, its centre of
  mass moved to l from the hinge and its inertia about it scaled by (l / l0)^2 (exact for a slender pendulum;
  its geoms, which only draw it, are kept).
* ``b_Nspm``: the cart's viscous friction, the slide's damping.
* ``thrust_N``: doc 000's thrust T, the hover keyframe's thrust (the thrust actuator's range widened to hold it).
* ``nozzle_limit_deg``: the nozzle's deflection limit, its setpoint ctrlrange and joint range, +-value.
* ``nozzle_rate_degps``: the nozzle's setpoint rate limit (the pid element's slewmax).
* ``servo_omega_radps``: the nozzle servo's natural frequency: kp = J omega^2, kv scaled by omega / omega0 (its
  damping ratio kept; doc 000's 400/(s^2+40s+400) is omega = 20 rad/s, damping ratio 1).

Masses and inertias are set on the bodies explicitly (every body's compiled inertia written into the spec, the
compiler told not to recompute them from geoms), so an edit changes only what it names. A value out of its
physical range (:func:`check`, without compiling), or one MuJoCo refuses to compile, raises InputError with the
reason (a sweep records it as the point's failure).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from invpend_mj.errors import InputError, ModelError
from invpend_mj.model import bundled
from invpend_mj.model.chain import subtree
from invpend_mj.model.plant import Plant, nozzle_actuator, plant_from_model

CART = ("M_kg", "m_kg", "l_m", "b_Nspm")
"""Parameters of every cart-pendulum."""
NOZZLE = ("thrust_N", "nozzle_limit_deg", "nozzle_rate_degps", "servo_omega_radps")
"""Parameters of doc 000's nozzle (a model with a pid actuator named "nozzle")."""
PARAMETERS = CART + NOZZLE


def names(plant: Plant, *, nozzle: str, limits: str) -> tuple[str, ...]:
    """Return the parameters a sweep may vary on ``plant`` loaded with the aircraft switches ``nozzle``, ``limits``
    (a chain: none; the nozzle's only where its limits and servo are there to vary)."""
    if len(plant.hinges) > 1:
        return ()
    out: tuple[str, ...] = CART
    if plant.drive == "nozzle":
        out += ("thrust_N",)
        out += ("nozzle_limit_deg",) if limits in ("position_rate", "position") else ()
        out += ("nozzle_rate_degps",) if limits == "position_rate" else ()
        out += ("servo_omega_radps",) if nozzle == "servo" else ()
    return out


def check(plant: Plant, edits: dict[str, float]) -> None:
    """Raise InputError naming an edit of ``plant`` that cannot be made (a value out of its physical range, a cart
    lighter than what rides on it, a pendulum of several bodies to stretch, a nozzle limit past 90 deg): what a
    sweep's client checks before any variant is compiled."""
    for name, value in edits.items():
        if not math.isfinite(value) or (value < 0 if name == "b_Nspm" else value <= 0):
            raise InputError(f"{name} = {value:g}: expected {'>= 0' if name == 'b_Nspm' else '> 0'}")
    if "M_kg" in edits and edits["M_kg"] <= (riding := _riding(plant, _params(plant))):
        raise InputError(f"M_kg = {edits['M_kg']:g}: expected more than the {riding:g} kg riding on the cart")
    if "l_m" in edits and len(subtree(plant.model, plant.pendulum_body)) > 1:
        raise InputError("l_m: the pendulum is more than one body; only a one-body pendulum can be stretched")
    if edits.get("nozzle_limit_deg", 0.0) > 90:
        raise InputError(f"nozzle_limit_deg = {edits['nozzle_limit_deg']:g}: expected at most 90")


def _params(plant: Plant):
    """Return the single pendulum's parameters as the plant found them (ModelError for a free airframe, ChainError
    for a chain: neither has them)."""
    if plant.chain is None:
        raise ModelError(f"{plant.source}: a free airframe has no cart-pendulum parameters to vary")
    return plant.chain.params


def _riding(plant: Plant, params) -> float:
    """Return the mass that moves with the cart besides the cart body's own and the pendulum's, kg (M's rest)."""
    return params.M - float(plant.model.body_mass[plant.cart_body])


def variant(model: str, plant: Plant, edits: dict[str, float], *, nozzle: str, limits: str) -> Plant:
    """Return ``model`` (loaded as ``plant``, with the switches ``nozzle``, ``limits``) with ``edits`` applied
    (name -> value in its unit), compiled; raise InputError naming the value that cannot be (:func:`check`, or
    MuJoCo's compiler)."""
    check(plant, edits)
    spec = bundled.load_spec(model, nozzle=nozzle, limits=limits)
    mj = plant.model
    params = _params(plant)
    if {"M_kg", "m_kg", "l_m"} & edits.keys():
        _freeze_inertia(spec, mj)
    bodies = spec.bodies
    if "m_kg" in edits:
        scale = edits["m_kg"] / params.m
        for b in subtree(mj, plant.pendulum_body):
            bodies[b].mass *= scale
            bodies[b].inertia = np.asarray(bodies[b].inertia) * scale
    if "l_m" in edits:
        _stretch(mj, bodies[plant.pendulum_body], plant, params.l, edits["l_m"])
    if "M_kg" in edits:
        own = edits["M_kg"] - _riding(plant, params)
        cart = bodies[plant.cart_body]
        cart.inertia = np.asarray(cart.inertia) * (own / mj.body_mass[plant.cart_body])
        cart.mass = own
    if "b_Nspm" in edits:
        slide = spec.joints[_joint_at(mj, plant.qpos_x)]
        damping = np.array(slide.damping)  # (a, b, c): -(a v + b v|v| + c v^3); a is the viscous friction
        damping[0] = edits["b_Nspm"]
        slide.damping = damping
    _nozzle_edits(spec, mj, plant, edits, limits)
    try:
        compiled = bundled.compile_spec(spec, model)
        return plant_from_model(compiled, model, spec.to_xml(), slider=plant.slider, hinge=plant.hinges[0])
    except ModelError as exc:
        raise InputError(str(exc)) from None


def _joint_at(mj: mujoco.MjModel, qpos: int) -> int:
    """Return the id of the joint at qpos address ``qpos``."""
    return next(j for j in range(mj.njnt) if mj.jnt_qposadr[j] == qpos)


def _freeze_inertia(spec: mujoco.MjSpec, mj: mujoco.MjModel) -> None:
    """Write every body's compiled mass, centre of mass and principal inertia into the spec as explicit values,
    and stop the compiler from changing them (from geoms, bounds, a total mass)."""
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.boundmass, spec.compiler.boundinertia = 0.0, 0.0
    spec.compiler.balanceinertia, spec.compiler.settotalmass = False, -1.0
    for i, body in enumerate(spec.bodies):
        if i == 0:
            continue
        body.explicitinertial = True
        body.mass = float(mj.body_mass[i])
        body.ipos, body.iquat = mj.body_ipos[i].copy(), mj.body_iquat[i].copy()
        body.inertia, body.fullinertia = mj.body_inertia[i].copy(), np.full(6, np.nan)


def _stretch(mj: mujoco.MjModel, body, plant: Plant, l0: float, l: float) -> None:
    """Stretch a one-body pendulum so that its centre of mass is ``l`` from the hinge axis (it was ``l0``)."""
    hinge = _joint_at(mj, plant.qpos_thetas[0])
    axis = mj.jnt_axis[hinge] / np.linalg.norm(mj.jnt_axis[hinge])
    d = mj.body_ipos[plant.pendulum_body] - mj.jnt_pos[hinge]
    along = (d @ axis) * axis
    s = l / l0
    body.ipos = mj.jnt_pos[hinge] + along + s * (d - along)
    body.inertia = np.asarray(body.inertia) * s * s


def _nozzle_edits(spec: mujoco.MjSpec, mj: mujoco.MjModel, plant: Plant, edits: dict[str, float], limits: str):
    if not set(NOZZLE) & edits.keys():
        return
    i = nozzle_actuator(mj)
    actuator = spec.actuators[i]
    if "thrust_N" in edits:
        t = mj.actuator("thrust").id
        thrust = spec.actuators[t]
        lo, hi = thrust.ctrlrange
        thrust.ctrlrange = [lo, max(hi, edits["thrust_N"])]
        key = spec.keys[plant.key]
        ctrl = np.array(key.ctrl)
        ctrl[t] = edits["thrust_N"]
        key.ctrl = ctrl
    if "nozzle_limit_deg" in edits:
        limit = math.radians(edits["nozzle_limit_deg"])
        actuator.ctrlrange = [-limit, limit]
        spec.joint(actuator.target).range = [-limit, limit]
        if limits == "position":  # the rate limit kept off: the whole range in one step (bundled.load_spec)
            actuator.dynprm[1] = 2 * limit / spec.option.timestep
    if "nozzle_rate_degps" in edits:
        actuator.dynprm[1] = math.radians(edits["nozzle_rate_degps"])
    if "servo_omega_radps" in edits:
        kp, kv = -mj.actuator_biasprm[i, 1], -mj.actuator_biasprm[i, 2]
        inertia = mj.dof_M0[mj.jnt_dofadr[mj.actuator_trnid[i, 0]]]
        ratio = edits["servo_omega_radps"] / math.sqrt(kp / inertia)
        actuator.biasprm[1], actuator.biasprm[2] = -kp * ratio * ratio, -kv * ratio
