"""Check the analytic linear models against MuJoCo's rigid-body physics, model by model.

``cartpole_report`` extracts a cart-pendulum's parameters from its MJCF, builds the analytic
model of invpend_mj.linear.analytic from them, and compares it with the MuJoCo linearisation of
invpend_mj.linear.linearize. ``free_flight_report`` linearises the free-flying aircraft about hover
and sets its pitch dynamics beside the pendulum's eq (14) of doc 000.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from invpend_mj.documents import doc000
from invpend_mj.errors import ModelError
from invpend_mj.linear import analytic, lagrangian, linearize
from invpend_mj.linear.crosscheck import Comparison, Fields, comparison, fmt_matrix, fmt_poles, sorted_poles
from invpend_mj.model import bundled, upright
from invpend_mj.model.chain import Chain
from invpend_mj.model.extract import find_cartpole, find_chain, free_airframe
from invpend_mj.model.plant import keyframe_thrust, nozzle_actuator
from invpend_mj.model.upright import equilibrium_line


@dataclass(frozen=True)
class CartPoleValidation(Comparison):
    """A cart-pendulum's analytic linear model beside MuJoCo's (``invpend validate``).

    ``params``: the extracted parameters with SI keys; ``force_range_N``: what can reach the cart;
    ``B_*`` per N of force on the cart; ``max_rel_diff_*`` (see :func:`max_rel_diff`); ``tf_*``
    monic coefficients, highest power first; ``discrete``: mjd_transitionFD at the model's timestep
    against the exact zero-order-hold expm of the analytic A (its difference is the integrator's, O(h^2)).
    """

    model: str
    file: str
    slider: str
    hinge: str
    theta_sign: float
    equilibrium_offset_deg: float
    """The upright equilibrium's hinge angle less the hinge's qpos0 (0 when qpos0 is upright)."""
    params: dict[str, float]
    actuator: str | None
    force_per_ctrl_N: float | None
    force_range_N: tuple[float, float] | None
    tf_theta_u: dict
    tf_x_u: dict
    discrete: dict
    integrator: str
    timestep_s: float


@dataclass(frozen=True)
class FreeFlightValidation(Fields):
    """The free-flying airframe linearised about hover, its pitch beside the pendulum's eq (14) of doc 000.

    Input: the nozzle angle phi (rad) with the ideal nozzle; ``B_per_N_mujoco`` per N of the lateral
    force Z = T phi; ``pitch_over_Z`` the pitch transfer function K_free / s^2 (coefficients).
    """

    model: str
    file: str
    states: list[str]
    hover_thrust_N: float
    A_mujoco: np.ndarray
    B_per_rad_mujoco: np.ndarray
    B_per_N_mujoco: np.ndarray
    poles_mujoco: list[complex]
    pitch_over_Z: dict
    pitch_stiffness_per_s2: float
    eq14_pendulum: dict


def _tf_dict(tf) -> dict:
    return {"num": tf.num[0][0].tolist(), "den": tf.den[0][0].tolist()}


def cartpole_report(model: str, *, slider: str | None = None, hinge: str | None = None) -> CartPoleValidation:
    """Return the analytic-vs-MuJoCo comparison of a cart-pendulum model (:class:`CartPoleValidation`)."""
    mj = bundled.load_model(model)
    return _cartpole(model, mj, find_cartpole(mj, str(bundled.model_path(model)), slider=slider, hinge=hinge))


def _cartpole(model: str, mj, cart: Chain) -> CartPoleValidation:
    path = bundled.model_path(model)
    key = upright.equilibrium_key(mj)
    an = analytic.state_space(cart.params)
    lin = linearize.cartpole(mj, cart, key=key)
    h = float(mj.opt.timestep)
    dis = linearize.discrete(mj, cart, h, key=key)
    idx = [dis.states.index(s) for s in an.states]
    Ad = dis.Ad[np.ix_(idx, idx)]
    zoh = scipy.linalg.expm(an.A * h)
    return CartPoleValidation(
        model=model,
        file=str(path),
        slider=cart.slider,
        hinge=cart.hinge,
        theta_sign=cart.theta_sign,
        equilibrium_offset_deg=math.degrees(cart.equilibrium_offset),
        params=cart.params.as_dict(),
        actuator=cart.actuator,
        force_per_ctrl_N=cart.force_per_ctrl,
        force_range_N=cart.force_range,
        **comparison(an, lin),
        tf_theta_u=_tf_dict(analytic.tf_theta_u(cart.params)),
        tf_x_u=_tf_dict(analytic.tf_x_u(cart.params)),
        discrete={
            "dt_s": h,
            "integrator": dis.integrator,
            "states": list(an.states),
            "Ad_mujoco": Ad,
            "Ad_zoh_analytic": zoh,
            "max_abs_diff_vs_zoh": float(np.abs(Ad - zoh).max()),
        },
        integrator=linearize.integrator_name(mj),
        timestep_s=h,
    )


def free_flight_report(model: str = doc000.FREE_MODEL) -> FreeFlightValidation:
    """Linearise a free-flying airframe (``extract.free_airframe``: its x, z and pitch joints, whatever their names)
    about hover (thrust = weight) and compare with eq (14).

    Input: the nozzle angle phi (rad) with the ideal nozzle; the lateral force is Z = T phi
    to first order (T the hover keyframe's thrust). Returns A, B per rad and per N of Z, the open-loop poles, the
    pitch transfer function theta/Z = K_free / s^2 (coefficients), and doc 000's pendulum's K and
    omega0^2 of eq (14).
    """
    mj = bundled.load_model(model)
    joints, nozzle = free_airframe(mj), nozzle_actuator(mj)
    if joints is None or nozzle is None or upright.equilibrium_key(mj) is None:
        raise ModelError(
            f"{bundled.model_path(model)}: not a free airframe: expected a body on the world with a level slide, a "
            f"slide along gravity and a hinge across both, a pid actuator named 'nozzle' and a keyframe 'hover'"
        )
    names = ("x", "z", "pitch", "x_dot", "z_dot", "pitch_dot")
    key = upright.equilibrium_key(mj)
    thrust = keyframe_thrust(mj, mj.key(key).id, str(bundled.model_path(model)))
    lin = linearize.continuous(
        mj,
        list(joints),
        [1.0, 1.0, 1.0],
        input_joint=int(mj.actuator_trnid[nozzle, 0]),
        input_kind="position",
        key=key,
        names=names,
        input_name="phi",
    )
    B_Z = lin.B / thrust
    K_pendulum, w0sq_pendulum = analytic.pendulum_gain_and_frequency(doc000.PARAMS)
    i = names.index("pitch_dot")
    return FreeFlightValidation(
        model=model,
        file=str(bundled.model_path(model)),
        states=list(names),
        hover_thrust_N=thrust,
        A_mujoco=lin.A,
        B_per_rad_mujoco=lin.B,
        B_per_N_mujoco=B_Z,
        poles_mujoco=sorted_poles(lin.A),
        pitch_over_Z={"num": [float(B_Z[i, 0])], "den": [1.0, float(-lin.A[i, names.index("pitch")]), 0.0]},
        pitch_stiffness_per_s2=float(lin.A[i, names.index("pitch")]),
        eq14_pendulum={"K_rad_per_Ns2": K_pendulum, "omega0_sq_per_s2": w0sq_pendulum},
    )


AGREE = 1e-6
"""Largest relative difference (:func:`max_rel_diff`) of the analytic model's A or B from MuJoCo's that ``validate``
accepts; the bundled models and the ecosystem's files differ by at most 3e-12."""


def report(
    model: str, *, slider: str | None = None, hinge: str | None = None
) -> CartPoleValidation | FreeFlightValidation | lagrangian.ChainValidation:
    """Return :func:`free_flight_report` for a free airframe (``extract.free_airframe``, neither joint named),
    :func:`lagrangian.chain_report` for a cart that carries a chain of links, else :func:`cartpole_report`: the
    model loaded once and its cart and links found once (``extract.find_chain``).

    Raises ModelError when the analytic model differs from MuJoCo's by more than ``AGREE``: the model then holds
    something that changes the answer and that neither the MJCF policy nor the extraction refused (a net under
    both, so that no disagreement is ever reported with exit 0).
    """
    mj = bundled.load_model(model)
    if slider is None and hinge is None and free_airframe(mj) is not None:
        return free_flight_report(model)
    found = find_chain(mj, str(bundled.model_path(model)), slider=slider, hinge=hinge)
    r: CartPoleValidation | lagrangian.ChainValidation = (
        _cartpole(model, mj, found) if len(found.links) == 1 else lagrangian.chain_report(model, mj, found)
    )
    if not (r.max_rel_diff_A <= AGREE and r.max_rel_diff_B <= AGREE):
        raise ModelError(
            f"{r.file}: the analytic model differs from MuJoCo's linearisation: max relative difference A "
            f"{r.max_rel_diff_A:.2e}, B {r.max_rel_diff_B:.2e}, expected at most {AGREE:g}: the model holds something "
            f"the analytic model lacks that invpend_mj.model.mjcf_policy and the extraction did not refuse"
        )
    return r


def format_report(r: CartPoleValidation | FreeFlightValidation | lagrangian.ChainValidation) -> str:
    """Return a report of :func:`report` as text for the terminal."""
    lines = [f"model {r.model} ({r.file})"]
    if isinstance(r, lagrangian.ChainValidation):
        return "\n".join([*lines, *lagrangian.report_lines(r)])
    if isinstance(r, FreeFlightValidation):
        lines += [
            f"states {', '.join(r.states)}; input phi (rad), hover thrust {r.hover_thrust_N:g} N",
            "A (MuJoCo, about hover):",
            fmt_matrix(r.A_mujoco),
            "B per N of lateral force Z = T phi:",
            fmt_matrix(np.ravel(r.B_per_N_mujoco)),
            f"open-loop poles: {fmt_poles(r.poles_mujoco)}",
            f"pitch/Z = {r.pitch_over_Z['num'][0]:.5g} / (s^2 {-r.pitch_stiffness_per_s2:+.3g}): a double integrator",
            f"beside doc 000 eq (14), the pendulum analog: K = {r.eq14_pendulum['K_rad_per_Ns2']:.5g} "
            f"rad/(N s^2), omega0^2 = {r.eq14_pendulum['omega0_sq_per_s2']:.6g} 1/s^2",
        ]
        return "\n".join(lines)
    p = r.params
    lines += [
        f"joints: slider '{r.slider}', hinge '{r.hinge}' (theta = {r.theta_sign:+g} x (qpos - upright qpos))",
        equilibrium_line(r.equilibrium_offset_deg),
        "parameters: " + ", ".join(f"{k} = {v:.6g}" for k, v in p.items()),
        f"force actuator: {r.actuator or 'none on the slider'}"
        + (f", {r.force_per_ctrl_N:g} N per ctrl, range {r.force_range_N} N" if r.force_range_N else ""),
        f"states: {', '.join(r.states)}; input u = force on the cart along +x, N",
        "A analytic:",
        fmt_matrix(r.A_analytic),
        "A MuJoCo:",
        fmt_matrix(r.A_mujoco),
        "B analytic: " + "  ".join(f"{v:.6g}" for v in np.ravel(r.B_analytic)),
        "B MuJoCo:   " + "  ".join(f"{v:.6g}" for v in np.ravel(r.B_mujoco)),
        f"max relative difference: A {r.max_rel_diff_A:.2e}, B {r.max_rel_diff_B:.2e} (to each matrix's largest entry)",
        f"open-loop poles analytic: {fmt_poles(r.poles_analytic)}",
        f"open-loop poles MuJoCo:   {fmt_poles(r.poles_mujoco)}",
        "theta/u = " + _fmt_tf(r.tf_theta_u),
        "x/u     = " + _fmt_tf(r.tf_x_u),
        f"discrete ({r.discrete['integrator']}, h = {r.discrete['dt_s']:g} s): "
        f"max |Ad_MuJoCo - expm(A h)| = {r.discrete['max_abs_diff_vs_zoh']:.2e}",
    ]
    return "\n".join(lines)


def _fmt_tf(tf: dict) -> str:
    def poly(c):
        n = len(c) - 1
        return " ".join(
            f"{v:+.6g}" + (f" s^{n - i}" if n - i > 1 else " s" if n - i == 1 else "")
            for i, v in enumerate(c)
            if v != 0
        )

    return f"({poly(tf['num'])}) / ({poly(tf['den'])})"
