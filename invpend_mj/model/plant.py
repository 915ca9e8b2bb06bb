"""A MuJoCo cart-pendulum ready to run closed loop: where its states live and how a force reaches it.

A :class:`Plant` reads the canonical states (invpend_mj.conventions) out of ``qpos``/``qvel``
rows and turns the law's force u (N, along +x) into actuator controls, for one ``MjData``
(1-D rows) or a ``mujoco.batch.Batch`` (2-D rows) alike, with the same floating-point
operations in the same order, so batched and one-by-one runs agree bit for bit.

Two drives (the force allocation: invpend_mj.model.allocation).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from invpend_mj.conventions import STATES
from invpend_mj.errors import InputError, ModelError
from invpend_mj.model import bundled
from invpend_mj.model.allocation import allocate, nozzle_setpoint
from invpend_mj.model.chain import Chain
from invpend_mj.model.extract import find_chain, free_airframe
from invpend_mj.model.names import JOINT, label
from invpend_mj.model.upright import equilibrium_key


@dataclass(frozen=True)
class Slide:
    """Where MuJoCo's limit on the cart's slide acts: as its constraint code, once qpos - lo < margin or
    hi - qpos < margin (``lo``, ``hi``: the joint's range in qpos, m; +-inf unlimited), ``ref`` the slide's qpos0
    (x = qpos - ref). The analytic model has no such limit, so a run stops there ("end-stop")."""

    lo: float = -math.inf
    hi: float = math.inf
    margin: float = 0.0
    ref: float = 0.0

    @property
    def limited(self) -> bool:
        return math.isfinite(self.lo) or math.isfinite(self.hi)

    def reached(self, q):
        """Whether the limit acts at the slide's qpos ``q`` (a float, or an array over simulations: elementwise)."""
        return (q - self.lo < self.margin) | (self.hi - q < self.margin)


@dataclass(frozen=True)
class Plant:
    """A compiled model with the addresses and limits a closed-loop run needs.

    Attributes
    ----------
    source : str
        Model name or file, for messages.
    model : mujoco.MjModel
        The compiled model.
    slider : str
        Label of the joint of x (a name, or "joint #i" for an unnamed one).
    hinges : tuple of str
        Labels of the hinges of theta: the pendulum's, or a chain's from the cart up (invpend_mj.model.chain).
    theta_signs : tuple of float
        theta_k = theta_signs[k] * (qpos[hinge k] - theta_refs[k]).
    x_ref : float
        The slide's qpos0 (its MJCF ``ref``): x = qpos[slider] - x_ref, m.
    theta_refs : tuple of float
        Each hinge's qpos at the upright equilibrium (``chain.Chain.theta_refs``; qpos0 for a
        chain and for the free airframe), rad.
    qpos_x, dof_x : int
        qpos and dof addresses of the slide.
    qpos_thetas, dof_thetas : tuple of int
        qpos and dof addresses of the hinges.
    cart_body, pendulum_body : int
        Body ids of the cart and of the pendulum (the top link's for a chain): where the pushes act.
    key : int or None
        Keyframe id every run starts from (the aircraft's "hover": thrust = weight).
    drive : str
        "force" or "nozzle" (see the module docstring).
    actuator : int
        Id of the actuator the law writes (the cart motor or the nozzle pid).
    force_per_ctrl : float
        Force drive: N on the cart per unit ctrl. Nozzle drive: 0.
    force_range : tuple of float
        (min, max) force the actuator can put on the cart, N: the tightest of its ctrlrange,
        forcerange and the slide's actuatorfrcrange (+-inf where unlimited); the nozzle's
        +-T sin(nozzle_limit).
    thrust : float
        Nozzle drive: thrust T at the keyframe, N. Force drive: 0.
    nozzle_limit : float
        Nozzle drive: setpoint limit from the nozzle's ctrlrange, rad. Force drive: 0.
    slewmax : float
        Nozzle drive: the engine-side setpoint rate limit, rad/s (0: none).
    theta_limit : float
        The hinges' range less its margin from the upright, rad (where MuJoCo's limit starts to act: the
        nearest of any; pi if unlimited); a run stops as "fell" within 1 deg of it.
    xml : str
        MJCF text of the compiled model, switches applied (attached to every log).
    chain : Chain or None
        The cart and its links as ``extract.find_chain`` found them (found once, here, and handed on to whatever
        needs the links' parameters); None for a free airframe (``extract.free_airframe``).
    """

    source: str
    model: mujoco.MjModel
    slider: str
    hinges: tuple[str, ...]
    theta_signs: tuple[float, ...]
    x_ref: float
    theta_refs: tuple[float, ...]
    qpos_x: int
    qpos_thetas: tuple[int, ...]
    dof_x: int
    dof_thetas: tuple[int, ...]
    cart_body: int
    pendulum_body: int
    key: int | None
    drive: str
    actuator: int
    force_per_ctrl: float
    force_range: tuple[float, float]
    thrust: float
    nozzle_limit: float
    slewmax: float
    theta_limit: float
    xml: str
    chain: Chain | None

    @property
    def state_names(self) -> tuple[str, ...]:
        """The states a run reads, in order (invpend_mj.conventions): STATES, or a chain's."""
        if len(self.hinges) == 1:
            return STATES
        angles = tuple(f"theta{k + 1}" for k in range(len(self.hinges)))
        return ("x", *angles, "x_dot", *(f"{a}_dot" for a in angles))

    @property
    def angle(self) -> str:
        """The name of the first (or only) link's angle: "theta", or a chain's "theta1"."""
        return self.state_names[1]

    @property
    def force_limit(self) -> float:
        """Largest |u| the actuator can put on the cart in both directions, N (inf if unlimited)."""
        return min(-self.force_range[0], self.force_range[1])

    @property
    def slide(self) -> Slide:
        """The slide's range and margin, where MuJoCo's limit on it acts (a run stops there: "end-stop")."""
        j = int(self.model.dof_jntid[self.dof_x])
        if not self.model.jnt_limited[j]:
            return Slide(ref=self.x_ref)
        lo, hi = map(float, self.model.jnt_range[j])
        return Slide(lo, hi, float(self.model.jnt_margin[j]), self.x_ref)

    @property
    def x_range(self) -> tuple[float, float]:
        """The cart's positions, m (x = qpos - x_ref): the slide's range, (-inf, inf) where it has none."""
        s = self.slide
        return (s.lo - s.ref, s.hi - s.ref)

    @property
    def nozzle_qpos(self) -> int:
        """qpos address of the nozzle joint (nozzle drive only)."""
        return int(self.model.jnt_qposadr[self.model.actuator_trnid[self.actuator, 0]])

    @property
    def fall_limit(self) -> float:
        """|theta| at which a run stops as "fell": theta_limit (range less margin) less 1 deg, rad."""
        return self.theta_limit - math.radians(1.0)

    def reader(self) -> Callable[[list, list], tuple]:
        """Return states(q, v): the states (``state_names``) of qpos and qvel as lists (a run's loop), or of a
        batch's qpos and qvel transposed (one row per coordinate: each state an array over the simulations, the
        same operations on each entry; qvel's are views of its rows)."""
        ix, vx, xr = self.qpos_x, self.dof_x, self.x_ref
        if len(self.hinges) == 1:  # the single pendulum's loop, as fast as written out
            (ith,), (vth,), (sgn,), (thr,) = self.qpos_thetas, self.dof_thetas, self.theta_signs, self.theta_refs
            return lambda q, v: (q[ix] - xr, sgn * (q[ith] - thr), v[vx], sgn * v[vth])
        angles = tuple(zip(self.qpos_thetas, self.theta_signs, self.theta_refs))  # resolved once, not per step
        rates = tuple(zip(self.dof_thetas, self.theta_signs))
        return lambda q, v: (
            q[ix] - xr,
            *(sgn * (q[i] - ref) for i, sgn, ref in angles),
            v[vx],
            *(sgn * v[d] for d, sgn in rates),
        )

    def angles_after(self) -> Callable[[np.ndarray], float]:
        """Return f(qpos array) -> the angle a stop rule tests (``steps.stop_reason``): the pendulum's theta,
        or a chain's link angle of largest magnitude (nan if any is not finite), rad."""
        if len(self.hinges) == 1:
            (ith,), (sgn,), (thr,) = self.qpos_thetas, self.theta_signs, self.theta_refs
            return lambda qpos: sgn * (qpos.item(ith) - thr)
        hinges = tuple(zip(self.qpos_thetas, self.theta_signs, self.theta_refs))

        def worst(qpos: np.ndarray) -> float:
            a = [sgn * (qpos.item(i) - ref) for i, sgn, ref in hinges]
            return next((v for v in a if not math.isfinite(v)), max(a, key=abs))

        return worst

    def ctrl(self, u):
        """Return the actuator control for force ``u`` (N along +x; float or array): :func:`allocate`."""
        return allocate(u, self.drive, self.force_per_ctrl, self.thrust, self.nozzle_limit)

    def allocation(self):
        """Return ctrl(u) for one float u at a time (a run's loop): the numbers of :meth:`ctrl`, with a
        scratch array of its own for the nozzle's arcsin."""
        if self.drive == "force":
            per_ctrl = self.force_per_ctrl
            return lambda u: u / per_ctrl
        thrust, limit, scratch = self.thrust, self.nozzle_limit, np.empty(1)
        return lambda u: nozzle_setpoint(u, thrust, limit, scratch)

    def reset(self, data: mujoco.MjData) -> None:
        """Reset ``data`` to the equilibrium every run starts from (the keyframe, else qpos0), the
        pendulum upright (``theta_refs``)."""
        if self.key is None:
            mujoco.mj_resetData(self.model, data)
        else:
            mujoco.mj_resetDataKeyframe(self.model, data, self.key)
        data.qpos[:] = self.upright_qpos

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray, state) -> None:
        """Write ``state`` (``state_names`` order, SI units, from the start equilibrium) into qpos and qvel: one
        MjData's (a state vector) or a batch's (rows nsim x nq and nsim x nv, a state per row), the one state
        writer of single and batched runs. The rows become the start equilibrium (``upright_qpos``; the
        keyframe's qvel, else 0) plus x and x_dot on the slide and each angle and rate times its hinge's sign."""
        state = np.asarray(state, dtype=float)
        nh = len(self.hinges)
        qpos[...] = self.upright_qpos
        qvel[...] = 0.0 if self.key is None else self.model.key_qvel[self.key]
        qpos[..., self.qpos_x] += state[..., 0]
        qvel[..., self.dof_x] += state[..., nh + 1]
        for k, (iq, iv, sgn) in enumerate(zip(self.qpos_thetas, self.dof_thetas, self.theta_signs)):
            qpos[..., iq] += sgn * state[..., 1 + k]
            qvel[..., iv] += sgn * state[..., nh + 2 + k]

    @property
    def upright_qpos(self) -> np.ndarray:
        """Return the qpos every run starts from: the keyframe's (else qpos0), the hinges at ``theta_refs``."""
        qpos = (self.model.qpos0 if self.key is None else self.model.key_qpos[self.key]).copy()
        qpos[list(self.qpos_thetas)] = self.theta_refs
        return qpos

    @property
    def equilibrium_offset_deg(self) -> float | list[float]:
        """The upright equilibrium's hinge angle less the hinge's qpos0, deg (0 when qpos0 is upright); a list,
        one per hinge, for a chain (zeros: a chain stands upright at qpos0)."""
        offsets = [math.degrees(r - float(self.model.qpos0[i])) for r, i in zip(self.theta_refs, self.qpos_thetas)]
        return offsets[0] if len(offsets) == 1 else offsets


