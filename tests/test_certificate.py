"""The region-of-attraction certificate (invpend_mj.analysis.certify, docs/certificate.md) against independent values:
interval enclosures against sampled values and finite differences, the certificate's equations against MuJoCo's
accelerations, its linearisation against the analytic model, its inequalities recomputed (scipy's optimiser for
the largest command on the set), the braking curve against its differential equation, and its decisions against
full runs."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from invpend_mj.analysis import bounded_loop, certify, decisions, roa, roa_map, roa_sweep
from invpend_mj.analysis.intervals import Interval, Jet, asin, cos, sin
from invpend_mj.design import laws
from invpend_mj.linear import analytic, lagrangian
from invpend_mj.model.allocation import nozzle_setpoint
from invpend_mj.model.plant import load_plant
from invpend_mj.sim.batch import run_batch

AIRCRAFT_LAW = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
CASES = ("force_unbounded", "position_limit", "position_rate_limit", "nozzle_dynamics")  # doc 000's four
CART = ("cartpole_katupitiya", "lqr")
GYMNASIUM = str(Path(__file__).parent / "data" / "gymnasium_inverted_pendulum.xml")  # a slide with a range, friction
CHAINS = [str(Path(__file__).parent / "data" / f"dm_control_cartpole_{n}_poles.xml") for n in ("two", "three")]


def _subjects():
    """(name, plant, law): doc 000's four limit cases and a cart-pendulum design."""
    plants = roa_sweep.sweep_plants()
    out = [(c, plants[c], AIRCRAFT_LAW) for c in CASES]
    out.append(("cart", load_plant(CART[0]), laws.design_law(*CART, {})))
    return out


SUBJECTS = _subjects()
NO_LIMITS = [("no_limits", roa_sweep.sweep_plants()["no_limits"], AIRCRAFT_LAW)]  # case (i)'s other reading: |Z| <= T
PLUGIN = [  # case (iv) with the mujoco.pid plugin for the native pid element (issue 36)
    ("nozzle_dynamics_plugin", roa_sweep.sweep_plants(limits="nozzle_dynamics", rate_limiter="plugin")["nozzle_dynamics"],
     AIRCRAFT_LAW)
]
CHAIN_SUBJECTS = [(Path(c).stem, load_plant(c), laws.design_law(c, "lqr", {})) for c in CHAINS]
EQUATIONS = [
    *SUBJECTS,
    *NO_LIMITS,
    *PLUGIN,
    ("gymnasium", load_plant(GYMNASIUM), laws.design_law(GYMNASIUM, "lqr", {})),
    *CHAIN_SUBJECTS,  # a slide with a range and damping, hinge damping; two and three links
]
CERTIFICATES = {name: certify.certify(plant, law) for name, plant, law in EQUATIONS}


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-2.0, 2.0), st.floats(0.0, 0.5), st.floats(-0.9, 0.9), st.floats(0.0, 0.05), st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
)
def test_intervals_enclose_values_and_derivatives(x0, xw, y0, yw, fx, fy):
    def f(x, y, sin_, cos_, asin_):
        return sin_(x) * y / (2.0 + cos_(x)) + asin_(y) * x

    xi = Jet.variable(Interval(x0 - xw, x0 + xw), 0, 2)
    yi = Jet.variable(Interval(y0 - yw, y0 + yw), 1, 2)
    box = f(xi, yi, sin, cos, asin)
    x, y = x0 - xw + 2 * xw * fx, y0 - yw + 2 * yw * fy  # a point of the box
    value = f(x, y, math.sin, math.cos, math.asin)
    eps = 1e-6
    dx = (f(x + eps, y, math.sin, math.cos, math.asin) - f(x - eps, y, math.sin, math.cos, math.asin)) / (2 * eps)
    dy = (f(x, y + eps, math.sin, math.cos, math.asin) - f(x, y - eps, math.sin, math.cos, math.asin)) / (2 * eps)
    for v, enclosure in ((value, box.value), (dx, box.d[0]), (dy, box.d[1])):
        assert enclosure.lo - 1e-7 <= v <= enclosure.hi + 1e-7


