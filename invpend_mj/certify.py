"""Certified early decisions for region-of-attraction runs: the answer of a run known before its end.

A region-of-attraction run (invpend_mj.roa) is brought back when it does not fall and |theta| <= 1 deg over the
last second. Two proofs let a batch stop a run early with the answer the full run would give
(docs/certificate.md has the argument, step by step):

* **brought back**: the state z is inside S = {z : z' P z <= rho}, a sublevel set of a quadratic Lyapunov
  function of the linearised closed loop, on which no limit is active (force, nozzle angle, nozzle rate, nozzle
  joint range) and the nonlinear loop's V = z' P z decays at least as exp(-2 alpha t). The nonlinear loop's
  Jacobian over S is enclosed by interval arithmetic (invpend_mj.intervals), so on S the loop is
  z' = A(z) z with A(z) in an interval matrix; V' <= -2 alpha V is checked at every vertex of that matrix
  (an eigenvalue problem per vertex), which holds it on all of S. A ladder of levels rho_0 > rho_1 > ... with
  their rates bounds the time to reach the level inside |theta| <= 0.99 deg; a run is decided when that time
  ends before the criterion's last second starts.
* **lost**: with the lateral force bounded by F_max and no cart friction, a pendulum at |theta| >= theta_L =
  atan(F_max / ((M + m) g)) moving away (theta theta_dot >= 0) accelerates away whatever the force
  (the static bound); it never comes back within 1 deg.

The loop's model is the cart-pendulum's rigid-body equations (doc 000 eqs (1)-(2) with the friction of
invpend_mj.params) with the parameters MuJoCo's model has (invpend_mj.extract), the force through the drive:
a motor on the cart; the nozzle's lateral force T sin(phi) with phi its servo's output (the pid element's kp,
kv on the nozzle's inertia J), or phi its setpoint itself where the nozzle follows it within one step (the
ideal nozzle). States that nothing feeds back and nothing depends on (x when the law ignores it, x_dot too
when also there is no cart friction) are left out. The proof is for the continuous-time loop that MuJoCo
integrates at its step h: the limits are used at MARGIN of their value and the decay rates at MARGIN of theirs,
which covers a step's discretisation; the tests compare the decisions with full runs.

No certificate (reason given; the runs then go to the end, falls still stop them) for chains, laws with
integral action, a limited slide whose x the law does not feed back, or a linear loop that is not asymptotically
stable. A limited slide's x stays within 0.9 of the distance to its nearest end on the region (and there is no
lost decision: the limit's force is not bounded).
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

from .controllers import StateFeedback
from .extract import find_cartpole
from .intervals import Interval, Jet, asin, cos, sin
from .params import PlantParams
from .plant import Plant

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


class NoCertificate(Exception):
    """This plant and law have no certificate; the message says why."""


@dataclass(frozen=True)
class Loop:
    """The closed loop a certificate is for (see the module docstring)."""

    kind: str  # "force", "ideal" (nozzle at its setpoint) or "servo" (nozzle servo)
    params: PlantParams
    gains: dict[str, float]  # u = -sum(gains[s] * s) over the plant's x, theta, x_dot, theta_dot
    states: tuple[str, ...]  # the states kept, among x, theta, x_dot, theta_dot, phi, phi_dot
    force_limit: float  # |u| the limits allow either way (cart force, or T sin(nozzle limit)); inf if none
    force_peak: float  # the largest |force| either way (the lost set's F_max)
    thrust: float = 0.0
    servo: tuple[float, float, float] = (0.0, 0.0, 1.0)  # kp, kv, J
    slewmax: float = math.inf
    nozzle_range: float = math.inf  # the nozzle joint's range, rad
    slide_reach: float = math.inf  # |x| at which the slide's limit acts, m

    @property
    def k(self) -> np.ndarray:
        """The gains on the kept states (u = -k z)."""
        return np.array([self.gains.get(s, 0.0) for s in self.states])

    def rates(self, z: list[Jet], u: Jet) -> list[Jet]:
        """Return z' for the kept states ``z`` and the force command ``u`` (its own Jet: its range over a set
        is tighter than the one its gains would give from the states' box)."""
        p, zero = self.params, u * 0.0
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


def loop_of(plant: Plant, law: StateFeedback) -> Loop:
    """Return the closed loop of a single-pendulum plant under a state-feedback law, or raise NoCertificate."""
    if len(plant.hinges) != 1:
        raise NoCertificate("a chain of links: no certificate (its runs go to the end)")
    if law.k_i != 0.0:
        raise NoCertificate(f"{law.name} integrates {law.integral_of}: no certificate for integral action")
    model = plant.model
    params = find_cartpole(model, plant.source, slider=plant.slider, hinge=plant.hinges[0]).params
    gains = dict(zip(law.states, np.asarray(law.K, dtype=float)))
    unknown = [s for s, k in gains.items() if k != 0 and s not in ("x", "theta", "x_dot", "theta_dot")]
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
    keep_v = keep_x or gains.get("x_dot", 0.0) != 0 or params.b != 0
    states = tuple(s for s, kept in (("x", keep_x), ("theta", True), ("x_dot", keep_v), ("theta_dot", True)) if kept)
    if plant.drive == "force":
        ends = [abs(f) for f in plant.force_range]  # a range may reach farther one way than the other
        return Loop("force", params, gains, states, min(ends), max(ends), slide_reach=reach)
    i = plant.actuator
    joint = model.actuator_trnid[i, 0]
    kp, kv = -model.actuator_biasprm[i, 1], -model.actuator_biasprm[i, 2]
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

    def extent(self, state: str) -> float:
        """Return the largest |z_state| with the other states 0 inside the region (rad, rad/s or m)."""
        i = self.loop.states.index(state)
        return math.sqrt(self.levels[0] / self.P[i, i])

    def slice_radius(self, a: str, b: str, angles: np.ndarray) -> np.ndarray:
        """Return the region's boundary in the plane of states ``a``, ``b`` (the others 0), as the radius
        along each direction (cos, sin) of ``angles``."""
        ia, ib = self.loop.states.index(a), self.loop.states.index(b)
        c, s = np.cos(angles), np.sin(angles)
        quad = self.P[ia, ia] * c * c + 2 * self.P[ia, ib] * c * s + self.P[ib, ib] * s * s
        return np.sqrt(self.levels[0] / quad)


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
    return max(found, key=lambda c: c.extent("theta"))


