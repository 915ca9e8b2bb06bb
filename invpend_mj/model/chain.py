"""A chain of N >= 1 pendulum links on a cart, as ``extract.find_chain`` finds it in an MJCF: a single pendulum is a
chain of one link (its linear model: invpend_mj.linear.analytic; a chain's: invpend_mj.linear.lagrangian).

Coordinates: x the cart along the slide axis; theta_k the k-th hinge's angle relative to the link
below it (MuJoCo's own qpos, less its upright value), positive toward +x, so theta1 is the first
link's absolute angle and phi_k = theta1 + ... + theta_k the k-th link's. State order
(x, theta1 .. thetaN, x_dot, theta1_dot .. thetaN_dot); input u, the force on the cart, N; a single
pendulum's states are (x, theta, x_dot, theta_dot).

Link k (the rigid bodies between hinge k and hinge k+1): mass m_k, centre of mass c_k from its hinge,
inertia I_k about its centre of mass about the hinge axis, length L_k to the next hinge (0 for the top link),
hinge damping d_k and armature a_k. Units and signs: invpend_mj.conventions.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from invpend_mj.conventions import STATES
from invpend_mj.errors import ChainError
from invpend_mj.model.upright import arm
from invpend_mj.params import PlantParams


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

    ``x_ref`` is the slide's qpos0 (its ``ref``: x = qpos - x_ref), ``theta_refs`` each hinge's qpos at the upright
    equilibrium (a chain's stand there at qpos0; a single pendulum's is found wherever qpos0 puts it:
    invpend_mj.model.upright), ``equilibrium_offsets`` theta_refs less the hinges' qpos0 (rad).
    ``actuator`` and ``actuator_id`` are the one force actuator on the slide (its label and id; None if there is
    none), ``force_per_ctrl`` its N on the cart per unit ctrl (gain times gear) and ``force_range`` the (min, max)
    force that reaches the cart, N: the tightest of its ctrlrange (times gain and gear), its forcerange (times gear)
    and the slide's actuatorfrcrange (None if unlimited).
    ``M`` is the mass moving with the cart alone (its slide armature included), ``b`` the slide's damping,
    ``g`` gravity's magnitude and ``g_along`` its component along the rail (+x), m/s^2 (Gymnasium's double
    pendulum has 1e-5: the cart is then held at rest by a force, and qacc being affine in the force, A
    and B about that state are those about qpos0; a single pendulum's rail is level).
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
    equilibrium_offsets: tuple[float, ...]
    actuator: str | None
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
        if n == 1:
            return STATES
        angles = tuple(f"theta{k + 1}" for k in range(n))
        return ("x", *angles, "x_dot", *(f"{a}_dot" for a in angles))

    def single(self) -> Chain:
        """Return this chain if it is a single pendulum (one link), else raise ChainError naming its links."""
        if len(self.links) != 1:
            raise ChainError(
                f"{self.source}: the cart carries a chain of {len(self.links)} links ({', '.join(self.hinges)}) "
                f"where a single pendulum is asked for"
            )
        return self

    def _one(self) -> Link:
        return self.single().links[0]

    @property
    def params(self) -> PlantParams:
        """A single pendulum's parameters (doc 000 eqs (1)-(2)): its hinge's armature counts in I, the slide's in
        M (ChainError for a chain of several links)."""
        link = self._one()
        return PlantParams(M=self.M, m=link.m, l=link.c, I=link.I + link.armature, b=self.b, g=self.g, c=link.damping)

    @property
    def hinge(self) -> str:
        """A single pendulum's hinge label (ChainError for a chain)."""
        self._one()
        return self.hinges[0]

    @property
    def hinge_id(self) -> int:
        self._one()
        return self.hinge_ids[0]

    @property
    def theta_sign(self) -> float:
        """+1 or -1: theta = theta_sign * (qpos[hinge] - theta_ref) (hinge axis +y or -y for a +x slide)."""
        self._one()
        return self.signs[0]

    @property
    def theta_ref(self) -> float:
        self._one()
        return self.theta_refs[0]

    @property
    def equilibrium_offset(self) -> float:
        """theta_ref less the hinge's qpos0, rad: 0 when qpos0 is upright, pi for a pole that hangs there."""
        self._one()
        return self.equilibrium_offsets[0]


def subtree(model: mujoco.MjModel, body: int) -> list[int]:
    """Return the ids of ``body`` and all its descendants."""
    out = [body]
    for b in range(body + 1, model.nbody):
        if model.body_parentid[b] in out:
            out.append(b)
    return out


def inertia_about(model: mujoco.MjModel, data: mujoco.MjData, bodies, point: np.ndarray, axis: np.ndarray) -> float:
    """Return the moment of inertia of ``bodies`` about the line through ``point`` along the unit ``axis``, kg m^2."""
    inertia = 0.0
    for k in bodies:
        d = data.xipos[k] - point
        d_perp = d - (d @ axis) * axis
        R = data.ximat[k].reshape(3, 3)
        inertia += model.body_mass[k] * d_perp @ d_perp + axis @ R @ np.diag(model.body_inertia[k]) @ R.T @ axis
    return float(inertia)


def axis_of(data: mujoco.MjData, j: int) -> np.ndarray:
    """Return joint ``j``'s unit axis in the world."""
    return data.xaxis[j] / np.linalg.norm(data.xaxis[j])


def load(model: mujoco.MjModel, data: mujoco.MjData, hinges: list[int], k: int):
    """Return link ``k``'s bodies (from hinge k's up to hinge k+1's; the top link: its whole subtree), mass and centre
    of mass (the top link's as MuJoCo sums its subtree, as a single pendulum's)."""
    body = int(model.jnt_bodyid[hinges[k]])
    if k + 1 == len(hinges):
        return subtree(model, body), float(model.body_subtreemass[body]), data.subtree_com[body]
    nxt = int(model.jnt_bodyid[hinges[k + 1]])
    above = subtree(model, nxt)
    mass, upper = model.body_subtreemass[body], model.body_subtreemass[nxt]
    m = float(mass - upper)
    return (
        [b for b in subtree(model, body) if b not in above],
        m,
        (mass * data.subtree_com[body] - upper * data.subtree_com[nxt]) / m,
    )


def off_axis(data: mujoco.MjData, j: int, point: np.ndarray) -> np.ndarray:
    """Return the vector from hinge ``j``'s axis to ``point``, perpendicular to the axis."""
    axis, r = axis_of(data, j), point - data.xanchor[j]
    return r - (r @ axis) * axis


def link_of(model: mujoco.MjModel, data: mujoco.MjData, hinges: list[int], k: int) -> Link:
    """Return link ``k`` (module docstring of invpend_mj.model.chain); the top link's length is 0."""
    j = hinges[k]
    bodies, m, com = load(model, data, hinges, k)
    top = k + 1 == len(hinges)
    dof = int(model.jnt_dofadr[j])
    return Link(
        m=m,
        c=arm(model, data, j)[1] if top else float(np.linalg.norm(off_axis(data, j, com))),
        I=inertia_about(model, data, bodies, com, axis_of(data, j)),
        L=0.0 if top else float(np.linalg.norm(off_axis(data, j, data.xanchor[hinges[k + 1]]))),
        damping=float(model.dof_damping[dof]),
        armature=float(model.dof_armature[dof]),
    )
