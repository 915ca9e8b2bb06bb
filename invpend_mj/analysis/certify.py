"""Certified early decisions for region-of-attraction runs: the answer of a run known before its end.

A region-of-attraction run (invpend_mj.analysis.roa) is brought back when it does not fall and |theta| <= 1 deg over the
last second. Two proofs let a batch stop a run early with the answer the full run would give
(docs/certificate.md has the argument, step by step):

* **brought back**: the state z is inside S = {z : z' P z <= rho}, a sublevel set of a quadratic Lyapunov
  function of the linearised closed loop, on which no limit is active (force, nozzle angle, nozzle rate, nozzle
  joint range) and the nonlinear loop's V = z' P z decays at least as exp(-2 alpha t). The nonlinear loop's
  Jacobian over S is enclosed by interval arithmetic (invpend_mj.analysis.intervals), so on S the loop is
  z' = A(z) z with A(z) in an interval matrix; V' <= -2 alpha V is checked at every vertex of that matrix
  (an eigenvalue problem per vertex), which holds it on all of S. A ladder of levels rho_0 > rho_1 > ... with
  their rates bounds the time to reach the level inside |theta| <= 0.99 deg; a run is decided when that time
  ends before the criterion's last second starts.
* **lost**: with the lateral force bounded by F_max and no cart friction, a pendulum at |theta| >= theta_L =
  atan(F_max / ((M + m) g)) moving away (theta theta_dot >= 0) accelerates away whatever the force
  (the static bound); it never comes back within 1 deg.

The loop's model is the cart-pendulum's rigid-body equations (doc 000 eqs (1)-(2) with the friction of
invpend_mj.params) with the parameters MuJoCo's model has (invpend_mj.model.extract), the force through the drive:
a motor on the cart; the nozzle's lateral force T sin(phi) with phi its servo's output (the pid element's kp,
kv on the nozzle's inertia J), or phi its setpoint itself where the nozzle follows it within one step (the
ideal nozzle). States that nothing feeds back and nothing depends on (x when the law ignores it, x_dot too
when also there is no cart friction) are left out. The proof is for the continuous-time loop that MuJoCo
integrates at its step h: the limits are used at MARGIN of their value and the decay rates at MARGIN of theirs,
which covers a step's discretisation; the tests compare the decisions with full runs.

A chain of links on a cart has its own equations (:func:`_chain_rates`) and no lost decisions. No certificate
(reason given; the runs then go to the end, falls still stop them) for laws with integral action, a limited
slide whose x the law does not feed back, a chain with gravity along its rail, or a linear loop that is not
asymptotically stable. A limited slide's x stays within 0.9 of the distance to its nearest end on the region
(and there is no lost decision: the limit's force is not bounded).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np
import scipy.linalg

from invpend_mj.analysis.intervals import Interval, Jet, asin, cos, sin
from invpend_mj.controllers import StateFeedback
from invpend_mj.model.bundled import pid_parameters
from invpend_mj.model.chain import Chain, find_chain
from invpend_mj.model.extract import find_cartpole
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
LOST_GRID = 4001
"""Points of the braking curve's grid from 0 to theta_L."""
LOST_MARGIN = 1.001
"""The braking curve is raised by this factor (room for its quadrature and for the physics step)."""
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
    if len(plant.hinges) > 1:
        chain = find_chain(model, plant.source)
        if chain.g_along != 0:
            raise NoCertificate(f"gravity along the rail ({chain.g_along:g} m/s^2): no certificate for a chain")
        return Loop("chain", None, gains, chain.states, min(ends), max(ends), slide_reach=reach, chain=chain)
    params = find_cartpole(model, plant.source, slider=plant.slider, hinge=plant.hinges[0]).params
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


