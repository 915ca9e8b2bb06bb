"""Find the cart and the chain of links it carries in any MJCF model (one link: a single pendulum, whose parameters
are M, m, l, I, b, c, g), check it against what the analytic model has (one function per check), and extract it
(invpend_mj.model.chain); and recognise the free airframe by its joints (:func:`free_airframe`).

Works for any names (or none: an unnamed element is "joint #1", "actuator #0" in messages),
compiler angle units, hinge axis direction, joint ``ref``, pole geometry (point mass, capsule,
several geoms or bodies), damping and armature: everything is read from the compiled model
at qpos0 through MuJoCo's own kinematics (``mj_kinematics``, ``mj_comPos``). Units, signs:
invpend_mj.conventions.

What changes the answer is honoured or refused by name (docs/reliability.md; the actuators'
part is invpend_mj.model.actuators):

* zero gravity is refused (nothing then stands a pendulum up);
* the upright equilibrium of a single pendulum is found wherever qpos0 puts the pole (invpend_mj.model.upright):
  x = qpos - ref (the slide's qpos0), theta = sign (qpos - the equilibrium's hinge qpos), which is the hinge's ``ref``
  when qpos0 is upright; ``springref`` acts only through a stiffness, which is refused; a chain's links must
  stand straight upright at qpos0;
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

import mujoco
import numpy as np

from invpend_mj.errors import ChainError, ModelError
from invpend_mj.model.actuators import slide_actuator
from invpend_mj.model.chain import Chain, axis_of, link_of, subtree
from invpend_mj.model.checks import (
    TOL,
    check_axes,
    check_gravcomp,
    check_gravity,
    check_joint,
    check_moving_joints,
    check_rail,
    check_straight,
)
from invpend_mj.model.names import ACTUATOR, JOINT, label, quoted
from invpend_mj.model.upright import arm, check_at_rest, check_contacts, upright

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


def find_chain(model: mujoco.MjModel, source: str, *, slider: str | None = None, hinge: str | None = None) -> Chain:
    """Find the cart (its slide joint) and the chain of links it carries (one link: a single pendulum), check the
    model against what the analytic model has, and extract the links' parameters (invpend_mj.model.chain).

    Parameters
    ----------
    model
        Compiled model; a single pendulum may stand at any angle at qpos0 (the upright equilibrium is found), a
        chain's links stand straight upright there.
    source
        Name or file of the model, used in error messages.
    slider, hinge
        Joint names; when omitted, the model's only slide joint, and the hinges under it whose subtree's centre
        of mass lies off the hinge axis (the links; not a nozzle): one, or several in one line of bodies (a
        chain, taken whole: naming the slider or a hinge of a chain is refused, ChainError); several side by
        side are refused.

    Raises
    ------
    ModelError
        Naming the file and what is missing or unsupported.
    """
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    slides = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
    if not slides:
        _refuse_free_joint(model, source)
    js = _pick(model, "slide", slides, slider, "--slider", source)
    hinges = _links(model, data, js, hinge, source, named=slider is not None)
    up = check_gravity(model, source)
    a_s = axis_of(data, js)
    check_rail(model, data, js, hinges, up, source)
    check_axes(model, data, js, hinges, up, source)
    check_moving_joints(model, data, js, hinges, source)
    if len(hinges) == 1:
        r_perp, length = arm(model, data, hinges[0])
        if length <= TOL:
            h_name = quoted(model, JOINT, hinges[0])
            raise ModelError(f"{source}: hinge {h_name} carries no pendulum: its centre of mass is on the axis")
        theta_refs = [upright(model, hinges[0], r_perp / length, up, axis_of(data, hinges[0]), source)]
    else:
        check_straight(model, data, hinges, up, source)
        theta_refs = [float(model.qpos0[model.jnt_qposadr[j]]) for j in hinges]
    for j, q in zip((js, *hinges), (float(model.qpos0[model.jnt_qposadr[js]]), *theta_refs)):
        check_joint(model, j, q, source)
    carried = subtree(model, int(model.jnt_bodyid[js]))
    check_gravcomp(model, carried, source)
    check_contacts(model, hinges, theta_refs, carried, source)
    links = [link_of(model, data, hinges, k) for k in range(len(hinges))]
    actuator, per_ctrl, force_range = slide_actuator(model, data, js, hinges, source)
    check_at_rest(model, js, hinges, theta_refs, source)
    sdof = int(model.jnt_dofadr[js])
    return Chain(
        source=source,
        slider=label(model, JOINT, js),
        hinges=tuple(label(model, JOINT, j) for j in hinges),
        slider_id=int(js),
        hinge_ids=tuple(int(j) for j in hinges),
        signs=tuple(float(np.sign(np.cross(axis_of(data, j), up) @ a_s)) for j in hinges),
        M=float(model.body_subtreemass[carried[0]] - sum(link.m for link in links) + model.dof_armature[sdof]),
        b=float(model.dof_damping[sdof]),
        g=float(np.linalg.norm(model.opt.gravity)),
        g_along=0.0 if len(hinges) == 1 else float(model.opt.gravity @ a_s),
        links=tuple(links),
        x_ref=float(model.qpos0[model.jnt_qposadr[js]]),
        theta_refs=tuple(theta_refs),
        equilibrium_offsets=tuple(q - float(model.qpos0[model.jnt_qposadr[j]]) for j, q in zip(hinges, theta_refs)),
        actuator=None if actuator is None else label(model, ACTUATOR, actuator),
        actuator_id=actuator,
        force_per_ctrl=per_ctrl,
        force_range=force_range,
    )


def find_cartpole(model: mujoco.MjModel, source: str, *, slider: str | None = None, hinge: str | None = None) -> Chain:
    """Return :func:`find_chain`'s chain where a single pendulum is asked for (ChainError for several links)."""
    return find_chain(model, source, slider=slider, hinge=hinge).single()


