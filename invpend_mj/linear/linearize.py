"""Linearise a MuJoCo model at its upright equilibrium: continuous (A, B) and discrete (Ad, Bd).

The equilibrium is the keyframe "hover" (the aircraft) or qpos0, with the pendulum's hinge at the
upright angle ``extract.find_chain`` found (``Chain.theta_ref``).

Continuous time: centred finite differences of MuJoCo's forward dynamics (``mj_forward``'s
qacc). The step is 1e-6 in every position (m or rad) and velocity (m/s or rad/s): the
dynamics are smooth trigonometric functions of O(1) size, so the centred difference's
truncation error (h^2/6 |f'''| ~ 1e-13) and its rounding error (1e-16 |f| / h ~ 1e-10) are
both far below the 1e-6 agreement asked of it. The force column is probed through the actuator the law
drives (its ctrl, by the N of force per ctrl the extraction found), so a path that does not deliver the
force (actuation disabled, a gain the extraction misread) shows as a B that differs from the analytic
one; a model with no drive on the slide (the aircraft) takes a unit generalised force on the slide joint.
qacc is affine in either, so the column is exact up to rounding.

Discrete time: ``mujoco.mjd_transitionFD`` for a given timestep under the model's integrator; for
RK4, which it refuses, centred differences of one ``mj_step`` computed here (the same state and
step); states mapped to the same names.
Units, signs and state order: invpend_mj.conventions.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np

from invpend_mj.conventions import INPUT, STATES
from invpend_mj.linear.analytic import LinearModel
from invpend_mj.model.chain import Chain
from invpend_mj.model.names import label


class Drive(Protocol):
    """A cart's drive as the extraction found it (``chain.Chain``): its actuator (None where
    the slide has none), the N of force per ctrl and the force range that reaches the cart."""

    @property
    def actuator_id(self) -> int | None: ...

    @property
    def force_per_ctrl(self) -> float | None: ...

    @property
    def force_range(self) -> tuple[float, float] | None: ...


STEP = 1e-6
"""Finite-difference step for positions and velocities (SI)."""
FORCE_STEP = 1.0
"""Finite-difference step for the force on the cart, N (qacc is affine in it)."""


def integrator_name(model: mujoco.MjModel) -> str:
    """Return the model's integrator as MJCF writes it, lower case: euler, implicit, implicitfast, rk4."""
    return mujoco.mjtIntegrator(model.opt.integrator).name.removeprefix("mjINT_").lower()


def _equilibrium(model: mujoco.MjModel, key: str | None, cart: Chain | None = None) -> mujoco.MjData:
    """Return data at keyframe ``key`` (else qpos0), the cart-pendulum's pendulum upright (its ``theta_ref``)."""
    data = mujoco.MjData(model)
    if key is not None:
        mujoco.mj_resetDataKeyframe(model, data, model.key(key).id)
    if cart is not None:
        data.qpos[model.jnt_qposadr[cart.hinge_id]] = cart.theta_ref
    return data


def _qacc(model, data, qpos, qvel, qfrc, ctrl=None) -> np.ndarray:
    data.qpos[:], data.qvel[:], data.qfrc_applied[:] = qpos, qvel, qfrc
    if ctrl is not None:
        data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    return data.qacc.copy()


def _ctrl_step(force_range: tuple[float, float] | None, per_ctrl: float, ctrl0: float) -> float:
    """Return the ctrl step of FORCE_STEP on the cart, or less where the drive's force range is narrower (its
    limits would clip the probe)."""
    force = FORCE_STEP
    if force_range is not None:
        lo, hi = force_range
        f0 = ctrl0 * per_ctrl
        force = min(force, (hi - f0) / 2, (f0 - lo) / 2)
    return force / abs(per_ctrl)


def _dofs(model: mujoco.MjModel, joints: list[int]) -> list[int]:
    return [int(model.jnt_dofadr[j]) for j in joints]


