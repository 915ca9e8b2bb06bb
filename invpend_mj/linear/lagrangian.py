"""A chain of links on a cart (invpend_mj.model.chain): its analytic linear model about upright, derived here
from the Lagrangian for general N, MuJoCo's linearisation of it, and their check (``invpend validate``).

In the chain's coordinates and link parameters (invpend_mj.model.chain), with
a_ik = L_k (k < i), c_k (k = i), 0 (k > i):

    kinetic energy   T = 1/2 M_c x'^2 + sum_i 1/2 m_i (x' + sum_k a_ik phi_k')^2 + 1/2 I_i phi_i'^2
                         + 1/2 sum_k a_k theta_k'^2
    potential        V = sum_i m_i g (sum_k a_ik cos phi_k)     (second order: -1/2 g sum_k s_k phi_k^2,
                                                                 s_k = sum_i m_i a_ik)
    dissipation      F = 1/2 b x'^2 + 1/2 sum_k d_k theta_k'^2

so M q'' + D q' + K q = e_x u in q = (x, phi), mapped to (x, theta) by phi = S theta (S lower
triangular ones). For N = 1 it is invpend_mj.linear.analytic's model (doc 000 eqs (7)-(8)).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from invpend_mj.linear import linearize
from invpend_mj.linear.analytic import LinearModel
from invpend_mj.linear.crosscheck import Comparison, comparison, fmt_matrix, fmt_poles
from invpend_mj.linear.pbh import pbh
from invpend_mj.model import bundled
from invpend_mj.model.chain import Chain


def state_space(chain: Chain) -> LinearModel:
    """Return the chain's analytic linear model about upright (module docstring), in ``chain.states``."""
    links, n = chain.links, len(chain.links)
    a = np.zeros((n, n))  # a[i, k]: the lever of phi_k on link i's centre of mass
    for i, link in enumerate(links):
        for k in range(i):
            a[i, k] = links[k].L
        a[i, i] = link.c
    m = np.array([link.m for link in links])
    M = np.zeros((n + 1, n + 1))  # in q = (x, phi)
    M[0, 0] = chain.M + m.sum()
    M[0, 1:] = M[1:, 0] = m @ a
    M[1:, 1:] = a.T @ (m[:, None] * a) + np.diag([link.I for link in links])
    K = np.zeros((n + 1, n + 1))
    K[1:, 1:] = np.diag(-chain.g * (m @ a))
    T = np.eye(n + 1)
    T[1:, 1:] = np.tril(np.ones((n, n)))  # phi = S theta
    Mt = T.T @ M @ T + np.diag([0.0, *(link.armature for link in links)])
    Kt = T.T @ K @ T
    Dt = np.diag([chain.b, *(link.damping for link in links)])
    Minv = np.linalg.inv(Mt)
    A = np.zeros((2 * n + 2, 2 * n + 2))
    A[: n + 1, n + 1 :] = np.eye(n + 1)
    A[n + 1 :, : n + 1] = -Minv @ Kt
    A[n + 1 :, n + 1 :] = -Minv @ Dt
    B = np.zeros((2 * n + 2, 1))
    B[n + 1 :, 0] = Minv[:, 0]
    return LinearModel(A, B, chain.states)


def linearised(model: mujoco.MjModel, chain: Chain) -> LinearModel:
    """Return MuJoCo's linearisation of the chain about upright (``linearize.continuous``), in ``chain.states``."""
    return linearize.continuous(
        model, chain.joints, [1.0, *chain.signs], input_joint=chain.slider_id, drive=chain, names=chain.states
    )


@dataclass(frozen=True)
class ChainValidation(Comparison):
    """A chain of links on a cart: its analytic linear model (invpend_mj.model.chain) beside MuJoCo's."""

    model: str
    file: str
    slider: str
    hinges: list[str]
    theta_signs: list[float]
    params: dict
    controllable: bool
    gravity_along_rail_mps2: float
    holding_force_N: float
    equilibrium_offset_deg: list[float]
    """Per hinge: 0, since a chain stands upright at qpos0 (module docstring)."""
    integrator: str
    timestep_s: float


def chain_report(model: str, mj: mujoco.MjModel, c: Chain) -> ChainValidation:
    """Return the analytic-vs-MuJoCo comparison of the chain ``c`` of links on a cart that ``extract.find_chain``
    found in ``model`` (compiled: ``mj``) (:class:`ChainValidation`)."""
    path = bundled.model_path(model)
    an = state_space(c)
    lin = linearised(mj, c)
    return ChainValidation(
        model=model,
        file=str(path),
        slider=c.slider,
        hinges=list(c.hinges),
        theta_signs=list(c.signs),
        params={"M_kg": c.M, "b_Nspm": c.b, "g_mps2": c.g, "links": [link.as_dict() for link in c.links]},
        **comparison(an, lin),
        controllable=pbh(an.A, an.B).holds,
        gravity_along_rail_mps2=c.g_along,
        holding_force_N=c.holding_force,
        equilibrium_offset_deg=[0.0] * len(c.links),
        integrator=linearize.integrator_name(mj),
        timestep_s=float(mj.opt.timestep),
    )


def report_lines(r: ChainValidation) -> list[str]:
    """Return a chain's validation as lines of text (after the model's line)."""
    links = r.params["links"]
    return [
        f"a chain of {len(links)} links on the cart: slider '{r.slider}', hinges "
        + ", ".join(
            f"'{h}' (theta{k + 1} = {s:+g} x qpos, relative to the link below)"
            for k, (h, s) in enumerate(zip(r.hinges, r.theta_signs))
        ),
        "cart: " + ", ".join(f"{n} = {r.params[n]:.6g}" for n in ("M_kg", "b_Nspm", "g_mps2")),
        *(f"link {k + 1}: " + ", ".join(f"{n} = {v:.6g}" for n, v in link.items()) for k, link in enumerate(links)),
        f"states: {', '.join(r.states)}; input u = force on the cart along +x, N",
        "A analytic:",
        fmt_matrix(r.A_analytic),
        "A MuJoCo:",
        fmt_matrix(r.A_mujoco),
        f"max relative difference: A {r.max_rel_diff_A:.2e}, B {r.max_rel_diff_B:.2e} (to each matrix's largest entry)",
        f"open-loop poles analytic: {fmt_poles(r.poles_analytic)}",
        f"open-loop poles MuJoCo:   {fmt_poles(r.poles_mujoco)}",
        f"controllable from the cart's force: {'yes' if r.controllable else 'no'}",
        *(
            [
                f"gravity has {r.gravity_along_rail_mps2:g} m/s^2 along the rail: the chain is linearised at rest "
                f"upright, held there by {r.holding_force_N:.6g} N on the cart (the force does not change A and B)"
            ]
            if r.gravity_along_rail_mps2
            else []
        ),
    ]
