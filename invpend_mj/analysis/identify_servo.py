"""Doc 000's nozzle servo identified from a record of the aircraft (``invpend identify LOG --model
vectored_nozzle_aircraft``): its natural frequency ``servo_omega_radps``, edited as ``sweep grid --vary`` edits it
(kp = J omega^2, the damping ratio kept; invpend_mj.model.variants).

The record is an MCAP log of ``invpend run`` on the aircraft: the nozzle's command (``/control``'s
``nozzle_cmd_rad``, the setpoint the law asks, before the engine's rate limit) is the input and the nozzle angle
(``nozzle_angle_rad``) the output. The servo is stable, so the whole record is one simulation on MuJoCo (the
airframe with it, from the log's first row: its ``/qpos``, rates and rate-limited setpoint), fitted on its first
three quarters and validated on the last. The std comes from the Jacobian and the residual as in
invpend_mj.analysis.identify; a record in which the nozzle does not move enough to tell omega to 10 % is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import least_squares

from invpend_mj.analysis.identify import MAX_RELATIVE_STD, VALIDATION, Result
from invpend_mj.analysis.identify_sim import STATE_STEP, noise_estimate, rollout_checked
from invpend_mj.errors import InputError
from invpend_mj.model import variants
from invpend_mj.model.plant import Plant

NAME = "servo_omega_radps"
OUTPUT = "nozzle_angle_rad"


@dataclass(frozen=True)
class NozzleRecord:
    """An aircraft's record: ``t`` (n,) s; ``command`` and ``angle`` (n,) rad; the first row's ``qpos`` by joint
    name, ``rates`` (x_dot, theta_dot) and rate-limited ``setpoint``; ``source`` for messages."""

    t: np.ndarray
    command: np.ndarray
    angle: np.ndarray
    qpos: dict[str, float]
    rates: tuple[float, float]
    setpoint: float
    source: str
    model: str

    @property
    def joints(self) -> tuple[str, ...]:
        return tuple(self.qpos)


def read(path: str | Path) -> NozzleRecord:
    """Read an aircraft's MCAP log of ``invpend run``."""
    from invpend_mj.io.mcapread import read_log

    log = read_log(path)
    control, state, qpos = (log.topics.get(k, {}) for k in ("/control", "/state", "/qpos"))
    if "nozzle_cmd_rad" not in control or not qpos or "t_s" not in state:
        raise InputError(f"{path}: no /control nozzle_cmd_rad or no /qpos; expected an aircraft's invpend run log")
    t = state["t_s"]
    if t.size < 100 or not np.allclose(np.diff(t), t[1] - t[0], rtol=1e-6, atol=1e-12):
        raise InputError(f"{path}: expected at least 100 rows, uniformly spaced")
    return NozzleRecord(
        t,
        control["nozzle_cmd_rad"],
        control[OUTPUT],
        {k.removeprefix("qpos_"): float(v[0]) for k, v in qpos.items()},
        (float(state["x_dot_mps"][0]), float(state["theta_dot_radps"][0])),
        float(control["nozzle_setpoint_rad"][0]),
        str(path),
        str(log.metadata.get("run", {}).get("model", "")),
    )


def _simulate(model: str, plant: Plant, rec: NozzleRecord, omegas: list[float]) -> np.ndarray:
    """Return the nozzle angle (len(omegas), rows) simulated from the record's first row with its command."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(plant.model)
    plant.reset(data)
    mj = plant.model
    for j in range(mj.njnt):
        name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j)
        if name in rec.qpos:
            data.qpos[mj.jnt_qposadr[j]] = rec.qpos[name]
    (vth,), (sgn,) = plant.dof_thetas, plant.theta_signs
    data.qvel[plant.dof_x], data.qvel[vth] = rec.rates[0], sgn * rec.rates[1]
    data.act[mj.actuator_actadr[plant.actuator]] = rec.setpoint
    init = np.empty(mujoco.mj_stateSize(mj, spec))
    mujoco.mj_getState(mj, data, init, spec)
    ctrl = np.tile(data.ctrl, (1, rec.t.size - 1, 1))
    ctrl[0, :, plant.actuator] = rec.command[:-1]
    models = []
    for omega in omegas:
        m = variants.variant(model, plant, {NAME: omega}, nozzle="servo", limits="position_rate").model
        m.opt.timestep = float(rec.t[1] - rec.t[0])
        models.append(m)
    out = rollout_checked(models, [mujoco.MjData(mj) for _ in range(2)], np.tile(init, (len(omegas), 1)), ctrl)
    first = np.full((len(omegas), 1), rec.angle[0])
    return np.hstack([first, out[:, :, 1 + plant.nozzle_qpos]])


def identify_servo(rec: NozzleRecord, model: str, plant: Plant) -> Result:
    """Fit the nozzle servo's natural frequency of ``plant`` (loaded from ``model``: the start) to ``rec``."""
    mj, i = plant.model, plant.actuator
    inertia = mj.dof_M0[mj.jnt_dofadr[mj.actuator_trnid[i, 0]]]
    start = float(np.sqrt(-mj.actuator_biasprm[i, 1] / inertia))
    split = int(rec.t.size * (1 - VALIDATION))
    fit_rows = slice(1, split)
    sigma = float(noise_estimate(rec.angle[None, fit_rows, None])[0])

    def residual(omega: float) -> np.ndarray:
        return (_simulate(model, plant, rec, [omega])[0, fit_rows] - rec.angle[fit_rows]) / sigma

    def jacobian(omega: float) -> np.ndarray:
        step = STATE_STEP * start
        base, moved = _simulate(model, plant, rec, [omega, omega + step])[:, fit_rows]
        return ((moved - base) / sigma / step)[:, None]

    sensitivity = float(np.linalg.norm(jacobian(start)) * start)
    if sensitivity * MAX_RELATIVE_STD < 1.0:
        raise InputError(
            f"{rec.source}: cannot determine {NAME} to {100 * MAX_RELATIVE_STD:g} % (it changes the nozzle angle "
            "by less than its noise: too little excitation)"
        )
    fit = least_squares(lambda z: residual(z[0] * start), [1.0], jac=lambda z: jacobian(z[0] * start) * start,
                        bounds=(1e-6, np.inf), method="trf")  # fmt: skip
    if not fit.success:
        raise InputError(f"{rec.source}: the fit did not converge ({fit.message})")
    value = float(fit.x[0] * start)
    jac, res = jacobian(value), residual(value)
    std = float(np.sqrt(res @ res / max(1, res.size - 1) / float(jac[:, 0] @ jac[:, 0])))
    fitted, first = _simulate(model, plant, rec, [value, start])
    rms = lambda a, rows: np.array([np.sqrt(np.mean((a[rows] - rec.angle[rows]) ** 2))])  # noqa: E731
    held = slice(split, None)
    return Result(
        names=(NAME,),
        start=np.array([start]),
        scale=np.array([start]),
        value=np.array([value]),
        std=np.array([std]),
        correlation=np.ones((1, 1)),
        outputs=(OUTPUT,),
        noise=np.array([sigma]),
        fit_rms=rms(fitted, fit_rows),
        validation_rms=rms(fitted, held),
        start_validation_rms=rms(first, held),
        identifiable={"rank": 1, "of": 1, "condition": 1.0, "singular_values": [sensitivity],
                      "max_relative_std": MAX_RELATIVE_STD, "converged": True, "iterations": int(fit.njev or 0)},
        curves={"t": rec.t[1:], "recorded": rec.angle[1:, None], "fitted": fitted[1:, None],
                "start": first[1:, None], "split_s": float(rec.t[split])},
    )  # fmt: skip