@dataclass(frozen=True)
class Certificate:
    """A certified region and the proofs' numbers (see the module docstring).

    Attributes
    ----------
    loop : Loop
    P : numpy.ndarray
        The Lyapunov matrix over ``loop.states`` (SI units).
    levels : numpy.ndarray
        rho_0 > rho_1 > ... > rho_N: the ladder; rho_0 is the certified region, rho_N lies inside
        |theta| <= 0.99 deg.
    decay : numpy.ndarray
        alpha_i, 1/s: V' <= -2 alpha_i V on {V <= rho_i}, at MARGIN.
    lost : Lost
        The lost set (NO_LOST: no lost decisions).
    """

    loop: Loop
    P: np.ndarray
    levels: np.ndarray
    decay: np.ndarray
    lost: Lost

    @cached_property
    def _from_level(self) -> np.ndarray:
        """The time bound from each level rho_i down to rho_N, s (computed once: decisions ask every 50 ms)."""
        rho, alpha = self.levels, self.decay
        steps = np.log(rho[:-1] / rho[1:]) / (2 * alpha[:-1])
        return np.concatenate([np.cumsum(steps[::-1])[::-1], [0.0]])

    def time_to_criterion(self, v: np.ndarray) -> np.ndarray:
        """Return a bound on the time from V = ``v`` to the innermost level, s (inf outside the region)."""
        rho, alpha = self.levels, self.decay
        v = np.asarray(v, dtype=float)
        i = np.clip(np.searchsorted(-rho, -v) - 1, 0, len(rho) - 1)  # rho_{i+1} < v <= rho_i
        below = np.minimum(i + 1, len(rho) - 1)
        t = np.log(np.maximum(v, rho[-1]) / rho[below]) / (2 * alpha[i]) + self._from_level[below]
        return np.where(v <= rho[0], np.where(v <= rho[-1], 0.0, t), np.inf)

    def level_within(self, time: float) -> float:
        """Return the largest level V whose time bound to the innermost level (:meth:`time_to_criterion`) is at
        most ``time``, s: the set a run decides from its start when its criterion starts ``time`` s later (rho_0
        if the whole region's bound fits; 0 if ``time`` < 0)."""
        rho, alpha, bound = self.levels, self.decay, self._from_level
        if time < 0:
            return 0.0
        if bound[0] <= time:
            return float(rho[0])
        j = int(np.searchsorted(-bound, -time))  # the first level whose bound fits (bound falls to 0 at rho_N)
        # V in (rho_j, rho_{j-1}]: T(V) = ln(V / rho_j) / (2 alpha_{j-1}) + bound_j
        return float(min(rho[j - 1], rho[j] * math.exp(2 * alpha[j - 1] * (time - bound[j]))))

    def extent(self, state: str, level: float | None = None) -> float:
        """Return the largest |z_state| with the other states 0 inside {V <= level} (default rho_0, the region),
        rad, rad/s or m."""
        i = self.loop.states.index(state)
        return math.sqrt((self.levels[0] if level is None else level) / self.P[i, i])

    def slice_radius(self, a: str, b: str, angles: np.ndarray, level: float | None = None) -> np.ndarray:
        """Return the boundary of {V <= level} (default rho_0, the region) in the plane of states ``a``, ``b``
        (the others 0), as the radius along each direction (cos, sin) of ``angles``."""
        ia, ib = self.loop.states.index(a), self.loop.states.index(b)
        c, s = np.cos(angles), np.sin(angles)
        quad = self.P[ia, ia] * c * c + 2 * self.P[ia, ib] * c * s + self.P[ib, ib] * s * s
        return np.sqrt((self.levels[0] if level is None else level) / quad)


def certify(plant: Plant, law: StateFeedback) -> Certificate:
    """Return the certificate of a plant under a law, or raise NoCertificate (see the module docstring).

    P solves (A + beta I)' P + P (A + beta I) = -I, the Lyapunov equation of the linearised loop A shifted by a
    decay beta (a fraction SHIFTS of the loop's slowest pole's); of these the one whose region reaches
    farthest along theta is kept.
    """
    loop = loop_of(plant, law)
    n = len(loop.states)
    a, _ = loop.jacobian(np.zeros(n), 0.0)
    alpha0 = -float(np.linalg.eigvals(a).real.max())
    if alpha0 <= 0:
        raise NoCertificate(f"the linearised loop of {law.name} is not asymptotically stable: no certificate")
    found, reason = [], None
    for shift in SHIFTS:
        p = scipy.linalg.solve_continuous_lyapunov(a.T + shift * alpha0 * np.eye(n), -np.eye(n))
        try:
            found.append(_ladder(plant, loop, (p + p.T) / 2))
        except NoCertificate as e:
            reason = e
    if not found:
        raise reason or NoCertificate("no certificate")
    return max(found, key=lambda c: c.extent(c.loop.angles[0]))