def _points(cert: certify.Certificate, n: int, rng, on_edge: bool = False) -> np.ndarray:
    """Return n random states of the certified set (on its edge V = rho_0 if ``on_edge``)."""
    d = rng.normal(size=(n, len(cert.loop.states)))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = np.ones(n) if on_edge else rng.uniform(0, 1, n) ** (1 / len(cert.loop.states))
    chol = np.linalg.cholesky(cert.P)  # P = L L': z = sqrt(rho) r L^-T d has z' P z = rho r^2
    return math.sqrt(cert.levels[0]) * r[:, None] * np.linalg.solve(chol.T, d.T).T


def _mujoco_rates(plant, loop: bounded_loop.Loop, z: np.ndarray) -> np.ndarray:
    """Return z' of the loop's states at z from MuJoCo's own dynamics (mj_forward), the law's command applied
    through the plant's actuator as a run applies it."""
    m = plant.model
    d = mujoco.MjData(m)
    plant.reset(d)
    s = dict(zip(loop.states, z))
    names = plant.state_names  # x, the angles, x_dot, their rates
    values = [s.get(name, 0.0) for name in names]
    nh = len(plant.hinges)
    plant.set_state(d.qpos, d.qvel, values)  # the one state writer of runs and batches
    u = -sum(loop.gains.get(name, 0.0) * val for name, val in zip(names, values))
    iphi = None
    if plant.drive == "force":
        d.ctrl[plant.actuator] = np.clip(u, *plant.force_range) / plant.force_per_ctrl
    else:
        setpoint = nozzle_setpoint(float(u), plant.thrust, plant.nozzle_limit)
        d.ctrl[plant.actuator] = setpoint
        d.act[m.actuator_actadr[plant.actuator]] = setpoint  # the rate limiter caught up
        joint = m.actuator_trnid[plant.actuator, 0]
        iphi, dphi = m.jnt_qposadr[joint], m.jnt_dofadr[joint]
        d.qpos[iphi] = s.get("phi", setpoint)  # the ideal nozzle sits at its setpoint
        d.qvel[dphi] = s.get("phi_dot", 0.0)
    mujoco.mj_forward(m, d)
    rate = {names[0]: d.qvel[plant.dof_x], names[nh + 1]: d.qacc[plant.dof_x]}
    for k, (iv, sgn) in enumerate(zip(plant.dof_thetas, plant.theta_signs)):
        rate[names[1 + k]], rate[names[nh + 2 + k]] = sgn * d.qvel[iv], sgn * d.qacc[iv]
    if iphi is not None:
        rate.update(phi=d.qvel[dphi], phi_dot=d.qacc[dphi])
    return np.array([rate[name] for name in loop.states])


