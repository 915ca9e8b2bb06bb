"""A chain of N >= 1 pendulum links on a cart: finding it in an MJCF and its links' parameters (its
linear model: invpend_mj.linear.lagrangian).

Coordinates: x the cart along the slide axis; theta_k the k-th hinge's angle relative to the link
below it (MuJoCo's own qpos, less its upright value), positive toward +x, so theta1 is the first
link's absolute angle and phi_k = theta1 + ... + theta_k the k-th link's. State order
(x, theta1 .. thetaN, x_dot, theta1_dot .. thetaN_dot); input u, the force on the cart, N.

Link k (the rigid bodies between hinge k and hinge k+1): mass m_k, centre of mass c_k from its hinge,
inertia I_k about its centre of mass about the hinge axis, length L_k to the next hinge, hinge
damping d_k and armature a_k. About upright, with a_ik = L_k (k < i), c_k (k = i), 0 (k > i).
Links must be straight and upright at qpos0: each link's centre of mass and the next hinge on the
vertical through its hinge. Units and signs: invpend_mj.conventions.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from invpend_mj.errors import ModelError
from invpend_mj.model.actuators import slide_actuator
from invpend_mj.model.extract import check_joint, inertia_about, subtree
from invpend_mj.model.names import JOINT, label, quoted
from invpend_mj.model.upright import check_at_rest, check_contacts

_TOL = 1e-9


@dataclass(frozen=True)
class Link:
    """One link of the chain, SI units (module docstring)."""

    m: float
    c: float
    I: float
    L: float
    damping: float
    armature: float

    def as_dict(self) -> dict[str, float]:
        return {
            "m_kg": self.m,
            "c_m": self.c,
            "I_kgm2": self.I,
            "L_m": self.L,
            "damping_Nmsprad": self.damping,
            "armature_kgm2": self.armature,
        }


@dataclass(frozen=True)
class Chain:
    """A chain of links on a cart: its joints (labels and ids, theta's sign per hinge) and parameters.

    ``x_ref`` and ``theta_refs`` are the joints' qpos0 (upright), ``actuator_id``, ``force_per_ctrl`` and
    ``force_range`` the cart's force actuator as for a single pendulum (``extract.CartPole``).
    ``M`` is the mass moving with the cart alone (its slide armature included), ``b`` the slide's damping,
    ``g`` gravity's magnitude and ``g_along`` its component along the rail (+x), m/s^2 (Gymnasium's double
    pendulum has 1e-5: the cart is then held at rest by a force, and qacc being affine in the force, A
    and B about that state are those about qpos0).
    """

    source: str
    slider: str
    hinges: tuple[str, ...]
    slider_id: int
    hinge_ids: tuple[int, ...]
    signs: tuple[float, ...]
    M: float
    b: float
    g: float
    g_along: float
    links: tuple[Link, ...]
    x_ref: float
    theta_refs: tuple[float, ...]
    actuator_id: int | None
    force_per_ctrl: float | None
    force_range: tuple[float, float] | None

    @property
    def holding_force(self) -> float:
        """Return the force on the cart, N along +x, that holds the chain at rest upright against g_along."""
        return -(self.M + sum(link.m for link in self.links)) * self.g_along

    @property
    def joints(self) -> list[int]:
        """The joint ids of the states' coordinates: the slide, then the hinges from the cart up."""
        return [self.slider_id, *self.hinge_ids]

    @property
    def states(self) -> tuple[str, ...]:
        n = len(self.links)
        angles = tuple(f"theta{k + 1}" for k in range(n))
        return ("x", *angles, "x_dot", *(f"{a}_dot" for a in angles))