def _ladder(plant: Plant, loop: Loop, p: np.ndarray) -> Certificate:
    """Return the certificate of Lyapunov matrix ``p``: its largest level and the ladder below it."""
    pinv = np.linalg.inv(p)
    chol = np.linalg.cholesky(p)
    chol_inv = np.linalg.inv(chol)
    k = loop.k
    i_angles = [loop.states.index(a) for a in loop.angles]

    def rate(rho: float) -> float:
        """Return the certified decay rate on {V <= rho}, or 0 where a limit but the force's may be active there
        or the force saturates to less than SATURATION of the command."""
        radii = np.sqrt(rho * np.diag(pinv))
        u_radius = math.sqrt(rho * k @ pinv @ k)
        if SATURATION * u_radius > MARGIN * loop.force_limit or radii[i_angles].max() > plant.fall_limit:
            return 0.0
        if "phi" in loop.states and radii[loop.states.index("phi")] > MARGIN * loop.nozzle_range:
            return 0.0
        if "x" in loop.states and radii[loop.states.index("x")] > MARGIN * loop.slide_reach:
            return 0.0
        try:
            lo, hi = loop.jacobian(radii, u_radius)
        except (ZeroDivisionError, ValueError):  # the box reaches a singularity (asin at +-1)
            return 0.0
        worst, u_rate = _worst_rate(lo, hi, p, chol, chol_inv, k, rho * pinv, radii)
        if loop.kind != "force" and math.isfinite(loop.slewmax):
            # the setpoint asin(sat(u)/T) moves at most at |u'| / (T cos(asin(sat(u)/T)))
            reach = min(u_radius, loop.force_peak)
            slope = 1.0 / (loop.thrust * math.sqrt(1.0 - (reach / loop.thrust) ** 2))
            if slope * u_rate > MARGIN * loop.slewmax:
                return 0.0
        return max(0.0, -worst / 2)

    inner = (TOLERANCE_FRACTION * math.radians(1.0)) ** 2 / pinv[i_angles, i_angles].max()  # every link within
    floor = RATE_FLOOR * rate(0.0)
    if floor <= 0:
        raise NoCertificate("the Lyapunov function does not decrease at the equilibrium: no certificate")
    lo_rho, hi_rho = inner * 1e-6, inner
    while rate(hi_rho) >= floor and hi_rho < 1e12 * inner:
        lo_rho, hi_rho = hi_rho, hi_rho * 4
    for _ in range(24):  # bisection in log rho: the largest level whose rate is above the floor
        mid = math.sqrt(lo_rho * hi_rho)
        lo_rho, hi_rho = (mid, hi_rho) if rate(mid) >= floor else (lo_rho, mid)
    levels = [lo_rho]
    while levels[-1] * LADDER > inner:
        levels.append(levels[-1] * LADDER)
    levels.append(min(inner, lo_rho))
    decay = np.array([MARGIN * rate(r) for r in levels])
    if not (decay > 0).all():
        raise NoCertificate("no level of the Lyapunov function keeps every limit inactive: no certificate")
    return Certificate(loop, p, np.array(levels), decay, lost_set(loop))


def _worst_rate(
    lo: np.ndarray,
    hi: np.ndarray,
    p: np.ndarray,
    chol: np.ndarray,
    chol_inv: np.ndarray,
    k: np.ndarray,
    cov: np.ndarray,
    radii: np.ndarray,
) -> tuple[float, float]:
    """Return bounds on max z' S z / z' P z (S = A' P + P A: V' = z' S z) and on max |u'| = |k A z| over
    A in the interval matrix [lo, hi] and z in the set {z' cov^-1 z <= 1} (inside the box |z| <= radii).

    Both are convex in A, so over the matrices whose uncertain entries are those of a chosen few (the others at
    their centre) their maxima are at a vertex, each checked (an eigenvalue problem per vertex). The entries are
    the VERTICES of largest weight (all of a single pendulum's); each other entry adds at most its share
    D = r e_i e_j' (r its radius): in w = L' z (P = L L'), V = w'w and w' = L' A L^-T w, so the ratio is the
    largest eigenvalue of the symmetric part of 2 L' A L^-T, which D moves by at most 2 ||L' D L^-T||_2 =
    2 r ||L' e_i|| ||L^-1 e_j||, its weight (Weyl's inequality; the triangle inequality over the entries, or at
    most 2 || |L'| R |L^-T| ||_2 for all of them, R their radii: the spectral norm of a matrix is at most that
    of any nonnegative matrix above its absolute value); and |k A z| by at most |k| R |z| <= |k| R radii."""
    centre, radius = (lo + hi) / 2, np.where(hi > lo, (hi - lo) / 2, 0.0)
    weight = radius * np.linalg.norm(chol, axis=1)[:, None] * np.linalg.norm(chol_inv, axis=0)[None, :]
    order = np.argsort(weight, axis=None)[::-1]
    chosen = np.zeros(weight.size, dtype=bool)
    chosen[order[: min(VERTICES, np.count_nonzero(weight))]] = True
    chosen = chosen.reshape(weight.shape)
    vertices = _vertices(np.where(chosen, lo, centre), np.where(chosen, hi, centre))
    sym = np.swapaxes(vertices, 1, 2) @ p + p @ vertices
    worst = float(np.linalg.eigvalsh(chol_inv @ sym @ chol_inv.T).max())  # max of z' S z / z' P z
    ka = k @ vertices
    u_rate = math.sqrt(float(np.einsum("vi,ij,vj->v", ka, cov, ka).max()))
    rest = np.where(chosen, 0.0, radius)
    if rest.any():
        norm = float(np.linalg.norm(np.abs(chol.T) @ rest @ np.abs(chol_inv.T), 2))
        worst += 2 * min(norm, float(np.where(chosen, 0.0, weight).sum()))
        u_rate += float(np.abs(k) @ rest @ radii)
    return worst, u_rate