@pytest.mark.parametrize("name", [s[0] for s in EQUATIONS])
def test_the_certificates_equations_are_mujocos(name):
    cert = CERTIFICATES[name]
    plant = next(p for n, p, _ in EQUATIONS if n == name)
    loop = cert.loop
    for z in _points(cert, 20, np.random.default_rng(3)):
        n = len(z)
        jets = [Jet(Interval.of(v), tuple(Interval.of(0.0) for _ in range(n))) for v in z]
        u = -float(loop.k @ z)
        limit = loop.force_limit
        force = Jet(Interval.of(float(np.clip(u, -limit, limit))), tuple(Interval.of(0.0) for _ in range(n)))
        ours = np.array([r.value.lo for r in loop.rates(jets, force)])
        assert ours == pytest.approx(_mujoco_rates(plant, loop, z), rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", [s[0] for s in CHAIN_SUBJECTS])
def test_a_chains_equations_are_mujocos_far_from_upright(name):
    # the certified set is small; the equations must hold wherever a run goes: links up to 60 deg either way,
    # 3 rad/s, the cart moving at 1 m/s, the force unsaturated and saturated
    loop = CERTIFICATES[name].loop
    plant = next(p for n, p, _ in CHAIN_SUBJECTS if n == name)
    n = len(loop.states)
    nh = len(plant.hinges)
    rng = np.random.default_rng(9)
    zero = tuple(Interval.of(0.0) for _ in range(n))
    for _ in range(40):
        z = np.concatenate([[rng.uniform(-0.5, 0.5)], rng.uniform(-1.05, 1.05, nh), [rng.uniform(-1, 1)],
                            rng.uniform(-3, 3, nh)])
        u = float(np.clip(-(loop.k @ z), -loop.force_limit, loop.force_limit))
        ours = np.array([r.value.lo for r in loop.rates([Jet(Interval.of(v), zero) for v in z],
                                                        Jet(Interval.of(u), zero))])
        assert ours == pytest.approx(_mujoco_rates(plant, loop, z), rel=1e-6, abs=1e-9)


def test_the_linearisation_is_the_analytic_models():
    cert = CERTIFICATES["cart"]
    a, _ = cert.loop.jacobian(np.zeros(4), 0.0)
    lin = analytic.state_space(cert.loop.params)
    k = np.array([cert.loop.gains[s] for s in ("x", "theta", "x_dot", "theta_dot")])
    assert cert.loop.states == ("x", "theta", "x_dot", "theta_dot")
    assert a == pytest.approx(lin.A - lin.B @ k[None, :], rel=1e-12, abs=1e-12)
    for name, _, _ in CHAIN_SUBJECTS:  # a chain's: its Lagrangian's linear model (invpend_mj.model.chain)
        loop = CERTIFICATES[name].loop
        a, _ = loop.jacobian(np.zeros(len(loop.states)), 0.0)
        lin = lagrangian.state_space(loop.chain)
        assert loop.states == lin.states
        k = np.array([loop.gains[s] for s in lin.states])
        assert a == pytest.approx(lin.A - lin.B @ k[None, :], rel=1e-10, abs=1e-10)


@pytest.mark.parametrize("name", [s[0] for s in EQUATIONS])
def test_the_certified_set_keeps_its_inequalities(name):
    cert = CERTIFICATES[name]
    plant = next(p for n, p, _ in EQUATIONS if n == name)
    loop, p, rho = cert.loop, cert.P, cert.levels[0]
    k = loop.k
    # the largest command on the set, by scipy's optimiser, against the closed form the certificate uses
    scale = np.sqrt(rho / np.diag(p))  # the optimiser works on z / scale
    best = scipy.optimize.minimize(
        lambda y: -(k @ (y * scale)) / abs(k @ scale),
        np.full(len(k), 0.1),
        constraints=[{"type": "ineq", "fun": lambda y: 1.0 - (y * scale) @ p @ (y * scale) / rho}],
        tol=1e-12,
    )
    z = best.x * scale
    z *= math.sqrt(rho / (z @ p @ z))  # onto the edge
    u_radius = math.sqrt(rho * k @ np.linalg.inv(p) @ k)
    assert k @ z == pytest.approx(u_radius, rel=1e-5)
    assert bounded_loop.SATURATION * u_radius <= bounded_loop.MARGIN * loop.force_limit
    # the vertex inequalities, recomputed with scipy's generalised eigensolver at every vertex of the Jacobian's
    # interval matrix (a chain's 2^18: batched, in scipy's Cholesky factor's frame; past that, 20000 at random)
    radii = np.sqrt(rho * np.diag(np.linalg.inv(p)))
    lo, hi = loop.jacobian(radii, u_radius)
    free = np.nonzero(hi > lo)
    if len(free[0]) <= 12:
        worst = max(scipy.linalg.eigh(v.T @ p + p @ v, p, eigvals_only=True).max() for v in certify._vertices(lo, hi))
    else:
        li = scipy.linalg.inv(scipy.linalg.cholesky(p, lower=True))
        rng = np.random.default_rng(7)
        count = len(free[0])
        ends = ((np.arange(2**count)[:, None] >> np.arange(count)) & 1).astype(bool) if count <= 18 else (
            rng.random((20000, count)) < 0.5)
        worst = -math.inf
        for part in np.array_split(ends, max(1, len(ends) // 20000)):
            v = np.repeat(lo[None], len(part), axis=0)
            v[:, free[0], free[1]] = np.where(part, hi[free], lo[free])
            worst = max(worst, float(np.linalg.eigvalsh(li @ (np.swapaxes(v, 1, 2) @ p + p @ v) @ li.T).max()))
    assert worst <= -2 * cert.decay[0] / bounded_loop.MARGIN * (1 - 1e-9)
    # MuJoCo's z' at points of the set: inside [lo, hi] z, V decaying at the certified rate, the setpoint's
    # rate within the slew limit
    rng = np.random.default_rng(5)
    for z in np.vstack([_points(cert, 30, rng), _points(cert, 300, rng, on_edge=True)]):
        rate = _mujoco_rates(plant, loop, z)
        lower = np.minimum(lo * z, hi * z).sum(axis=1)
        upper = np.maximum(lo * z, hi * z).sum(axis=1)
        scale = 1e-9 * np.abs(rate).max()
        assert np.all(lower - scale <= rate) and np.all(rate <= upper + scale)
        assert 2 * z @ p @ rate <= -2 * cert.decay[0] * (z @ p @ z)
        if loop.kind != "force" and math.isfinite(loop.slewmax):
            u, u_dot = -(k @ z), -(k @ rate)
            setpoint_rate = u_dot / math.sqrt(loop.thrust**2 - u**2) if abs(u) < loop.force_limit else 0.0
            assert abs(setpoint_rate) <= bounded_loop.MARGIN * loop.slewmax
    if "x" in loop.states:
        assert radii[loop.states.index("x")] <= bounded_loop.MARGIN * loop.slide_reach


def test_the_braking_curve_solves_its_equation_and_a_run_above_it_is_lost():
    cert = CERTIFICATES["position_limit"]
    lost, pp = cert.lost, cert.loop.params
    force = (1 + 1e-3) * cert.loop.force_limit
    assert math.tan(lost.theta) == pytest.approx(force / ((pp.M + pp.m) * pp.g), rel=1e-12)
    th, e = lost.angles, lost.energy / certify.LOST_MARGIN
    s, c = np.sin(th), np.cos(th)
    ml = pp.m * pp.l
    det = (pp.M + pp.m) * (pp.I + ml * pp.l) - (ml * c) ** 2
    a = ((pp.M + pp.m) * ml * pp.g * s - ml * c * force) / det
    b = 2 * ml * ml * s * c / det
    assert e[-1] == 0.0 and np.all(np.diff(e) < 0)
    assert np.gradient(e, th)[1:-1] == pytest.approx((a - b * e)[1:-1], rel=1e-4, abs=1e-7)
    # MuJoCo: 1 % above the curve at a third of theta_L the run falls; the decision says lost there at once
    plant = roa_sweep.sweep_plants(limits="position_limit")["position_limit"]
    i = len(th) // 3
    w = math.sqrt(2 * lost.energy[i]) * 1.01
    out = run_batch(plant, AIRCRAFT_LAW, np.array([[0.0, th[i], 0.0, w]]), duration=20.0)
    assert not roa.brought_back(out)[0]
    assert lost(np.array([th[i] + 1e-4]), np.array([w]))[0]


@pytest.mark.parametrize("name, n, duration", [
    *[(s[0], 100, 6.0) for s in SUBJECTS + NO_LIMITS + PLUGIN],
    *[(s[0], 100, 20.0) for s in CHAIN_SUBJECTS],  # (a chain's small certified set is reached later)
    *[pytest.param(s[0], 2000, 20.0, marks=pytest.mark.long) for s in SUBJECTS],
])
def test_decisions_equal_full_runs_on_random_states(name, n, duration):
    # n random initial states, a quarter within 0.05 deg of the boundary along theta0, each run to the end and
    # with its decisions. The suite runs 100 of 6 s per case (the criterion is the last second's, the decisions'
    # time bound counts to 5 s); `pytest -m long` (CI) the 2000 per case at the full 20 s: 10000 full
    # runs, about 4.5 minutes on 2 cores
    plant, law = next((p, lw) for nm, p, lw in SUBJECTS + NO_LIMITS + PLUGIN + CHAIN_SUBJECTS if nm == name)
    check = roa_map.check_decisions(plant, law, CERTIFICATES[name], n, duration, seed=2026 if n >= 2000 else 11)
    assert check.mismatches == 0
    assert (check.stop == "back").mean() > 0.2 and 0.1 < check.full.mean() < 0.9
    near = slice(n - n // 4, n)  # both outcomes lie next to the boundary
    assert check.full[near].any() and not check.full[near].all()
    if duration == roa.DURATION:  # and in 20 s the runs there are decided too (in 6 s most linger to the end)
        assert (check.stop[near] == "back").any()
    assert check.mean_stop_s < 0.7 * duration  # they end early


def test_a_force_range_longer_one_way_saturates_the_certificate_at_its_shorter_end(tmp_path):
    text = load_plant(CART[0]).xml
    path = tmp_path / "lopsided.xml"
    path.write_text(text.replace('ctrlrange="-100 100"', 'ctrlrange="-40 100"'))
    loop = bounded_loop.loop_of(load_plant(str(path)), laws.design_law(str(path), "lqr", {}))
    assert (loop.force_limit, loop.force_peak) == (40.0, 100.0)
    lost = certify.lost_set(loop)
    pp = loop.params
    assert math.tan(lost.theta) == pytest.approx(1.001 * 100.0 / ((pp.M + pp.m) * pp.g), rel=1e-12)


def test_no_certificate_says_why():
    law = laws.design_law("cartpole_katupitiya", "pole-placement-integral", {})
    plant = load_plant("cartpole_katupitiya")
    with pytest.raises(bounded_loop.NoCertificate, match="integral"):
        certify.certify(plant, law)
    # a sweep keeps the reason as the exception, and its JSON says it
    reason = roa.certify_cases({"force_limit": plant}, law)["force_limit"]
    assert isinstance(reason, bounded_loop.NoCertificate)
    assert roa_sweep.certificate_json(reason, 0.1) == {"none": f"{law.name} integrates x: no certificate for integral action"}


def test_a_short_run_certifies_no_more_than_its_runs_bring_back():
    # issue 29: with --duration-s 2 the certificate reported its whole region (10.2 deg for no_limits, 12 s from
    # its edge to the final band) where the runs bring back 2.5 deg. A run of 2 s is decided only from the set
    # whose time bound ends before its last second: the reach reported is that set's, the decided search is the
    # brute force's, and a full run from each case's certified reach is brought back
    duration = 2.0
    plants = roa_sweep.sweep_plants()
    decided = roa_sweep.sweep("vectored_nozzle_aircraft", plants, AIRCRAFT_LAW, resolution_deg=0.05, duration=duration)
    full = roa_sweep.sweep(
        "vectored_nozzle_aircraft", plants, AIRCRAFT_LAW, resolution_deg=0.05, duration=duration, exhaustive=True
    )
    assert decided.roa_deg == full.roa_deg and decided.certificates == full.certificates
    reach = {c: math.radians(j["theta0_deg"]) for c, j in full.certificates.items()}
    for case, theta in reach.items():
        assert theta < math.radians(full.brackets_deg[case][-1][1])  # below the first angle not brought back
        cert = CERTIFICATES[case]  # the same plant's
        i = cert.loop.states.index("theta")
        v = cert.P[i, i] * theta**2
        assert v < cert.levels[0]  # 2 s is shorter than the bound from the region's edge (2.9 to 14 s)
        assert cert.time_to_criterion(v) <= duration - 1.0 + 1e-9  # decided at its start
        assert cert.time_to_criterion(v * (1 + 1e-6)) > duration - 1.0  # and the largest such level
    x0 = np.zeros((len(reach), 4))
    x0[:, 1] = list(reach.values())
    back = [roa.brought_back(run_batch(plants[c], AIRCRAFT_LAW, x0[[i]], duration=duration))[0]
            for i, c in enumerate(reach)]
    assert all(back), dict(zip(reach, back))