def load_plant(
    model: str,
    *,
    nozzle: str = "servo",
    limits: str = "position_rate",
    timestep: float | None = None,
    rate_limiter: str = "native",
    slider: str | None = None,
    hinge: str | None = None,
) -> Plant:
    """Load a bundled model or MJCF file as a Plant (switches as in :func:`bundled.load`)."""
    mj, xml = bundled.load(model, nozzle=nozzle, limits=limits, timestep=timestep, rate_limiter=rate_limiter)
    return plant_from_model(mj, model, xml, slider=slider, hinge=hinge)


def plant_from_model(
    mj: mujoco.MjModel,
    source: str,
    xml: str,
    *,
    slider: str | None = None,
    hinge: str | None = None,
    chain: Chain | None = None,
) -> Plant:
    """Return the Plant of a compiled model and its MJCF text (see :func:`load_plant`): a chain of links on a cart,
    one link a single pendulum (``extract.find_chain``, or ``chain`` where the caller found it already), or a free
    airframe (``extract.free_airframe``: its CG x and pitch, when neither joint is named)."""
    key_name = equilibrium_key(mj)
    key = None if key_name is None else mj.key(key_name).id
    nozzle = nozzle_actuator(mj)
    airframe = free_airframe(mj) if chain is None and slider is None and hinge is None else None
    if chain is None and airframe is None:
        chain = find_chain(mj, str(source), slider=slider, hinge=hinge)
    hinge_ids: tuple[int, ...]
    signs: tuple[float, ...]
    theta_refs: tuple[float, ...]
    if chain is None:
        js, _, jh = airframe  # type: ignore[misc]
        hinge_ids, signs, theta_refs = (jh,), (1.0,), (float(mj.qpos0[mj.jnt_qposadr[jh]]),)
        actuator, per_ctrl, force_range = None, None, None
    else:
        js, hinge_ids, signs, theta_refs = chain.slider_id, chain.hinge_ids, chain.signs, chain.theta_refs
        actuator, per_ctrl, force_range = chain.actuator_id, chain.force_per_ctrl, chain.force_range
    slider_label = label(mj, JOINT, js)
    limits = [
        float(min(ref - mj.jnt_range[j][0], mj.jnt_range[j][1] - ref) - mj.jnt_margin[j])
        if mj.jnt_limited[j]
        else math.pi
        for j, ref in zip(hinge_ids, theta_refs)
    ]
    common = dict(
        source=str(source),
        model=mj,
        slider=slider_label,
        hinges=tuple(label(mj, JOINT, j) for j in hinge_ids),
        theta_signs=tuple(signs),
        x_ref=float(mj.qpos0[mj.jnt_qposadr[js]]),
        theta_refs=tuple(theta_refs),
        qpos_x=int(mj.jnt_qposadr[js]),
        qpos_thetas=tuple(int(mj.jnt_qposadr[j]) for j in hinge_ids),
        dof_x=int(mj.jnt_dofadr[js]),
        dof_thetas=tuple(int(mj.jnt_dofadr[j]) for j in hinge_ids),
        cart_body=int(mj.jnt_bodyid[js]),
        pendulum_body=int(mj.jnt_bodyid[hinge_ids[-1]]),
        key=key,
        theta_limit=min(limits),
        xml=xml,
        chain=chain,
    )
    if nozzle is not None:
        thrust = keyframe_thrust(mj, key, source)
        lo, hi = mj.actuator_ctrlrange[nozzle]
        limit = thrust * math.sin(min(-lo, hi))
        return Plant(
            **common,
            drive="nozzle",
            actuator=nozzle,
            force_per_ctrl=0.0,
            force_range=(-limit, limit),
            thrust=thrust,
            nozzle_limit=float(min(-lo, hi)),
            slewmax=bundled.pid_parameters(mj, nozzle, xml)[2],
        )
    if actuator is None:
        raise ModelError(
            f"{source}: no force actuator drives the slide joint '{slider_label}'; a closed-loop "
            f'run needs one (a <motor joint="{slider_label}"/> with a ctrlrange)'
        )
    return Plant(
        **common,
        drive="force",
        actuator=actuator,
        force_per_ctrl=float(per_ctrl or 0.0),  # an actuator found has a non-zero gain (actuators.py)
        force_range=force_range or (-math.inf, math.inf),
        thrust=0.0,
        nozzle_limit=0.0,
        slewmax=0.0,
    )