def _vertices(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Return the vertices of the interval matrix [lo, hi] (each uncertain entry at either end), stacked."""
    free = np.nonzero(hi > lo)
    ends = np.array(list(itertools.product((False, True), repeat=len(free[0]))), dtype=bool)  # (2^n x n)
    out = np.repeat(lo[None], len(ends), axis=0)
    out[:, free[0], free[1]] = np.where(ends, hi[free], lo[free])
    return out


@dataclass(frozen=True)
class Lost:
    """The proof that a run is lost (see the module docstring): past ``theta`` (theta_L, rad) moving away, or
    below it moving toward it with theta_dot^2 / 2 above ``energy`` (the braking curve E*, rad^2/s^2, on the
    grid ``angles``, rad, from 0 to theta_L)."""

    theta: float
    angles: np.ndarray
    energy: np.ndarray

    def __call__(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """Return which states (theta, theta_dot) are proven lost."""
        a = np.abs(theta)
        away = theta * theta_dot >= 0
        # E* falls with theta: its value at the grid point below bounds it between the two
        below = self.energy[np.clip(np.searchsorted(self.angles, a, side="right") - 1, 0, len(self.angles) - 1)]
        return away & ((a >= self.theta) | (theta_dot * theta_dot / 2 > below))


NO_LOST = Lost(math.inf, np.zeros(1), np.full(1, math.inf))


def lost_set(loop: Loop) -> Lost:
    """Return the lost set of a loop whose lateral force is bounded by F_max, with no cart or hinge friction and
    no slide limit (NO_LOST otherwise).

    theta_L = atan(F_max / ((M + m) g)): at rest past it the largest force cannot hold the pendulum. Below it,
    moving toward it (theta, theta_dot > 0), theta'' >= a(theta) - b(theta) E with E = theta_dot^2 / 2 whatever
    the force (F = +F_max gives the least theta''), so E(theta) stays above the braking curve E* of
    dE*/dtheta = a - b E*, E*(theta_L) = 0, from any state above it: the run reaches theta_L still moving away.
    E*(theta) = int_theta^theta_L exp(int_theta^phi b) (-a(phi)) dphi, by the trapezoid rule on a fine grid,
    raised by LOST_MARGIN.
    """
    p = loop.params
    if p is None:  # a chain: no lost proof (the runs that cannot come back fall)
        return NO_LOST
    if p.b != 0 or p.c != 0 or not math.isfinite(loop.force_peak) or math.isfinite(loop.slide_reach):
        return NO_LOST
    force = (1 + 1e-3) * loop.force_peak  # the nozzle's soft joint limit may overshoot a little
    if loop.kind != "force":
        force = min(force, loop.thrust)
    theta_l = math.atan(force / ((p.M + p.m) * p.g))
    th = np.linspace(0.0, theta_l, LOST_GRID)
    s, c = np.sin(th), np.cos(th)
    ml = p.m * p.l
    det = (p.M + p.m) * (p.I + ml * p.l) - ml * ml * c * c
    a = ((p.M + p.m) * ml * p.g * s - ml * c * force) / det
    b = 2 * ml * ml * s * c / det
    step = np.diff(th)
    big_b = np.concatenate([[0.0], np.cumsum(step * (b[1:] + b[:-1]) / 2)])  # int_0^theta b
    weight = np.exp(big_b - big_b[-1]) * -a  # exp(int_theta_L^phi b) (-a(phi)): E* = exp(B_L - B(theta)) int
    tail = np.concatenate([np.cumsum((step * (weight[1:] + weight[:-1]) / 2)[::-1])[::-1], [0.0]])
    energy = LOST_MARGIN * np.exp(big_b[-1] - big_b) * tail
    return Lost(theta_l, th, energy)


class Decider:
    """The decisions of a certificate for the runs of a batch (``batch.run_batch``'s ``decide``): 1 brought
    back, -1 lost, 0 not known yet, for runs of ``duration`` s whose criterion looks at their last ``tail`` s."""

    def __init__(self, certificate: Certificate, plant: Plant, duration: float, tail: float = 1.0) -> None:
        self.certificate, self.deadline = certificate, duration - tail
        loop = certificate.loop
        model = plant.model
        self.nozzle = None
        if plant.drive == "nozzle":
            joint = model.actuator_trnid[plant.actuator, 0]
            self.nozzle = (
                int(model.jnt_qposadr[joint]),
                int(model.jnt_dofadr[joint]),
                int(model.actuator_actadr[plant.actuator]),
                plant.actuator,
            )
        self.columns = [(*plant.state_names, "phi", "phi_dot").index(s) for s in loop.states]
        self.rate = plant.state_names.index(f"{plant.angle}_dot")  # the (first) link's rate, for the lost set

    def __call__(self, state: tuple, qpos, qvel, act, ctrl, t: float, active: np.ndarray | None = None) -> np.ndarray:
        """Return the verdicts of every row (``active``, the rows whose runs go on, is not needed: all are
        computed at once)."""
        c = self.certificate
        theta, theta_dot = state[1], state[self.rate]
        columns = list(state)
        ok = np.ones(len(theta), dtype=bool)
        if self.nozzle is not None:
            iq, iv, ia, iu = self.nozzle
            columns += [qpos[:, iq], qvel[:, iv]]
            if ia >= 0:  # the rate limiter has caught up: the setpoint state is the command
                ok = np.abs(act[:, ia] - ctrl[:, iu]) <= LAG
        z = np.column_stack([columns[i] for i in self.columns])
        v = ((z @ c.P) * z).sum(axis=1)
        back = ok & (v <= c.levels[0])
        if back.any():  # the time bound only where it can decide (asked every 50 ms: kept cheap)
            back &= t + c.time_to_criterion(v) <= self.deadline
        verdict = back.astype(np.int8)
        if math.isfinite(c.lost.theta):
            verdict -= c.lost(theta, theta_dot)
        return verdict


def decider(
    certificates: list[Certificate | None], plants: list[Plant], duration: float, tail: float = 1.0
) -> Callable[..., np.ndarray] | None:
    """Return the ``decide`` of a batch whose simulation i has ``certificates[i]`` (None: no decisions) on
    ``plants[i]``, or None if none has one."""
    parts: list[tuple[Decider, slice | np.ndarray]] = []
    for cert in {id(c): c for c in certificates if c is not None}.values():
        found = np.flatnonzero([c is cert for c in certificates])
        contiguous = found[-1] - found[0] + 1 == len(found)  # a case's rows of a batch: a view, not a copy
        rows = slice(int(found[0]), int(found[-1]) + 1) if contiguous else found
        parts.append((Decider(cert, plants[int(found[0])], duration, tail), rows))
    if not parts:
        return None
    if len(parts) == 1 and isinstance(parts[0][1], slice) and parts[0][1] == slice(0, len(certificates)):
        return parts[0][0]

    def decide(state: tuple, qpos, qvel, act, ctrl, t: float, active: np.ndarray) -> np.ndarray:
        out = np.zeros(len(certificates), dtype=np.int8)
        for d, rows in parts:
            if not active[rows].any():  # this certificate's runs have all ended: nothing to decide
                continue
            out[rows] = d(
                tuple(s[rows] for s in state), qpos[rows], qvel[rows], None if act is None else act[rows], ctrl[rows], t
            )
        return out

    return decide
