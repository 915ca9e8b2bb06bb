"""The closed loop a certificate is proven on (docs/certificate.md): the plant's equations with the law and every
limit of the run (force bounds, the nozzle's range, rate limit and servo), as functions of interval arithmetic
(invpend_mj.analysis.intervals), for a cart-pendulum, a chain of links on a cart, or doc 000's aircraft.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from invpend_mj.analysis.intervals import Interval, Jet, asin, cos, sin
from invpend_mj.controllers import StateFeedback
from invpend_mj.model.bundled import pid_parameters
from invpend_mj.model.chain import Chain
from invpend_mj.model.plant import Plant
from invpend_mj.params import PlantParams

MARGIN = 0.9
"""Fraction of each limit and of each decay rate the decisions use (room for the physics step)."""

TOLERANCE_FRACTION = 0.99
"""The innermost level lies inside |theta| <= 0.99 of the criterion's 1 deg."""

RATE_FLOOR = 0.05
"""The outermost level is where the certified decay rate falls to this fraction of the linear loop's."""

LADDER = 0.8
"""Ratio of successive levels of the ladder."""

SATURATION = 0.25
"""Inside the region the force may saturate, down to this fraction of the command (sat(u) / u)."""

SHIFTS = (0.0, 0.3, 0.6, 0.85)
"""The decays beta tried for P, as fractions of the linearised loop's slowest."""

LAG = 1e-12
"""|act - ctrl| below which a nozzle's rate limiter is taken as not lagging, rad."""

VERTICES = 12
"""At most this many uncertain entries of the loop's Jacobian are taken at their ends, vertex by vertex (2^12
vertices); the others (a chain's) are bounded by their weight (:func:`_worst_rate`)."""


class NoCertificate(Exception):
    """This plant and law have no certificate; the message says why."""