def continuous(
    model: mujoco.MjModel,
    joints: list[int],
    signs: list[float],
    *,
    input_joint: int,
    input_kind: str = "force",
    drive: Drive | None = None,
    key: str | None = None,
    cart: Chain | None = None,
    names: tuple[str, ...] = STATES,
    input_name: str = INPUT,
) -> LinearModel:
    """Linearise qacc about qpos0 (or keyframe ``key``) on the given joints' DOFs.

    Parameters
    ----------
    model
        Compiled model; every joint not listed stays at its equilibrium value.
    joints
        Ids of single-DOF joints (slide or hinge), in state order; positions then velocities.
    signs
        +1 or -1 per joint: the state is ``sign * qpos`` (for theta: Chain.theta_sign).
    input_joint, input_kind
        The input column: "force" is a generalised force on ``input_joint`` (N or N m);
        "position" is the angle or position of ``input_joint``, a joint that is not a state
        (the aircraft's nozzle angle phi, rad, taken as following its setpoint exactly).
    drive
        For "force": the actuator that drives ``input_joint`` (a Chain with one); the column is then
        probed through its ctrl, per N of force (None: a generalised force on ``input_joint``).
    key
        Keyframe to linearise at (its qpos, qvel, act and ctrl); None for qpos0 and zero ctrl.
    cart
        The cart-pendulum whose pendulum stands upright there (its hinge at ``theta_ref``), if any.
    names, input_name
        Names of the 2n states and of the input.

    Returns
    -------
    LinearModel
        (2n x 2n) A and (2n x 1) B in the named states.
    """
    data = _equilibrium(model, key, cart)
    dofs = _dofs(model, joints)
    n = len(dofs)
    qpos0, qvel0 = data.qpos.copy(), data.qvel.copy()
    qfrc0 = np.zeros(model.nv)
    S = np.diag(signs)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    for col, dof in enumerate(dofs):
        dq = np.zeros(model.nv)
        dq[dof] = STEP
        plus, minus = qpos0.copy(), qpos0.copy()
        mujoco.mj_integratePos(model, plus, dq, 1.0)
        mujoco.mj_integratePos(model, minus, dq, -1.0)
        A[n:, col] = (_qacc(model, data, plus, qvel0, qfrc0) - _qacc(model, data, minus, qvel0, qfrc0))[dofs] / (
            2 * STEP
        )
        dv = np.zeros(model.nv)
        dv[dof] = STEP
        A[n:, n + col] = (_qacc(model, data, qpos0, qvel0 + dv, qfrc0) - _qacc(model, data, qpos0, qvel0 - dv, qfrc0))[
            dofs
        ] / (2 * STEP)
    du = np.zeros(model.nv)
    B = np.zeros((2 * n, 1))
    if input_kind == "force" and drive is not None and drive.actuator_id is not None and drive.force_per_ctrl:
        actuator, per_ctrl = drive.actuator_id, drive.force_per_ctrl
        ctrl0 = data.ctrl.copy()
        step = _ctrl_step(drive.force_range, per_ctrl, float(ctrl0[actuator]))
        plus, minus = ctrl0.copy(), ctrl0.copy()
        plus[actuator] += step
        minus[actuator] -= step
        dqacc = _qacc(model, data, qpos0, qvel0, qfrc0, plus) - _qacc(model, data, qpos0, qvel0, qfrc0, minus)
        data.ctrl[:] = ctrl0
        B[n:, 0] = dqacc[dofs] / (2 * step * per_ctrl)
    elif input_kind == "force":
        du[_dofs(model, [input_joint])[0]] = FORCE_STEP
        plus = _qacc(model, data, qpos0, qvel0, du)
        minus = _qacc(model, data, qpos0, qvel0, -du)
        B[n:, 0] = (plus - minus)[dofs] / (2 * FORCE_STEP)
    else:
        du[_dofs(model, [input_joint])[0]] = STEP
        plus, minus = qpos0.copy(), qpos0.copy()
        mujoco.mj_integratePos(model, plus, du, 1.0)
        mujoco.mj_integratePos(model, minus, du, -1.0)
        B[n:, 0] = (_qacc(model, data, plus, qvel0, qfrc0) - _qacc(model, data, minus, qvel0, qfrc0))[dofs] / (2 * STEP)
    T = np.block([[S, np.zeros((n, n))], [np.zeros((n, n)), S]])
    return LinearModel(T @ A @ T, T @ B, tuple(names), (input_name,))


def cartpole(model: mujoco.MjModel, cart: Chain, *, key: str | None = None) -> LinearModel:
    """Return the MuJoCo linearisation of a cart-pendulum in the canonical states, input u in N (through its drive,
    if it has one)."""
    return continuous(
        model,
        [cart.slider_id, cart.hinge_id],
        [1.0, cart.theta_sign],
        input_joint=cart.slider_id,
        drive=cart,
        key=key,
        cart=cart,
    )


def push_column(
    model: mujoco.MjModel,
    joints: list[int],
    signs: list[float],
    body: int,
    *,
    key: str | None = None,
    cart: Chain | None = None,
) -> np.ndarray:
    """Return the (2n,) input column, in the states of ``joints`` and ``signs`` (as :func:`continuous`), of a
    horizontal force (N, +x) at ``body``'s centre of mass, about the equilibrium (``key``, ``cart``).

    qacc = M^-1 J^T e_x about the equilibrium, J the Jacobian of the body's centre of mass;
    for the cart body this is the column B of u.
    """
    data = _equilibrium(model, key, cart)
    mujoco.mj_forward(model, data)
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, data.xipos[body], body)
    qacc = _qacc(model, data, data.qpos.copy(), data.qvel.copy(), FORCE_STEP * jacp[0]) - _qacc(
        model, data, data.qpos.copy(), data.qvel.copy(), -FORCE_STEP * jacp[0]
    )
    dofs = _dofs(model, joints)
    return np.concatenate([np.zeros(len(dofs)), qacc[dofs] * np.array(signs) / (2 * FORCE_STEP)])