def _ladder(plant: Plant, loop: Loop, p: np.ndarray) -> Certificate:
    """Return the certificate of Lyapunov matrix ``p``: its largest level and the ladder below it."""
    pinv = np.linalg.inv(p)
    chol_inv = np.linalg.inv(np.linalg.cholesky(p))
    k = loop.k
    i_theta = loop.states.index("theta")

    def rate(rho: float) -> float:
        """Return the certified decay rate on {V <= rho}, or 0 where a limit but the force's may be active there
        or the force saturates to less than SATURATION of the command."""
        radii = np.sqrt(rho * np.diag(pinv))
        u_radius = math.sqrt(rho * k @ pinv @ k)
        if SATURATION * u_radius > MARGIN * loop.force_limit or radii[i_theta] > plant.fall_limit:
            return 0.0
        if "phi" in loop.states and radii[loop.states.index("phi")] > MARGIN * loop.nozzle_range:
            return 0.0
        if "x" in loop.states and radii[loop.states.index("x")] > MARGIN * loop.slide_reach:
            return 0.0
        try:
            lo, hi = loop.jacobian(radii, u_radius)
        except (ZeroDivisionError, ValueError):  # the box reaches a singularity (asin at +-1)
            return 0.0
        vertices = _vertices(lo, hi)  # on the set z' = A(z) z with A(z) in their hull
        sym = np.swapaxes(vertices, 1, 2) @ p + p @ vertices
        worst = float(np.linalg.eigvalsh(chol_inv @ sym @ chol_inv.T).max())  # max of z' S z / z' P z
        ka = k @ vertices
        u_rate = math.sqrt(rho * float(np.einsum("vi,ij,vj->v", ka, pinv, ka).max()))  # max |u'| = |k A(z) z|
        if loop.kind != "force" and math.isfinite(loop.slewmax):
            # the setpoint asin(sat(u)/T) moves at most at |u'| / (T cos(asin(sat(u)/T)))
            reach = min(u_radius, loop.force_peak)
            slope = 1.0 / (loop.thrust * math.sqrt(1.0 - (reach / loop.thrust) ** 2))
            if slope * u_rate > MARGIN * loop.slewmax:
                return 0.0
        return max(0.0, -worst / 2)

    inner = (TOLERANCE_FRACTION * math.radians(1.0)) ** 2 / pinv[i_theta, i_theta]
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


def _vertices(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Return the vertices of the interval matrix [lo, hi] (each uncertain entry at either end), stacked."""
    free = np.nonzero(hi > lo)
    if len(free[0]) > 12:
        raise NoCertificate(f"{len(free[0])} uncertain entries of the loop's Jacobian: too many vertices")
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
        self.columns = [("x", "theta", "x_dot", "theta_dot", "phi", "phi_dot").index(s) for s in loop.states]

    def __call__(self, state: tuple, qpos, qvel, act, ctrl, t: float) -> np.ndarray:
        c = self.certificate
        theta, theta_dot = state[1], state[3]
        columns = list(state)
        ok = np.ones(len(theta), dtype=bool)
        if self.nozzle is not None:
            iq, iv, ia, iu = self.nozzle
            columns += [qpos[:, iq], qvel[:, iv]]
            if ia >= 0:  # the rate limiter has caught up: the setpoint state is the command
                ok = np.abs(act[:, ia] - ctrl[:, iu]) <= LAG
        z = np.column_stack([columns[i] for i in self.columns])
        v = np.einsum("ni,ij,nj->n", z, c.P, z)
        back = ok & (v <= c.levels[0]) & (t + c.time_to_criterion(v) <= self.deadline)
        lost = c.lost(theta, theta_dot)
        return back.astype(np.int8) - lost.astype(np.int8)


def decider(
    certificates: list[Certificate | None], plants: list[Plant], duration: float, tail: float = 1.0
) -> Callable[..., np.ndarray] | None:
    """Return the ``decide`` of a batch whose simulation i has ``certificates[i]`` (None: no decisions) on
    ``plants[i]``, or None if none has one."""
    parts = []
    for cert in {id(c): c for c in certificates if c is not None}.values():
        rows = np.flatnonzero([c is cert for c in certificates])
        parts.append((Decider(cert, plants[rows[0]], duration, tail), rows))
    if not parts:
        return None
    if len(parts) == 1 and len(parts[0][1]) == len(certificates):
        return parts[0][0]

    def decide(state: tuple, qpos, qvel, act, ctrl, t: float) -> np.ndarray:
        out = np.zeros(len(certificates), dtype=np.int8)
        for d, rows in parts:
            out[rows] = d(
                tuple(s[rows] for s in state), qpos[rows], qvel[rows], None if act is None else act[rows], ctrl[rows], t
            )
        return out

    return decide