@dataclass(frozen=True)
class Loop:
    """The closed loop a certificate is for (see the module docstring)."""

    kind: str  # "force", "ideal" (nozzle at its setpoint), "servo" (nozzle servo) or "chain" (a chain of links)
    params: PlantParams | None  # the single pendulum's (None for a chain: ``chain``)
    gains: dict[str, float]  # u = -sum(gains[s] * s) over the plant's states (x, theta, x_dot, theta_dot, a chain's)
    states: tuple[str, ...]  # the states kept, among the plant's and phi, phi_dot
    force_limit: float  # |u| the limits allow either way (cart force, or T sin(nozzle limit)); inf if none
    force_peak: float  # the largest |force| either way (the lost set's F_max)
    thrust: float = 0.0
    servo: tuple[float, float, float] = (0.0, 0.0, 1.0)  # kp, kv, J
    slewmax: float = math.inf
    nozzle_range: float = math.inf  # the nozzle joint's range, rad
    slide_reach: float = math.inf  # |x| at which the slide's limit acts, m
    chain: Chain | None = None

    @property
    def angles(self) -> tuple[str, ...]:
        """The link angles among the states: ("theta",), or a chain's ("theta1", ..., "thetaN")."""
        return tuple(s for s in self.states if s.startswith("theta") and not s.endswith("_dot"))

    @property
    def k(self) -> np.ndarray:
        """The gains on the kept states (u = -k z)."""
        return np.array([self.gains.get(s, 0.0) for s in self.states])

    def rates(self, z: list[Jet], u: Jet) -> list[Jet]:
        """Return z' for the kept states ``z`` and the force command ``u`` (its own Jet: its range over a set
        is tighter than the one its gains would give from the states' box)."""
        if self.chain is not None:
            return _chain_rates(self.chain, z, u)
        p, zero = self.params, u * 0.0
        assert p is not None
        s = dict(zip(self.states, z))
        th, om, v = s["theta"], s["theta_dot"], s.get("x_dot", zero)
        if self.kind == "servo":
            kp, kv, inertia = self.servo
            force = self.thrust * sin(s["phi"])
            phi_acc = (kp * (asin(u / self.thrust) - s["phi"]) - kv * s["phi_dot"]) / inertia
        else:
            force = u
        sn, cs = sin(th), cos(th)
        ml = p.m * p.l
        n1 = force + ml * sn * om * om - p.b * v  # doc 000 eqs (1)-(2), the friction of PlantParams
        n2 = ml * p.g * sn - p.c * om
        det = (p.M + p.m) * (p.I + ml * p.l) - ml * ml * cs * cs
        derivative = {
            "x": v,
            "theta": om,
            "x_dot": ((p.I + ml * p.l) * n1 - ml * cs * n2) / det,
            "theta_dot": ((p.M + p.m) * n2 - ml * cs * n1) / det,
        }
        if self.kind == "servo":
            derivative.update(phi=s["phi_dot"], phi_dot=phi_acc)
        return [derivative[name] for name in self.states]

    def jacobian(self, radii: np.ndarray, u_radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Return (lo, hi): an enclosure of the loop's mean Jacobian along the ray from 0 to any point of a set
        inside the box |z_i| <= radii_i on which the command u = -k z stays within +-u_radius (radii 0: the
        linearisation, lo = hi).

        The force is the command saturated, sat(u): along the ray its slope is 1, then 0 past the limit, so its
        mean is sat(u) / u, in [beta, 1] with beta = min(1, MARGIN limit / u_radius) (the limit taken at MARGIN:
        a smaller beta), and its value within +-min(u_radius, the largest force). The force's Jet carries that interval
        times -k as its derivative; it enters every derivative once, as a factor, so each mean stays inside
        the product of the intervals."""
        n = len(self.states)
        z = [Jet.variable(Interval(-r, r), i, n) for i, r in enumerate(radii)]
        limit = MARGIN * self.force_limit
        beta = Interval(min(1.0, limit / u_radius) if u_radius > 0 else 1.0, 1.0)
        reach = min(u_radius, self.force_peak)  # the force itself reaches the real limit
        u = Jet(Interval(-reach, reach), tuple(beta * -k for k in self.k))
        rows = self.rates(z, u)
        lo = np.array([[d.lo for d in r.d] for r in rows])
        hi = np.array([[d.hi for d in r.d] for r in rows])
        return lo, hi


def _chain_rates(chain: Chain, z: list[Jet], u: Jet) -> list[Jet]:
    """Return z' of a chain on a cart (z in ``chain.states``) under the force ``u``: its rigid-body equations
    (the Lagrangian of invpend_mj.model.chain, all terms kept), solved for the accelerations by Gaussian elimination.

    In q = (x, phi), phi_k = theta_1 + ... + theta_k the links' absolute angles, with a_ik, s_k = sum_i m_i a_ik
    and W = a' diag(m) a as in invpend_mj.model.chain: the mass matrix is M_xx = M + sum m, M_x,phik = s_k cos phi_k,
    M_phij,phik = W_jk cos(phi_j - phi_k) + I_j delta_jk, and the forces are u + sum_k s_k sin(phi_k) phi_k'^2
    along x and g s_j sin(phi_j) - sum_k W_jk sin(phi_j - phi_k) phi_k'^2 on phi_j. In theta (phi = S theta):
    S' M S plus the hinges' armature, S' times those forces, less the slide's and hinges' damping."""
    n = len(chain.links)
    links = chain.links
    lever = [[links[k].L if k < i else (link.c if k == i else 0.0) for k in range(n)] for i, link in enumerate(links)]
    m = [link.m for link in links]
    s = [sum(m[i] * lever[i][k] for i in range(n)) for k in range(n)]
    w = [[sum(m[i] * lever[i][j] * lever[i][k] for i in range(n)) for k in range(n)] for j in range(n)]
    theta, rates = z[1 : n + 1], z[n + 2 :]
    phi, omega = [theta[0]], [rates[0]]
    for k in range(1, n):
        phi.append(phi[-1] + theta[k])
        omega.append(omega[-1] + rates[k])
    sin_phi, cos_phi = [sin(a) for a in phi], [cos(a) for a in phi]
    spin = [o * o for o in omega]
    zero = u * 0.0  # the Jets' 0: sums start from it, constants add to it
    mass = [[zero + (chain.M + sum(m))] + [cos_phi[k] * s[k] for k in range(n)]]
    for j in range(n):
        mass.append(
            [
                cos_phi[j] * s[j],
                *(cos(phi[j] - phi[k]) * w[j][k] if k != j else zero + (w[j][j] + links[j].I) for k in range(n)),
            ]
        )
    force = [u + sum((sin_phi[k] * spin[k] * s[k] for k in range(n)), zero)]
    for j in range(n):
        pull = sin_phi[j] * (chain.g * s[j])
        force.append(pull - sum((sin(phi[j] - phi[k]) * spin[k] * w[j][k] for k in range(n) if k != j), zero))
    # to theta: row i of S' sums the rows of i and above (S lower-triangular ones), column k likewise
    size = n + 1
    group = [[0], *[list(range(i, size)) for i in range(1, size)]]
    a = [[sum((mass[r][c] for r in group[i] for c in group[j]), zero) for j in range(size)] for i in range(size)]
    damping = [chain.b, *(link.damping for link in links)]
    velocity = [z[n + 1], *rates]
    rhs = [sum((force[r] for r in group[i]), zero) - velocity[i] * damping[i] for i in range(size)]
    for i in range(1, size):
        a[i][i] = a[i][i] + links[i - 1].armature
    for col in range(size):  # elimination without pivoting: the mass matrix is positive definite
        for row in range(col + 1, size):
            factor = a[row][col] / a[col][col]
            for c in range(col + 1, size):
                a[row][c] = a[row][c] - factor * a[col][c]
            rhs[row] = rhs[row] - factor * rhs[col]
    acc: list[Jet] = [zero] * size
    for row in reversed(range(size)):
        total = rhs[row]
        for c in range(row + 1, size):
            total = total - a[row][c] * acc[c]
        acc[row] = total / a[row][row]
    return [*z[n + 1 :], *acc]


def loop_of(plant: Plant, law: StateFeedback) -> Loop:
    """Return the closed loop of a plant (a single pendulum or a chain of links on a cart) under a state-feedback
    law, or raise NoCertificate."""
    if law.k_i != 0.0:
        raise NoCertificate(f"{law.name} integrates {law.integral_of}: no certificate for integral action")
    model = plant.model
    gains = dict(zip(law.states, np.asarray(law.K, dtype=float)))
    unknown = [s for s, k in gains.items() if k != 0 and s not in plant.state_names]
    if unknown:
        raise NoCertificate(f"{law.name} feeds back {unknown[0]}: not a state of the certificate's loop")
    keep_x = gains.get("x", 0.0) != 0
    slide = plant.model.dof_jntid[plant.dof_x]
    reach = math.inf  # how far x may go before the slide's limit acts
    if model.jnt_limited[slide]:
        lo, hi = model.jnt_range[slide] - plant.x_ref
        reach = min(-lo, hi) - model.jnt_margin[slide]
        if not keep_x or reach <= 0:
            raise NoCertificate(f"{plant.slider} has a range and {law.name} does not hold x inside it: no certificate")
    ends = [abs(f) for f in plant.force_range]  # a range may reach farther one way than the other
    chain = plant.chain  # the cart and its links as the plant found them
    if chain is None:
        raise NoCertificate(f"{plant.source}: a free airframe: no certificate (its loop has no cart-pendulum model)")
    if len(chain.links) > 1:
        if chain.g_along != 0:
            raise NoCertificate(f"gravity along the rail ({chain.g_along:g} m/s^2): no certificate for a chain")
        return Loop("chain", None, gains, chain.states, min(ends), max(ends), slide_reach=reach, chain=chain)
    params = chain.params
    keep_v = keep_x or gains.get("x_dot", 0.0) != 0 or params.b != 0
    states = tuple(s for s, kept in (("x", keep_x), ("theta", True), ("x_dot", keep_v), ("theta_dot", True)) if kept)
    if plant.drive == "force":
        return Loop("force", params, gains, states, min(ends), max(ends), slide_reach=reach)
    i = plant.actuator
    joint = model.actuator_trnid[i, 0]
    kp, kv, _ = pid_parameters(model, i, plant.xml)  # the native pid element's, or the pid plugin's
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dof = model.jnt_dofadr[joint]
    inertia = float(full[dof, dof])
    h = model.opt.timestep
    actearly = bool(model.actuator_actearly[i])
    common = dict(
        slide_reach=reach,
        thrust=plant.thrust,
        # a limiter that may cross the whole setpoint range in one step never binds
        slewmax=plant.slewmax if 0 < plant.slewmax * h < 2 * plant.nozzle_limit * (1 - 1e-9) else math.inf,
        nozzle_range=float(np.abs(model.jnt_range[joint]).min()) if model.jnt_limited[joint] else math.inf,
    )
    limit = plant.thrust * math.sin(min(plant.nozzle_limit, math.pi / 2))
    if actearly and kp * h * h / inertia >= 1.0:  # the ideal nozzle: at its setpoint within the step
        return Loop("ideal", params, gains, states, limit, limit, **common)  # type: ignore[arg-type]
    return Loop(
        "servo",
        params,
        gains,
        (*states, "phi", "phi_dot"),
        limit,
        limit,
        servo=(kp, kv, inertia),
        **common,  # type: ignore[arg-type]
    )
