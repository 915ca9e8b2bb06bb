"""A MuJoCo cart-pendulum ready to run closed loop: where its states live and how a force reaches it.

A :class:`Plant` reads the canonical states (invpend_mj.conventions) out of ``qpos``/``qvel``
rows and turns the law's force u (N, along +x) into actuator controls, for one ``MjData``
(1-D rows) or a ``mujoco.batch.Batch`` (2-D rows) alike, with the same floating-point
operations in the same order, so batched and one-by-one runs agree bit for bit.

Two drives:

* ``"force"``: a motor on the cart's slide joint; ctrl = u / (force per ctrl), clamped by
  MuJoCo to its ctrlrange.
* ``"nozzle"``: doc 000's vectored nozzle. The lateral force Z = u is allocated to the nozzle
  setpoint phi = asin(Z / T) (``controllers.pd_aircraft.nozzle_setpoint``), clipped to the
  actuator's ctrlrange; the engine's pid element rate-limits it (its ``act``) and its servo
  moves the nozzle, so the force that reaches the carriage is T sin(phi) of the nozzle's
  actual angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from . import bundled
from .controllers.pd_aircraft import nozzle_setpoint
from .errors import InputError, ModelError
from .extract import find_cartpole
from .linearize import equilibrium_key

FREE_FLIGHT_JOINTS = {"vectored_nozzle_aircraft_free": ("x", "pitch")}
"""Bundled free-flying models -> (x joint, theta joint): the airframe's CG x and its pitch."""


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
        Joint names of x and theta.
    theta_sign : float
        theta = theta_sign * qpos[hinge].
    key : int or None
        Keyframe id every run starts from (the aircraft's "hover": thrust = weight).
    drive : str
        "force" or "nozzle" (see the module docstring).
    actuator : int
        Id of the actuator the law writes (the cart motor or the nozzle pid).
    force_per_ctrl : float
        Force drive: N on the cart per unit ctrl. Nozzle drive: 0.
    force_limit : float
        Largest |u| the actuator can put on the cart, N (inf if it has no ctrlrange).
    thrust : float
        Nozzle drive: thrust T at the keyframe, N. Force drive: 0.
    nozzle_limit : float
        Nozzle drive: setpoint limit from the nozzle's ctrlrange, rad. Force drive: 0.
    slewmax : float
        Nozzle drive: the engine-side setpoint rate limit, rad/s (0: none).
    theta_limit : float
        The hinge's range, rad (pi if unlimited); a run stops as "fell" within 1 deg of it.
    xml : str
        MJCF text of the compiled model, switches applied (attached to every log).
    """

    source: str
    model: mujoco.MjModel
    slider: str
    hinge: str
    theta_sign: float
    key: int | None
    drive: str
    actuator: int
    force_per_ctrl: float
    force_limit: float
    thrust: float
    nozzle_limit: float
    slewmax: float
    theta_limit: float
    xml: str

    def _joint(self, name: str, field: str) -> int:
        return int(getattr(self.model, field)[self.model.joint(name).id])

    @property
    def qpos_x(self) -> int:
        return self._joint(self.slider, "jnt_qposadr")

    @property
    def qpos_theta(self) -> int:
        return self._joint(self.hinge, "jnt_qposadr")

    @property
    def dof_x(self) -> int:
        return self._joint(self.slider, "jnt_dofadr")

    @property
    def dof_theta(self) -> int:
        return self._joint(self.hinge, "jnt_dofadr")

    @property
    def cart_body(self) -> int:
        return self._joint(self.slider, "jnt_bodyid")

    @property
    def pendulum_body(self) -> int:
        return self._joint(self.hinge, "jnt_bodyid")

    @property
    def nozzle_qpos(self) -> int:
        """qpos address of the nozzle joint (nozzle drive only)."""
        return int(self.model.jnt_qposadr[self.model.actuator_trnid[self.actuator, 0]])

    @property
    def fall_limit(self) -> float:
        """|theta| at which a run stops as "fell": the hinge's range less 1 deg, rad."""
        return self.theta_limit - math.radians(1.0)

    def ctrl(self, u):
        """Return the actuator control for force ``u`` (N along +x; float or array).

        Force drive: u / (N per ctrl). Nozzle drive: the setpoint phi = asin(u / T), rad,
        clipped to +-nozzle_limit (``controllers.pd_aircraft.nozzle_setpoint``).
        """
        if self.drive == "force":
            return u / self.force_per_ctrl
        return nozzle_setpoint(u, self.thrust, self.nozzle_limit)


def load_plant(model: str, *, nozzle: str = "servo", limits: str = "position_rate",
               timestep: float | None = None, slider: str | None = None, hinge: str | None = None) -> Plant:
    """Load a bundled model or MJCF file as a Plant (switches as in :func:`bundled.load_spec`)."""
    spec = bundled.load_spec(model, nozzle=nozzle, limits=limits, timestep=timestep)
    mj = bundled.compile_spec(spec, bundled.model_path(model))
    return plant_from_model(mj, model, spec.to_xml(), slider=slider, hinge=hinge)


def plant_from_model(mj: mujoco.MjModel, source: str, xml: str, *, slider: str | None = None,
                     hinge: str | None = None) -> Plant:
    """Return the Plant of a compiled model and its MJCF text (see :func:`load_plant`)."""
    key_name = equilibrium_key(mj)
    key = None if key_name is None else mj.key(key_name).id
    nozzle = _pid_nozzle(mj)
    if source in FREE_FLIGHT_JOINTS and slider is None and hinge is None:
        slider, hinge = FREE_FLIGHT_JOINTS[source]
        theta_sign, actuator, per_ctrl, force_range = 1.0, None, None, None
    else:
        cart = find_cartpole(mj, str(source), slider=slider, hinge=hinge)
        slider, hinge, theta_sign = cart.slider, cart.hinge, cart.theta_sign
        actuator, per_ctrl, force_range = cart.actuator, cart.force_per_ctrl, cart.force_range
    jh = mj.joint(hinge).id
    theta_limit = float(np.max(np.abs(mj.jnt_range[jh]))) if mj.jnt_limited[jh] else math.pi
    common = dict(source=str(source), model=mj, slider=slider, hinge=hinge, theta_sign=theta_sign,
                  key=key, theta_limit=theta_limit, xml=xml)
    if nozzle is not None:
        thrust = _keyframe_thrust(mj, key, source)
        lo, hi = mj.actuator_ctrlrange[nozzle]
        return Plant(**common, drive="nozzle", actuator=nozzle, force_per_ctrl=0.0,
                     force_limit=thrust * math.sin(min(-lo, hi)), thrust=thrust,
                     nozzle_limit=float(min(-lo, hi)), slewmax=float(mj.actuator_dynprm[nozzle, 1]))
    if actuator is None:
        raise ModelError(f"{source}: no motor drives the slide joint '{slider}'; a closed-loop "
                         f"run needs one (a <motor joint=\"{slider}\"/> with a ctrlrange)")
    limit = math.inf if force_range is None else min(-force_range[0], force_range[1])
    return Plant(**common, drive="force", actuator=mj.actuator(actuator).id, force_per_ctrl=per_ctrl,
                 force_limit=limit, thrust=0.0, nozzle_limit=0.0, slewmax=0.0)


def check_initial_angle(plant: Plant, theta0: float) -> None:
    """Raise InputError if |theta0| (rad) is at or past the angle where a run counts as fallen."""
    if not math.isfinite(theta0) or abs(theta0) >= plant.fall_limit:
        raise InputError(f"initial angle {math.degrees(theta0):g} deg: expected |theta0| < "
                         f"{math.degrees(plant.fall_limit):g} deg ({plant.source}: hinge "
                         f"'{plant.hinge}' range +-{math.degrees(plant.theta_limit):g} deg less 1 deg)")


def _pid_nozzle(mj: mujoco.MjModel) -> int | None:
    for i in range(mj.nu):
        if mj.actuator(i).name == "nozzle" and mj.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_PID:
            return i
    return None


def _keyframe_thrust(mj: mujoco.MjModel, key: int | None, source: str) -> float:
    if key is None or mj.nu < 2:
        raise ModelError(f"{source}: a nozzle model needs a 'thrust' actuator and a 'hover' keyframe")
    return float(mj.key_ctrl[key, mj.actuator("thrust").id])