def _step_differences(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Return (Ad, Bd) of one ``mj_step`` from ``data``'s state by centred differences, in
    ``mjd_transitionFD``'s state (dq for every DOF, dqvel, act) and per unit of each ctrl.

    Each perturbed step starts from a fresh MjData at ``data``'s qpos, qvel, act, ctrl and time
    (the same warm start every time); a position step is taken on the joints' manifold
    (``mj_integratePos``) and the next positions compared on it (``mj_differentiatePos``).
    """
    nv, na, nu = model.nv, model.na, model.nu
    base = mujoco.MjData(model)

    def step(dx: np.ndarray, du: np.ndarray) -> np.ndarray:
        d = mujoco.MjData(model)
        d.qpos[:] = data.qpos
        mujoco.mj_integratePos(model, d.qpos, dx[:nv], 1.0)
        d.qvel[:], d.act[:] = data.qvel + dx[nv : 2 * nv], data.act + dx[2 * nv :]
        d.ctrl[:], d.time = data.ctrl + du, data.time
        mujoco.mj_step(model, d)
        dq = np.zeros(nv)
        mujoco.mj_differentiatePos(model, dq, 1.0, base.qpos, d.qpos)
        return np.concatenate([dq, d.qvel, d.act])

    nx = 2 * nv + na
    base.qpos[:] = data.qpos
    base.qvel[:], base.act[:], base.ctrl[:], base.time = data.qvel, data.act, data.ctrl, data.time
    mujoco.mj_step(model, base)  # the unperturbed next state: positions are differenced against it
    Ad, Bd = np.zeros((nx, nx)), np.zeros((nx, nu))
    for i in range(nx):
        e = np.zeros(nx)
        e[i] = STEP
        Ad[:, i] = (step(e, np.zeros(nu)) - step(-e, np.zeros(nu))) / (2 * STEP)
    for i in range(nu):
        e = np.zeros(nu)
        e[i] = STEP
        Bd[:, i] = (step(np.zeros(nx), e) - step(np.zeros(nx), -e)) / (2 * STEP)
    return Ad, Bd


@dataclass(frozen=True)
class DiscreteModel:
    """Discrete-time model x[k+1] = Ad x[k] + Bd ctrl[k] from ``mjd_transitionFD``.

    Attributes
    ----------
    Ad : numpy.ndarray
        (n x n) transition matrix over one step ``dt``.
    Bd : numpy.ndarray
        (n x nu) input matrix per unit of each actuator's ctrl.
    states : tuple of str
        The cart-pendulum's canonical names for its slide and hinge DOFs, ``JOINT`` and
        ``JOINT_dot`` for other DOFs, ``act:ACTUATOR`` for activations.
    inputs : tuple of str
        Actuator names.
    dt : float
        Timestep, s.
    integrator : str
        The integrator of the transition.
    """

    Ad: np.ndarray
    Bd: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    dt: float
    integrator: str


def discrete(model: mujoco.MjModel, cart: Chain, dt: float, *, key: str | None = None) -> DiscreteModel:
    """Return the one-step transition at the equilibrium for timestep ``dt`` (s), states named
    (``mjd_transitionFD``; for RK4, centred differences of ``mj_step``).

    MuJoCo's state is (dq for every DOF, dqvel for every DOF, act); the slide and hinge DOFs
    are renamed x, theta, x_dot, theta_dot with theta's sign applied.
    """
    model = copy.deepcopy(model)
    model.opt.timestep = dt
    data = _equilibrium(model, key, cart)
    mujoco.mj_forward(model, data)
    nx = 2 * model.nv + model.na
    Ad = np.zeros((nx, nx))
    Bd = np.zeros((nx, model.nu))
    if model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4:  # which mjd_transitionFD refuses
        Ad, Bd = _step_differences(model, data)
    else:
        mujoco.mjd_transitionFD(model, data, STEP, True, Ad, Bd, None, None)
    names, signs = [], np.ones(nx)
    dof_joint = {int(model.jnt_dofadr[j]): j for j in range(model.njnt)}
    rename = {cart.slider_id: "x", cart.hinge_id: "theta"}
    for dof in range(model.nv):
        j = dof_joint.get(dof)
        names.append(f"dof{dof}" if j is None else rename.get(j, label(model, mujoco.mjtObj.mjOBJ_JOINT, j)))
        if j == cart.hinge_id:
            signs[dof] = signs[model.nv + dof] = cart.theta_sign
    names += [f"{n}_dot" for n in names[: model.nv]]
    names += [
        f"act:{label(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i)}" for i in range(model.nu) if model.actuator_actnum[i]
    ]
    S = np.diag(signs)
    return DiscreteModel(
        S @ Ad @ S,
        S @ Bd,
        tuple(names),
        tuple(label(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)),
        dt,
        integrator_name(model),
    )