def free_airframe(model: mujoco.MjModel) -> tuple[int, int, int] | None:
    """Return the joints (x, z, pitch) of a free airframe (doc 000's Figure 1: a body on the world with a level slide, a
    slide along gravity and a hinge across both, planar flight), or None if the model has none: the airframe's CG x
    and pitch play the cart's x and the pendulum's theta."""
    if not np.linalg.norm(model.opt.gravity) > 0:
        return None
    up = -model.opt.gravity / np.linalg.norm(model.opt.gravity)
    for body in range(1, model.nbody):
        if model.body_parentid[body] != 0 or model.body_jntnum[body] != 3:
            continue
        joints = range(model.body_jntadr[body], model.body_jntadr[body] + 3)
        axes = {j: model.jnt_axis[j] / np.linalg.norm(model.jnt_axis[j]) for j in joints}  # the body's frame
        frame = model.body_quat[body]
        world = {j: _rotate(frame, a) for j, a in axes.items()}
        slides = [j for j in joints if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
        pitch = [j for j in joints if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        level = [j for j in slides if abs(world[j] @ up) <= TOL]
        vertical = [j for j in slides if abs(abs(world[j] @ up) - 1) <= TOL]
        if len(level) == 1 and len(vertical) == 1 and len(pitch) == 1:
            x, h = level[0], pitch[0]
            if abs(world[h] @ up) <= TOL and abs(world[h] @ world[x]) <= TOL:
                return x, vertical[0], h
    return None


def _rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, v, quat)
    return out


def _links(model: mujoco.MjModel, data: mujoco.MjData, js: int, hinge: str | None, source: str, named: bool):
    """Return the hinges of the links the slide ``js`` carries, from the cart up: the one named ``hinge``, else
    those whose load's centre of mass lies off their axis (a chain's in one line of bodies; ``named``: the
    slider was named, which a chain refuses)."""
    cart = model.jnt_bodyid[js]
    below = subtree(model, cart)
    hinges = [
        j
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_bodyid[j] in below[1:]
    ]
    if hinge is not None:
        where = f"under the slide {quoted(model, JOINT, js)}"
        return [_pick(model, "hinge", hinges, hinge, "--hinge", source, where)]
    hinges = [j for j in hinges if arm(model, data, j)[1] > TOL]
    if not hinges:
        _refuse_no_pendulum(model, data, js, source)
        _pick(model, "hinge", hinges, None, "--hinge", source)  # no joint but the slide: "no hinge joint found"
    _refuse_several_pendulums(model, hinges, source, named)
    hinges.sort(key=lambda j: len(subtree(model, int(model.jnt_bodyid[j]))), reverse=True)
    for low, high in zip(hinges, hinges[1:]):
        if model.jnt_bodyid[high] not in subtree(model, int(model.jnt_bodyid[low]))[1:]:
            raise ModelError(
                f"{source}: {quoted(model, JOINT, high)} is not on the chain above {quoted(model, JOINT, low)}: "
                f"the hinges under the cart must form one line of links"
            )
    return hinges


def _refuse_several_pendulums(model: mujoco.MjModel, hinges: list[int], source: str, named: bool) -> None:
    """Refuse several pendulums side by side on the cart (choosing one hinge would leave the rest free, so --hinge
    is no answer), and a chain when the slider is named (a chain is taken whole)."""
    if len(hinges) < 2:
        return
    names = ", ".join(label(model, JOINT, j) for j in hinges)
    chain = any(model.jnt_bodyid[j] in subtree(model, model.jnt_bodyid[k]) for j in hinges for k in hinges if k != j)
    if not chain:
        raise ModelError(
            f"{source}: the cart carries {len(hinges)} pendulums side by side ({names}); only a single pendulum "
            f"on a cart is modelled"
        )
    if named:
        raise ChainError(
            f"{source}: the cart carries a chain of {len(hinges)} hinges ({names}); a chain is modelled whole "
            f"(invpend_mj.model.chain): leave out --slider and --hinge"
        )


def _refuse_free_joint(model: mujoco.MjModel, source: str) -> None:
    """Refuse a body on a free joint, naming it and what a free airframe is written with (its pitch would be a
    quaternion's, which neither the runs' states nor the linearisation read)."""
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if free:
        raise ModelError(
            f"{source}: {quoted(model, JOINT, free[0])} is a free joint: a free airframe is modelled with a level "
            f"slide, a slide along gravity and a hinge across both on its body (as vectored_nozzle_aircraft_free), "
            f"a cart-pendulum with one slide joint and a hinge under it"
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