def check_initial_angle(plant: Plant, theta0: float, k: int = 0) -> None:
    """Raise InputError if |theta0| (rad), link ``k``'s initial angle, is at or past the angle where a run
    counts as fallen."""
    if not math.isfinite(theta0) or abs(theta0) >= plant.fall_limit:
        raise InputError(
            f"initial angle {math.degrees(theta0):g} deg: expected |theta0| < "
            f"{math.degrees(plant.fall_limit):g} deg ({plant.source}: hinge "
            f"'{plant.hinges[k]}' range +-{math.degrees(plant.theta_limit):g} deg less 1 deg)"
        )


def same_model(a: mujoco.MjModel, b: mujoco.MjModel) -> bool:
    """Whether two compiled models are the same model (MuJoCo's binary files of the two are equal byte for byte)."""
    size = mujoco.mj_sizeModel(a)
    if size != mujoco.mj_sizeModel(b):
        return False
    buffers = [np.empty(size, np.uint8) for _ in range(2)]
    for model, buffer in zip((a, b), buffers):
        mujoco.mj_saveModel(model, None, buffer)
    return bool(np.array_equal(buffers[0], buffers[1]))


def nozzle_actuator(mj: mujoco.MjModel) -> int | None:
    """Return the id of doc 000's nozzle (an actuator named "nozzle": the native pid or the pid plugin), or None."""
    for i in range(mj.nu):
        if mj.actuator(i).name == "nozzle" and (
            mj.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_PID or mj.actuator_plugin[i] >= 0
        ):
            return i
    return None


def keyframe_thrust(mj: mujoco.MjModel, key: int | None, source: str) -> float:
    """Return the thrust T at keyframe ``key`` (doc 000's "hover": T = weight), N."""
    if key is None or mj.nu < 2:
        raise ModelError(f"{source}: a nozzle model needs a 'thrust' actuator and a 'hover' keyframe")
    return float(mj.key_ctrl[key, mj.actuator("thrust").id])