def find_chain(model: mujoco.MjModel, source: str) -> Chain:
    """Find the cart (the only slide joint) and the chain of hinges under it, and extract the links.

    Raises ModelError naming the file and what makes it no chain: not one slide, hinges not in one
    line of bodies, axes not parallel and horizontal across the track, links not straight upright; and
    what the analytic model lacks, as for a single pendulum (``extract.check_joint``, contacts,
    gravcomp, an actuator that is no force actuator or drives a hinge).
    """
    slides = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE]
    if len(slides) != 1:
        raise ModelError(f"{source}: {len(slides)} slide joints; a chain on a cart needs exactly one")
    js = slides[0]
    cart = int(model.jnt_bodyid[js])
    hinges = [
        j
        for j in range(model.njnt)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and model.jnt_bodyid[j] in subtree(model, cart)[1:]
    ]
    hinges.sort(key=lambda j: len(subtree(model, int(model.jnt_bodyid[j]))), reverse=True)
    for below, above in zip(hinges, hinges[1:]):
        if model.jnt_bodyid[above] not in subtree(model, int(model.jnt_bodyid[below]))[1:]:
            raise ModelError(
                f"{source}: {quoted(model, JOINT, above)} is not on the chain above {quoted(model, JOINT, below)}: "
                f"the hinges under the cart must form one line of links"
            )
    if not hinges:
        raise ModelError(f"{source}: no hinge under the slide {quoted(model, JOINT, js)}")
    others = [j for j in range(model.njnt) if j != js and j not in hinges]
    if others:
        raise ModelError(f"{source}: {_not_a_link(model, others[0], js)}")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    g = model.opt.gravity
    up = -g / np.linalg.norm(g)
    a_s = data.xaxis[js] / np.linalg.norm(data.xaxis[js])
    links, signs = [], []
    for k, j in enumerate(hinges):
        axis = data.xaxis[j] / np.linalg.norm(data.xaxis[j])
        if abs(axis @ a_s) > _TOL or abs(axis @ up) > _TOL:
            raise ModelError(
                f"{source}: link {k + 1} ({quoted(model, JOINT, j)}): axis {np.round(axis, 6).tolist()} is not "
                f"horizontal across the track: expected an axis perpendicular to the slide's "
                f"{np.round(a_s, 6).tolist()} and to gravity"
            )
        body = int(model.jnt_bodyid[j])
        nxt = int(model.jnt_bodyid[hinges[k + 1]]) if k + 1 < len(hinges) else None
        bodies = [b for b in subtree(model, body) if nxt is None or b not in subtree(model, nxt)]
        m = float(model.body_mass[bodies].sum())
        com = (model.body_mass[bodies][:, None] * data.xipos[bodies]).sum(axis=0) / m
        anchor = data.xanchor[j]
        tip = data.xanchor[hinges[k + 1]] if nxt is not None else anchor
        for what, point in (("centre of mass", com), ("next hinge", tip)):
            r = point - anchor
            r = r - (r @ axis) * axis
            if np.linalg.norm(r - (r @ up) * up) > 1e-6 * max(1.0, float(np.linalg.norm(r))) or r @ up < -_TOL:
                raise ModelError(
                    f"{source}: link {k + 1} ({quoted(model, JOINT, j)}): its {what} is not straight above its "
                    f"hinge at qpos0; a chain's links must stand straight upright there"
                )
        inertia = inertia_about(model, data, bodies, com, axis)
        dof = int(model.jnt_dofadr[j])
        links.append(
            Link(
                m=m,
                c=float((com - anchor) @ up),
                I=float(inertia),
                L=float((tip - anchor) @ up),
                damping=float(model.dof_damping[dof]),
                armature=float(model.dof_armature[dof]),
            )
        )
        signs.append(float(np.sign(np.cross(axis, up) @ a_s)))
    for j in (js, *hinges):
        check_joint(model, j, float(model.qpos0[model.jnt_qposadr[j]]), source)
    carried = subtree(model, cart)
    if np.any(model.body_gravcomp[carried] != 0):
        raise ModelError(f"{source}: gravcomp is set on a body of the cart and its chain; remove it")
    check_contacts(model, hinges[0], float(model.qpos0[model.jnt_qposadr[hinges[0]]]), carried, source)
    actuator, per_ctrl, force_range = slide_actuator(model, data, js, hinges, source)
    check_at_rest(model, js, hinges, [float(model.qpos0[model.jnt_qposadr[j]]) for j in hinges], source)
    sdof = int(model.jnt_dofadr[js])
    return Chain(
        source=source,
        slider=label(model, JOINT, js),
        hinges=tuple(label(model, JOINT, j) for j in hinges),
        slider_id=int(js),
        hinge_ids=tuple(int(j) for j in hinges),
        signs=tuple(signs),
        M=float(model.body_subtreemass[cart] - sum(link.m for link in links) + model.dof_armature[sdof]),
        b=float(model.dof_damping[sdof]),
        g=float(np.linalg.norm(g)),
        g_along=float(g @ a_s),
        links=tuple(links),
        x_ref=float(model.qpos0[model.jnt_qposadr[js]]),
        theta_refs=tuple(float(model.qpos0[model.jnt_qposadr[j]]) for j in hinges),
        actuator_id=actuator,
        force_per_ctrl=per_ctrl,
        force_range=force_range,
    )


def _not_a_link(model: mujoco.MjModel, j: int, js: int) -> str:
    """Say why joint ``j`` is neither the cart's slide ``js`` nor a link's hinge, and what a chain expects."""
    name, body = quoted(model, JOINT, j), int(model.jnt_bodyid[j])
    kinds = {int(mujoco.mjtJoint.mjJNT_BALL): "a ball joint", int(mujoco.mjtJoint.mjJNT_FREE): "a free joint"}
    if int(model.jnt_type[j]) in kinds:
        return f'{name} is {kinds[int(model.jnt_type[j])]}: a chain\'s links turn on hinges (type="hinge")'
    if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
        return f"{name} is a second slide: a chain on a cart has one slide, {quoted(model, JOINT, js)}"
    if body == model.jnt_bodyid[js]:
        return f"{name} is on the cart's own body: a link's hinge must be on a body below the cart"
    return f"{name} is not under the slide {quoted(model, JOINT, js)}: each hinge must be on a body the cart carries"
