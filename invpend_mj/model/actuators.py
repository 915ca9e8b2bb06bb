"""The actuators of a cart-pendulum: which are force actuators, which one drives the cart, its force limits.

An actuator whose force reaches the slide or the hinge (any transmission: its moment at qpos0) must
be a force actuator (``motor``, or ``general`` with a fixed gain, no bias, no dynamics); any other
kind is refused by name, since it changes the dynamics the analytic model describes; so is an
actuator on the hinge's joint (the laws command a force on the cart alone). The force
that can reach the cart is the tightest of the drive's ctrlrange (times gain and gear), its
forcerange (times gear) and the slide joint's actuatorfrcrange.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from invpend_mj.errors import ModelError
from invpend_mj.model.names import ACTUATOR, JOINT, label, quoted


def actuator_kind(model: mujoco.MjModel, i: int) -> str | None:
    """Return None for a force actuator (fixed gain, no bias, no dynamics), else what it is, in words."""
    gain, bias, dyn = model.actuator_gaintype[i], model.actuator_biastype[i], model.actuator_dyntype[i]
    G, B, D = mujoco.mjtGain, mujoco.mjtBias, mujoco.mjtDyn
    if model.actuator_plugin[i] >= 0:
        return "a plugin actuator (its force is the plugin's law, not gain x ctrl)"
    if gain == G.mjGAIN_FIXED and bias == B.mjBIAS_NONE and dyn == D.mjDYN_NONE:
        return None
    if gain == G.mjGAIN_PID:
        return "a pid actuator (a servo on the joint's position)"
    if gain == G.mjGAIN_MUSCLE or bias == B.mjBIAS_MUSCLE:
        return "a muscle"
    kp, kv = -model.actuator_biasprm[i, 1], -model.actuator_biasprm[i, 2]
    if dyn == D.mjDYN_INTEGRATOR and bias == B.mjBIAS_AFFINE:
        return "an intvelocity actuator (a servo on the integral of its command)"
    if gain == G.mjGAIN_AFFINE and bias == B.mjBIAS_NONE and dyn == D.mjDYN_NONE:
        return "a damper (a force -kv qvel ctrl)"
    if dyn in (D.mjDYN_FILTER, D.mjDYN_FILTEREXACT):
        return "a filter actuator (dyntype filter: its force lags its command)"
    if dyn != D.mjDYN_NONE:
        return f"an actuator with dynamics (dyntype {D(dyn).name.removeprefix('mjDYN_').lower()})"
    if bias == B.mjBIAS_AFFINE and gain == G.mjGAIN_FIXED and model.actuator_biasprm[i, 0] == 0:
        if kp != 0 and kv == 0:
            return f"a position actuator (a servo force kp (ctrl - qpos), kp = {kp:g})"
        if kp == 0 and kv != 0:
            return f"a velocity actuator (a servo force kv (ctrl - qvel), kv = {kv:g})"
    return "a biased general actuator (gain, bias or dynamics beyond a fixed gain)"


def _moments(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Return the (nu x nv) actuator moment matrix at qpos0."""
    mujoco.mj_forward(model, data)
    dense = np.zeros((model.nu, model.nv))
    if model.nu:
        mujoco.mju_sparse2dense(dense, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    return dense


def slide_actuator(model: mujoco.MjModel, data: mujoco.MjData, slide: int, hinges: list[int], source: str):
    """Return (id, N per ctrl, force range) of the one force actuator on the slide (None, None, None if none).

    Refuses, by name, an actuator that is not a force actuator and whose force reaches the
    slide or a hinge (the pendulum's, or a chain's), since it would change the dynamics the analytic
    model describes; and an actuator on a hinge's joint.
    """
    dofs = [model.jnt_dofadr[slide], *(model.jnt_dofadr[j] for j in hinges)]
    moments = _moments(model, data)
    for i in range(model.nu):
        kind = actuator_kind(model, i)
        if kind is not None and np.any(moments[i, dofs] != 0):
            on = "the slide" if moments[i, dofs[0]] != 0 else "the hinge"
            raise ModelError(
                f"{source}: {quoted(model, ACTUATOR, i)} on {on} is {kind}; only force actuators "
                f"are modelled on the cart-pendulum (<motor>, or <general> with a fixed gain, no "
                f"bias and no dynamics)"
            )
    on_joint = {
        j: [
            i
            for i in range(model.nu)
            if model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[i, 0] == j
        ]
        for j in (slide, *hinges)
    }
    for hinge in hinges:
        if not on_joint[hinge]:
            continue
        i = on_joint[hinge][0]
        raise ModelError(
            f"{source}: {quoted(model, ACTUATOR, i)} drives the hinge {quoted(model, JOINT, hinge)}: the "
            f"cart-pendulum is driven by a force on the cart alone (the laws command that force); remove it"
        )
    found = on_joint[slide]
    if len(found) > 1:
        raise ModelError(
            f"{source}: {len(found)} actuators drive the slide "
            f"({', '.join(label(model, ACTUATOR, i) for i in found)}); a closed-loop run needs one"
        )
    if not found:
        return None, None, None
    i = found[0]
    gear = float(model.actuator_gear[i, 0])
    per_ctrl = float(model.actuator_gainprm[i, 0] * gear)
    lo, hi = -math.inf, math.inf
    if model.actuator_ctrllimited[i]:
        lo, hi = _tighter((lo, hi), per_ctrl * model.actuator_ctrlrange[i])
    if model.actuator_forcelimited[i]:
        lo, hi = _tighter((lo, hi), gear * model.actuator_forcerange[i])
    if model.jnt_actfrclimited[slide]:
        lo, hi = _tighter((lo, hi), model.jnt_actfrcrange[slide])
    if per_ctrl == 0:
        raise ModelError(
            f"{source}: {quoted(model, ACTUATOR, i)} has gain x gear = 0: its control puts no force on the cart"
        )
    if not lo < 0 < hi:
        raise ModelError(
            f"{source}: {quoted(model, ACTUATOR, i)} can put only [{lo:g}, {hi:g}] N on the cart: "
            f"balancing needs force both ways about the upright's 0 N"
        )
    force_range = None if (lo, hi) == (-math.inf, math.inf) else (float(lo), float(hi))
    return i, per_ctrl, force_range


def _tighter(current: tuple[float, float], ends) -> tuple[float, float]:
    a, b = sorted(float(v) for v in ends)
    return max(current[0], a), min(current[1], b)
