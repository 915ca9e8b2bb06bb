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
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg

from invpend_mj.analysis.bounded_loop import (
    LADDER,
    MARGIN,
    RATE_FLOOR,
    SATURATION,
    SHIFTS,
    TOLERANCE_FRACTION,
    VERTICES,
    Loop,
    NoCertificate,
    loop_of,
)
from invpend_mj.controllers import StateFeedback
from invpend_mj.model.plant import Plant

LOST_GRID = 4001
"""Points of the braking curve's grid from 0 to theta_L."""

LOST_MARGIN = 1.001
"""The braking curve is raised by this factor (room for its quadrature and for the physics step)."""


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
