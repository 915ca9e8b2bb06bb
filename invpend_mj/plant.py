"""A MuJoCo cart-pendulum ready to run closed loop: where its states live and how a force reaches it.

A :class:`Plant` reads the canonical states (invpend_mj.conventions) out of ``qpos``/``qvel``
rows and turns the law's force u (N, along +x) into actuator controls, for one ``MjData``
(1-D rows) or a ``mujoco.batch.Batch`` (2-D rows) alike, with the same floating-point
operations in the same order, so batched and one-by-one runs agree bit for bit.

Two drives:

* ``"force"``: a motor on the cart's slide joint; ctrl = u / (force per ctrl), clamped by
  MuJoCo to its ctrlrange.
* ``"nozzle"``: doc 000's vectored nozzle. The lateral force Z = u is allocated to the nozzle
  setpoint phi = asin(Z / T) (:func:`nozzle_setpoint`), clipped to the actuator's ctrlrange;
  the engine's pid element rate-limits it (its ``act``) and its servo moves the nozzle, so the
  force that reaches the carriage is T sin(phi) of the nozzle's actual angle.

:func:`allocate` is that allocation for one plant or, with arrays of the plants' numbers, for
each simulation of a batch of model variants (each with its own thrust or gear).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from . import bundled
from .documents import doc000
from .errors import InputError, ModelError
from .extract import find_cartpole
from .linearize import equilibrium_key


@dataclass(frozen=True)
class Plant:
    """A compiled model with the addresses and limits a closed-loop run needs.

    Attributes
    ----------
    source : str
        Model name or file, for messages.
    model : mujoco.MjModel
        The compiled model.
    slider, hinge : str
        Labels of the joints of x and theta (a name, or "joint #i" for an unnamed one).
    theta_sign : float
        theta = theta_sign * (qpos[hinge] - theta_ref).
    x_ref, theta_ref : float
        The slide's qpos0 (its MJCF ``ref``): x = qpos[slider] - x_ref, m; the hinge's qpos at the
        upright equilibrium (``extract.CartPole.theta_ref``; qpos0 for the free airframe), rad.
    qpos_x, qpos_theta, dof_x, dof_theta : int
        qpos and dof addresses of the two joints.
    cart_body, pendulum_body : int
        Body ids of the cart and of the pendulum (the hinge's body).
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
        The hinge's range from the upright, rad (the nearer end; pi if unlimited); a run stops
        as "fell" within 1 deg of it.
    xml : str
        MJCF text of the compiled model, switches applied (attached to every log).
    """

    source: str
    model: mujoco.MjModel
    slider: str
    hinge: str
    theta_sign: float
    x_ref: float
    theta_ref: float
    qpos_x: int
    qpos_theta: int
    dof_x: int
    dof_theta: int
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

    @property
    def force_limit(self) -> float:
        """Largest |u| the actuator can put on the cart in both directions, N (inf if unlimited)."""
        return min(-self.force_range[0], self.force_range[1])

    @property
    def nozzle_qpos(self) -> int:
        """qpos address of the nozzle joint (nozzle drive only)."""
        return int(self.model.jnt_qposadr[self.model.actuator_trnid[self.actuator, 0]])

    @property
    def fall_limit(self) -> float:
        """|theta| at which a run stops as "fell": the hinge's range less 1 deg, rad."""
        return self.theta_limit - math.radians(1.0)

    def states(self, qpos, qvel) -> tuple:
        """Return (x, theta, x_dot, theta_dot) of qpos and qvel rows (1-D for MjData, 2-D for a batch)."""
        sgn = self.theta_sign
        if np.ndim(qpos) == 1:
            return (
                qpos[self.qpos_x] - self.x_ref,
                sgn * (qpos[self.qpos_theta] - self.theta_ref),
                qvel[self.dof_x],
                sgn * qvel[self.dof_theta],
            )
        return (
            qpos[:, self.qpos_x] - self.x_ref,
            sgn * (qpos[:, self.qpos_theta] - self.theta_ref),
            qvel[:, self.dof_x],
            sgn * qvel[:, self.dof_theta],
        )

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
        pendulum upright (``theta_ref``)."""
        if self.key is None:
            mujoco.mj_resetData(self.model, data)
        else:
            mujoco.mj_resetDataKeyframe(self.model, data, self.key)
        data.qpos[:] = self.upright_qpos

    @property
    def upright_qpos(self) -> np.ndarray:
        """Return the qpos every run starts from: the keyframe's (else qpos0), the hinge at ``theta_ref``."""
        qpos = (self.model.qpos0 if self.key is None else self.model.key_qpos[self.key]).copy()
        qpos[self.qpos_theta] = self.theta_ref
        return qpos

    @property
    def equilibrium_offset_deg(self) -> float:
        """The upright equilibrium's hinge angle less the hinge's qpos0, deg (0 when qpos0 is upright)."""
        return math.degrees(self.theta_ref - float(self.model.qpos0[self.qpos_theta]))


def nozzle_setpoint(Z, thrust, limit, scratch: np.ndarray | None = None):
    """Return the nozzle angle setpoint phi = asin(Z/T), rad, clipped to +-limit (doc 000 eq (5)).

    Z: lateral force, N, along +x (a float or an array); T: thrust, N (a float or an array of
    the same shape). The engine enforces the rate limit (models/vectored_nozzle_aircraft.xml);
    |Z| >= T sin(limit) saturates. A float goes through a 1-element array: numpy's array arcsin
    can differ from its scalar one in the last bit, and batched runs (arrays) must equal
    one-by-one runs bit for bit; ``scratch`` is that array, reused by a caller that allocates often
    (a run's loop, :meth:`Plant.allocation`).
    """
    if isinstance(Z, (int, float)):  # min/max select exactly as np.clip does
        one = np.empty(1) if scratch is None else scratch
        one[0] = min(max(float(Z) / thrust, -1.0), 1.0)
        np.arcsin(one, out=one)
        return min(max(one.item(0), -limit), limit)
    return np.clip(np.arcsin(np.clip(np.asarray(Z, dtype=float) / thrust, -1.0, 1.0)), -limit, limit)


def allocate(u, drive: str, force_per_ctrl, thrust, nozzle_limit):
    """Return the actuator control for force ``u`` (N along +x) of a plant's ``drive``.

    "force": u / (N per ctrl); "nozzle": :func:`nozzle_setpoint` of u. The numbers are one
    plant's floats, or arrays with one entry per simulation of a batch.
    """
    if drive == "force":
        return u / force_per_ctrl
    return nozzle_setpoint(u, thrust, nozzle_limit)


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
    mj: mujoco.MjModel, source: str, xml: str, *, slider: str | None = None, hinge: str | None = None
) -> Plant:
    """Return the Plant of a compiled model and its MJCF text (see :func:`load_plant`)."""
    key_name = equilibrium_key(mj)
    key = None if key_name is None else mj.key(key_name).id
    nozzle = nozzle_actuator(mj)
    if source == doc000.FREE_MODEL and slider is None and hinge is None:  # the airframe's CG x and its pitch
        js, jh = (mj.joint(name).id for name in doc000.FREE_FLIGHT_JOINTS)
        labels, theta_sign = doc000.FREE_FLIGHT_JOINTS, 1.0
        actuator, per_ctrl, force_range, cart = None, None, None, None
    else:
        cart = find_cartpole(mj, str(source), slider=slider, hinge=hinge)
        js, jh, labels, theta_sign = cart.slider_id, cart.hinge_id, (cart.slider, cart.hinge), cart.theta_sign
        actuator, per_ctrl, force_range = cart.actuator_id, cart.force_per_ctrl, cart.force_range
    x_ref, theta_ref = (float(mj.qpos0[mj.jnt_qposadr[j]]) for j in (js, jh))
    if cart is not None:
        x_ref, theta_ref = cart.x_ref, cart.theta_ref
    lo, hi = mj.jnt_range[jh]
    theta_limit = float(min(theta_ref - lo, hi - theta_ref)) if mj.jnt_limited[jh] else math.pi
    common = dict(
        source=str(source),
        model=mj,
        slider=labels[0],
        hinge=labels[1],
        theta_sign=theta_sign,
        x_ref=x_ref,
        theta_ref=theta_ref,
        qpos_x=int(mj.jnt_qposadr[js]),
        qpos_theta=int(mj.jnt_qposadr[jh]),
        dof_x=int(mj.jnt_dofadr[js]),
        dof_theta=int(mj.jnt_dofadr[jh]),
        cart_body=int(mj.jnt_bodyid[js]),
        pendulum_body=int(mj.jnt_bodyid[jh]),
        key=key,
        theta_limit=theta_limit,
        xml=xml,
    )
    if nozzle is not None:
        thrust = _keyframe_thrust(mj, key, source)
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
            slewmax=_slewmax(mj, nozzle, xml),
        )
    if actuator is None:
        raise ModelError(
            f"{source}: no force actuator drives the slide joint '{labels[0]}'; a closed-loop "
            f'run needs one (a <motor joint="{labels[0]}"/> with a ctrlrange)'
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


def check_initial_angle(plant: Plant, theta0: float) -> None:
    """Raise InputError if |theta0| (rad) is at or past the angle where a run counts as fallen."""
    if not math.isfinite(theta0) or abs(theta0) >= plant.fall_limit:
        raise InputError(
            f"initial angle {math.degrees(theta0):g} deg: expected |theta0| < "
            f"{math.degrees(plant.fall_limit):g} deg ({plant.source}: hinge "
            f"'{plant.hinge}' range +-{math.degrees(plant.theta_limit):g} deg less 1 deg)"
        )


def nozzle_actuator(mj: mujoco.MjModel) -> int | None:
    """Return the id of doc 000's nozzle (an actuator named "nozzle": the native pid or the pid plugin), or None."""
    for i in range(mj.nu):
        if mj.actuator(i).name == "nozzle" and (
            mj.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_PID or mj.actuator_plugin[i] >= 0
        ):
            return i
    return None


def _slewmax(mj: mujoco.MjModel, nozzle: int, xml: str) -> float:
    """Return the nozzle's setpoint rate limit, rad/s: the pid element's dynprm, or the plugin's config."""
    if mj.actuator_plugin[nozzle] < 0:
        return float(mj.actuator_dynprm[nozzle, 1])
    config = ET.fromstring(xml).find(".//extension/plugin/instance/config[@key='slewmax']")
    return 0.0 if config is None else float(config.get("value", "0"))


def _keyframe_thrust(mj: mujoco.MjModel, key: int | None, source: str) -> float:
    if key is None or mj.nu < 2:
        raise ModelError(f"{source}: a nozzle model needs a 'thrust' actuator and a 'hover' keyframe")
    return float(mj.key_ctrl[key, mj.actuator("thrust").id])
