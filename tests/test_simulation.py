"""Closed-loop runs on MuJoCo against independent solutions of the documents' nonlinear equations,
batched runs against one-by-one runs, and the region of attraction against static bounds."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import run_cli
from scipy.integrate import solve_ivp

from invpend_mj.analysis import certify, roa, roa_map, roa_sweep
from invpend_mj.app import scenario
from invpend_mj.controllers import StateFeedback, pd_aircraft
from invpend_mj.design import laws
from invpend_mj.documents.doc000 import PARAMS as DOC000
from invpend_mj.documents.doc000 import THRUST_N as DOC000_THRUST_N
from invpend_mj.documents.doc001 import PARAMS as DOC001
from invpend_mj.documents.doc002 import PARAMS as DOC002
from invpend_mj.errors import InputError
from invpend_mj.io import mcapread
from invpend_mj.linear import analytic
from invpend_mj.model import bundled
from invpend_mj.model.plant import Plant, load_plant, plant_from_model
from invpend_mj.sim import batch, simulate, twin
from invpend_mj.sim.signals import Disturbance, Noise, Reference
from invpend_mj.sim.simulate import RunConfig
from invpend_mj.sim.steps import law_force, law_gains


def cart_pendulum_ode(p, law, reference, x0, *, duration, period, force_limit):
    """Integrate (M+m) x'' + m l (th'' cos th - th'^2 sin th) = u - b x',
    m l x'' cos th + (m l^2 + I) th'' - m g l sin th = -c th'  (doc 002 eqs (2.6)-(2.7);
    doc 000 eqs (5)-(6) with M = 0) with scipy, the law held over each period (sample and hold)."""
    def f(t, s, u):
        x, th, xd, thd = s
        mass = np.array([[p.M + p.m, p.m * p.l * math.cos(th)], [p.m * p.l * math.cos(th), p.m * p.l ** 2 + p.I]])
        rhs = np.array([u - p.b * xd + p.m * p.l * thd ** 2 * math.sin(th), p.m * p.g * p.l * math.sin(th) - p.c * thd])
        return [xd, thd, *np.linalg.solve(mass, rhs)]
    force, s, out = law_force(law_gains(law), law.k_r, law.k_i), np.array(x0, float), [np.array(x0, float)]
    for k in range(round(duration / period)):
        u = force(s, float(reference(np.array(k * period))), 0.0)
        u = min(max(u, -force_limit), force_limit)
        s = solve_ivp(f, (k * period, (k + 1) * period), s, args=(u,), rtol=1e-10, atol=1e-12).y[:, -1]
        out.append(s)
    return np.array(out)


CASES = {
    # doc 002 Task 2 from 2 deg; doc 001 Table 1's unit step; doc 000's U = 50932 N (ideal nozzle, +-20 deg)
    "doc002": (scenario.Scenario("cartpole_katupitiya", "pole-placement", timestep=1e-4,
                                 config=RunConfig(duration=10, control_period=1e-3,
                                                  initial={"theta": math.radians(2)})), DOC002),
    "doc001": (scenario.Scenario("cartpole_hamidi1973", "three-state", timestep=1e-4,
                                 config=RunConfig(duration=10, control_period=1e-3, reference=Reference(1.0))), DOC001),
    # doc 000 at h = 20 us: its massless carriage drifts 64 m, and MuJoCo's first-order error in x is
    # ~ 4 mm x (h / 1 ms) (measured: 4.0e-3 m at 1 ms, 3.5e-4 at 0.1 ms, 2.5e-5 at 20 us)
    "doc000": (scenario.Scenario("vectored_nozzle_aircraft", "pd-aircraft", nozzle="ideal", limits="position",
                                 timestep=2e-5, config=RunConfig(duration=10, control_period=1e-3,
                                                                 reference=Reference(50932.0))), DOC000),
}


@pytest.mark.parametrize("case", list(CASES))
def test_mujoco_run_matches_an_independent_nonlinear_solution(case):
    sc, params = CASES[case]
    out = scenario.execute(sc, with_twin=False)
    assert out.result.stop == "finished"
    x0 = [sc.config.initial.get(s, 0.0) for s in ("x", "theta", "x_dot", "theta_dot")]
    ref = cart_pendulum_ode(params, out.law, sc.config.reference, x0, duration=10.0, period=1e-3,
                            force_limit=out.plant.force_limit)
    every = round(1e-3 / out.result.h)
    theta, x = out.result["theta_rad"][::every], out.result["x_m"][::every]
    # the bound, 1e-4 rad and 1e-4 m; first-order integrator error at h (see CASES)
    assert np.abs(theta - ref[:, 1]).max() < 1e-4
    assert np.abs(x - ref[:, 0]).max() < 1e-4


@pytest.mark.parametrize("model, controller", [("vectored_nozzle_aircraft", "pd-aircraft"),
                                               ("cartpole_katupitiya", "pole-placement")])
def test_batched_runs_equal_one_by_one_runs_bit_for_bit(model, controller):
    law = laws.design_law(model, controller, {})
    plant = load_plant(model)
    theta0 = np.radians(np.linspace(-12, 12, 9))
    rates = np.radians(np.linspace(5, -5, 9))
    X0 = np.column_stack([np.zeros(9), theta0, np.zeros(9), rates])
    got = batch.run_batch(plant, law, X0, duration=1.5, nthread=2)
    for i in range(9):
        r = simulate.run(plant, law, RunConfig(duration=1.5, initial={"theta": theta0[i], "theta_dot": rates[i]}))
        one = [r["x_m"][-1], r["theta_rad"][-1], r["x_dot_mps"][-1], r["theta_dot_radps"][-1]]
        assert np.array_equal(got.final[i], one)


def test_batch_of_model_variants_equals_each_variant_alone():
    law = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
    plants = {c: p for c, p in roa_sweep.sweep_plants().items() if p.drive == "nozzle"}  # one actuator layout
    X0 = np.tile([0.0, math.radians(14), 0.0, 0.0], (len(plants), 1))
    mixed = batch.run_batch(list(plants.values()), law, X0, duration=2.0)
    for i, p in enumerate(plants.values()):
        alone = batch.run_batch(p, law, X0[:1], duration=2.0)
        assert np.array_equal(mixed.final[i], alone.final[0])


def _variant(model: str, edit) -> Plant:
    """Return the Plant of a bundled model after ``edit(spec)``."""
    spec = bundled.load_spec(model)
    edit(spec)
    return plant_from_model(bundled.compile_spec(spec, model), model, spec.to_xml())


@pytest.mark.parametrize("model, controller, edit, same", [
    # 1.3 x the thrust: from 10 deg the nozzle saturates, so the lateral force is 1.3 x larger
    ("vectored_nozzle_aircraft", "pd-aircraft",
     lambda spec: setattr(spec.keys[0], "ctrl", [0.0, 1.3 * DOC000_THRUST_N]),
     False),
    # 2.5 x the gear: ctrl = u / 2.5, so the force on the cart, and the run, are the base model's (to rounding)
    ("cartpole_katupitiya", "pole-placement", lambda spec: setattr(spec.actuators[0], "gear", [2.5, 0, 0, 0, 0, 0]),
     True),
])
def test_a_batch_of_variants_with_their_own_thrust_or_gear_equals_each_run_alone(model, controller, edit, same):
    # each simulation allocates its force with its own plant's thrust (asin(Z / T)) or gear (u / gear)
    law = laws.design_law(model, controller, {})
    plants = [load_plant(model), _variant(model, edit)]
    assert (plants[0].thrust, plants[0].force_per_ctrl) != (plants[1].thrust, plants[1].force_per_ctrl)
    X0 = np.tile([0.0, math.radians(10), 0.0, 0.0], (2, 1))
    mixed = batch.run_batch(plants, law, X0, duration=1.5)
    finals = []
    for p in plants:  # the reference: one-by-one runs, each on its own plant
        r = simulate.run(p, law, RunConfig(duration=1.5, initial={"theta": math.radians(10)}))
        finals.append([r["x_m"][-1], r["theta_rad"][-1], r["x_dot_mps"][-1], r["theta_dot_radps"][-1]])
    assert np.array_equal(mixed.final, np.array(finals))
    assert np.allclose(mixed.final[1], mixed.final[0], rtol=1e-12, atol=1e-15) == same


def test_region_of_attraction_converges_below_the_static_bounds():
    law = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
    plants = roa_sweep.sweep_plants()
    certificates = roa.certify_cases(plants, law)  # runs end at their certified decisions (tests/test_certificate.py)
    res = roa.roa_along_theta(plants, law, resolution=math.radians(0.1), certificates=certificates)
    mg = DOC000.m * DOC000.g
    for case, brackets in res.brackets.items():
        for (lo, hi), (lo2, hi2) in zip(brackets, brackets[1:]):
            assert lo <= lo2 <= hi2 <= hi  # each refinement nests in the previous bracket
        assert brackets[-1][1] - brackets[-1][0] <= math.radians(0.1)
        assert res.contiguous[case]
    # Static bound: the pendulum can be held at theta only if max |Z| >= m g tan(theta).
    no_limit_bound = math.atan(DOC000_THRUST_N / mg)  # |Z| <= T: 45 deg
    pos_bound = math.atan(DOC000_THRUST_N * math.sin(math.radians(20)) / mg)  # 18.88 deg
    assert no_limit_bound - math.radians(0.5) < res.roa["no_limits"] <= no_limit_bound
    assert pos_bound - math.radians(0.5) < res.roa["position_limit"] <= pos_bound
    # each added limit shrinks the region; with Z unbounded (no static bound below 90 deg) it reaches past 45 deg
    assert (res.roa["force_unbounded"] > res.roa["no_limits"] > res.roa["position_limit"]
            > res.roa["position_rate_limit"] > res.roa["nozzle_dynamics"])
    assert res.roa["force_unbounded"] > no_limit_bound + math.radians(10)
    # refined 5x (0.02 deg, a different grid sequence), each result stays inside the coarse final bracket
    fine = roa.roa_along_theta(plants, law, resolution=math.radians(0.02), certificates=certificates)
    for case, brackets in res.brackets.items():
        lo, hi = brackets[-1]
        width = fine.brackets[case][-1][1] - fine.brackets[case][-1][0]
        assert lo <= fine.roa[case] < hi and width <= math.radians(0.02)
    # a search started from a narrower bracket (a coarser step's answer): where its ends bracket the boundary it
    # lands in the same final bracket of the coarse search, in fewer runs; where they do not (both past it, both
    # short of it) it is the search from the full bracket, bracket for bracket
    start = roa.theta_brackets(plants, certificates)
    coarse = {c: b[-1] for c, b in res.brackets.items()}
    wrong = {c: (hi + math.radians(1), hi + math.radians(2)) if i % 2 else (lo / 2, lo * 0.9)
             for i, (c, (lo, hi)) in enumerate(coarse.items())}
    for near in (coarse, wrong):
        got = roa.largest_brought_back(plants, law, roa.along_theta(plants), start, near=near,
                                       resolution=math.radians(0.02), certificates=certificates)
        for case, (lo, hi) in coarse.items():
            if near is wrong:
                assert got.brackets[case] == fine.brackets[case]
            else:
                assert lo <= got.roa[case] < hi and got.runs[case] < fine.runs[case]


def test_roa_map_mirrors_only_what_odd_symmetry_gives():
    law = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
    plant = load_plant("vectored_nozzle_aircraft", nozzle="ideal")
    th, w = np.radians(np.linspace(-18, 18, 5)), np.radians(np.linspace(-20, 20, 5))
    m = roa_map.roa_map(plant, law, th, w, duration=8.0)
    T, W = np.meshgrid(th, w)
    direct = roa.brought_back(batch.run_batch(plant, law, np.column_stack(
        [np.zeros(T.size), T.ravel(), np.zeros(T.size), W.ravel()]), duration=8.0)).reshape(T.shape)
    assert np.array_equal(m.ok, direct)
    assert m.ok.any() and not m.ok.all()


def test_an_impulse_on_the_bob_is_recovered_and_matches_the_linear_twin():
    push = Disturbance("impulse", "pendulum", 0.02, 1.0)
    sc = scenario.Scenario("cartpole_hamidi1973", "three-state", config=RunConfig(duration=6, disturbances=(push,)))
    out = scenario.execute(sc)
    delivered = out.result["disturbance_pendulum_N"].sum() * out.result.h
    assert delivered == pytest.approx(0.02, rel=1e-12)
    assert out.result.stop == "finished" and abs(out.result["theta_rad"][-1]) < 1e-3
    peak = np.abs(out.twin["theta"]).max()
    assert out.summary.linear_max_abs_diff_theta_rad < 0.02 * peak  # small push: near-linear


def test_a_run_that_falls_stops_and_says_when():
    sc = scenario.Scenario("vectored_nozzle_aircraft", "pd-aircraft",
                           config=RunConfig(duration=20, initial={"theta": math.radians(30)}))
    out = scenario.execute(sc, with_twin=False)
    assert out.result.stop == "fell" and out.summary.fell
    assert "fell at t = " in out.result.message and out.result["t_s"][-1] < 20
    assert abs(out.result["theta_rad"][-1]) > math.radians(80)


def test_linear_twin_in_blocks_equals_one_python_control_call(monkeypatch):
    sc = scenario.Scenario("cartpole_katupitiya", "pole-placement-integral",
                           config=RunConfig(duration=3, reference=Reference(0.5), control_period=0.005,
                                            disturbances=(Disturbance("impulse", "cart", 0.3, 0.7),)))
    whole = scenario.execute(sc).twin
    monkeypatch.setattr(twin, "BLOCK", 7)
    blocks = scenario.execute(sc).twin
    for key in ("x", "theta", "u"):
        np.testing.assert_allclose(blocks[key], whole[key], rtol=0, atol=1e-12)


def test_a_batch_over_a_grid_of_gains_equals_each_design_alone():
    laws = [pd_aircraft(analytic.state_space(DOC000), omega_z=w) for w in (1.0, 1.5, 2.0, 3.0)]
    plant = load_plant("vectored_nozzle_aircraft")
    X0 = np.tile([0.0, math.radians(5), 0.0, 0.0], (4, 1))
    grid = batch.run_batch(plant, laws, X0, duration=1.5)
    for i, law in enumerate(laws):
        r = simulate.run(plant, law, RunConfig(duration=1.5, initial={"theta": math.radians(5)}))
        last = [r["x_m"][-1], r["theta_rad"][-1], r["x_dot_mps"][-1], r["theta_dot_radps"][-1]]
        assert np.array_equal(grid.final[i], last)


def test_noise_is_seeded_and_has_the_asked_spread():
    def run(seed):
        sc = scenario.Scenario("cartpole_katupitiya", "pole-placement", config=RunConfig(
            duration=2.0, initial={"theta": 0.02}, noise=Noise({"theta": 1e-3, "x": 2e-4}), seed=seed))
        return scenario.execute(sc)
    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a.result.data, b.result.data) and not np.array_equal(a.result.data, c.result.data)
    # the law read the state plus the noise: u_cmd + K x (the true x) = -K n, whose spread the stds give
    k = law_gains(a.law)  # STATES order: x, theta, x_dot, theta_dot
    true = np.column_stack([a.result[c] for c in ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps")])
    residual = a.result["u_cmd_N"] + true @ np.array(k)
    expected = math.hypot(k[0] * 2e-4, k[1] * 1e-3)  # 2001 samples: the std is known to ~3 %
    assert abs(residual.std() / expected - 1) < 0.1
    # the linear twin reads the same noise, so the two still agree closely
    assert a.summary.linear_max_abs_diff_theta_rad < 1e-3


def test_a_mujoco_instability_stops_the_run_and_says_so(write_xml):
    path = write_xml("""<mujoco><option timestep="0.001"/><worldbody>
      <body name="cart"><joint name="slider" type="slide" axis="1 0 0"/><geom type="box" size=".1 .1 .1" mass="1"/>
        <body name="pole"><joint name="hinge" type="hinge" axis="0 1 0" range="-85 85"/>
          <geom type="capsule" fromto="0 0 0 0 0 .5" size=".02" mass=".1"/></body></body></worldbody>
      <actuator><motor name="u" joint="slider"/></actuator></mujoco>""")
    law = StateFeedback("huge", ("theta",), np.array([-1e14]))  # u = 1e14 theta: far past anything stable
    sc = scenario.Scenario(str(path), "lqr", config=RunConfig(duration=1.0, initial={"theta": 0.1}), law=law)
    out = scenario.execute(sc, with_twin=False)
    assert out.result.stop in ("warning", "non-finite")
    assert "t = " in out.result.message and out.result["t_s"][-1] < 0.1


def test_a_batch_refuses_an_empty_grid_and_a_duration_that_is_not_positive():
    plant = load_plant("cartpole_katupitiya")
    law = laws.design_law("cartpole_katupitiya", "lqr", {})
    with pytest.raises(InputError, match="expected a positive finite time"):
        batch.run_batch(plant, law, np.zeros((3, 4)), duration=-1.0)
    with pytest.raises(InputError, match=r"expected \(nsim >= 1\) x 4"):
        batch.run_batch(plant, law, np.zeros((0, 4)), duration=1.0)


def test_a_run_refuses_less_than_a_step_and_a_record_no_memory_holds():
    plant = load_plant("cartpole_katupitiya")
    law = laws.design_law("cartpole_katupitiya", "lqr", {})
    with pytest.raises(InputError, match=r"at least one physics step \(0.001 s\)"):
        simulate.run(plant, law, RunConfig(duration=1e-4))
    with pytest.raises(InputError, match="GiB, more than half this machine's"):  # 1e12 steps: ~200 TB
        simulate.run(plant, law, RunConfig(duration=1e9))


def test_a_batch_stops_as_a_single_run_does_and_a_reset_is_not_brought_back():
    # x_dot0 = 1e15 m/s: MuJoCo finds a huge qvel and resets the simulation to its initial state,
    # which then looks perfectly balanced; a single run stops on it, and so must a batch
    law = laws.design_law("cartpole_katupitiya", "pole-placement", {})
    plant = load_plant("cartpole_katupitiya")
    X0 = np.array([[0.0, 0.0, 1e15, 0.0], [0.0, 1.5, 0.0, 0.0], [0.0, 0.02, 0.0, 0.0]])
    got = batch.run_batch(plant, law, X0, duration=6.0)
    names = ("x", "theta", "x_dot", "theta_dot")
    alone = [simulate.run(plant, law, RunConfig(duration=6.0, initial=dict(zip(names, x0)))) for x0 in X0]
    assert list(got.stop) == [r.stop for r in alone] == ["warning", "fell", "finished"]
    assert list(roa.brought_back(got)) == [False, False, True]


def _sampled_exact(model: str, params, config: RunConfig, out) -> np.ndarray:
    """theta of the documents' equations with the run's law held over each 1 ms step, by solve_ivp (rtol 1e-10)."""
    x0 = [config.initial.get(s, 0.0) for s in ("x", "theta", "x_dot", "theta_dot")]
    return cart_pendulum_ode(params, out.law, config.reference, x0, duration=config.duration, period=1e-3,
                             force_limit=out.plant.force_limit)[:, 1]


@pytest.mark.parametrize("model, controller, args, params", [
    ("cartpole_katupitiya", "pole-placement", ["--theta0-deg", "2"], DOC002),
    ("cartpole_hamidi1973", "three-state", ["--step-N", "1"], DOC001),
])
def test_a_default_run_is_within_1e_5_rad_of_the_exact_solution(tmp_path, model, controller, args, params):
    log = tmp_path / "run.mcap"
    r = run_cli("run", model, "--controller", controller, *args, "--duration-s", "10", "--quiet", "--mcap", str(log))
    assert r.returncode == 0, r.stderr
    theta = mcapread.read_log(log).topics["/state"]["theta_rad"]
    config = RunConfig(duration=10.0, initial={"theta": math.radians(2)} if "--theta0-deg" in args else {},
                       reference=Reference(1.0 if "--step-N" in args else 0.0))
    out = scenario.execute(scenario.Scenario(model, controller, config=config), with_twin=False)
    assert np.abs(theta - _sampled_exact(model, params, config, out)).max() < 1e-5


def test_a_runs_error_estimate_is_its_error_against_the_exact_solution(tmp_path):
    # doc 002's model with the Euler-family integrator the bundled models had before RK4: its error is
    # first order, ~1e-4 rad here, and the estimate must say so (within a factor of 1.5 of the true error)
    text = bundled.model_path("cartpole_katupitiya").read_text().replace('integrator="RK4"',
                                                                                'integrator="implicitfast"')
    path = tmp_path / "implicitfast.xml"
    path.write_text(text)
    config = RunConfig(duration=10.0, initial={"theta": math.radians(2)})
    out = scenario.execute(scenario.Scenario(str(path), "pole-placement", config=config), with_twin=False,
                           error_estimate=True)
    err = np.abs(out.result["theta_rad"] - _sampled_exact(str(path), DOC002, config, out)).max()
    assert 1e-5 < err and err / 1.5 < out.summary.error_est_theta_rad < 1.5 * err


def test_a_map_that_follows_the_boundary_equals_the_brute_force_point_by_point():
    # case (iii), the paper's setting: a 41 x 41 map refines from a stride of 4 (a 10-cell grid) to 1, its runs
    # ending at their certified decisions; benchmarks/roa.py compares the two on the 101 x 101 map
    law = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
    plant = roa_sweep.sweep_plants()["position_rate_limit"]
    th, w = np.radians(np.linspace(-25, 25, 41)), np.radians(np.linspace(-40, 40, 41))
    # runs of 8 s, not 20 (the same for both: the criterion is the last second's)
    brute = roa_map.roa_map(plant, law, th, w, duration=8.0, exhaustive=True)  # every point run (odd symmetry: above)
    fast = roa_map.roa_map(plant, law, th, w, duration=8.0, certificate=certify.certify(plant, law))
    assert np.array_equal(fast.ok, brute.ok)
    assert 0.2 < fast.ok.mean() < 0.8  # a boundary to follow


def test_a_chains_map_with_its_certificate_equals_the_brute_force_point_by_point():
    # dm_control's two poles in the (theta1, theta2) plane, 20 s runs: runs end at the chain's certified decisions
    source = str(Path(__file__).parent / "data" / "dm_control_cartpole_two_poles.xml")
    plant, law = load_plant(source), laws.design_law(source, "lqr", {})
    cert = certify.certify(plant, law)
    a = b = np.radians(np.linspace(-14, 14, 29))
    brute = roa_map.roa_map(plant, law, a, b, exhaustive=True)
    fast = roa_map.roa_map(plant, law, a, b, certificate=cert)
    assert fast.axes == ("theta1", "theta2")
    assert np.array_equal(fast.ok, brute.ok)
    assert 0.2 < fast.ok.mean() < 0.8


SLIDE = '<joint name="slider" type="slide" axis="1 0 0"/>'


def _limit_acts(model, qpos) -> bool:
    """Whether MuJoCo puts a joint-limit constraint on the model at ``qpos`` (mj_forward's constraint rows)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    return bool(np.any(data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT))


@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_a_run_that_reaches_the_end_of_its_slide_stops_there_as_batches_do(katupitiya, margin):
    # doc 002's cart under its integral law from 3 deg travels to x = 0.066 m (unlimited slide): on a slide whose
    # limit acts at |x| = 0.05 m (its range less its margin) MuJoCo's joint limit, which the analytic model lacks,
    # would push it back; the run stops where the limit first acts
    end = 0.05 + margin
    path = katupitiya((SLIDE, SLIDE.replace("/>", f' range="{-end} {end}" margin="{margin}"/>')))
    config = RunConfig(duration=10, initial={"theta": math.radians(3)})
    out = scenario.execute(scenario.Scenario(str(path), "pole-placement-integral", config=config))
    plant, result = out.plant, out.result
    assert result.stop == "end-stop" and out.summary.stop == "end-stop" and not out.summary.fell
    t_stop = float(result["t_s"][-1]) + result.h
    assert f"end-stop at t = {t_stop:g} s: x = " in result.message and f"{-end:g} .. {end:g} m" in result.message
    assert 0 < t_stop < 10
    qpos = np.column_stack([result[c] for c in result.columns if c.startswith("qpos_")])
    assert not any(_limit_acts(plant.model, q) for q in qpos)  # every recorded step ran without the limit
    # a batch stops it at the same step with the same summary, and its state there is where MuJoCo's limit acts
    for summarise in (True, False):
        got = batch.run_batch(plant, out.law, [[0.0, math.radians(3), 0.0, 0.0]], duration=10, summarise=summarise)
        assert got.stop[0] == "end-stop" and got.stop_time[0] == pytest.approx(t_stop, abs=1e-12)
        q, v = np.empty(plant.model.nq), np.empty(plant.model.nv)
        plant.set_state(q, v, got.final[0])
        assert _limit_acts(plant.model, q) and abs(got.final[0, 0]) >= 0.05 - 1e-12
        assert not roa.brought_back(got)[0]
        if summarise:
            assert got.summaries[0]["duration_s"] == pytest.approx(out.summary.duration_s, abs=1e-12)
            assert got.summaries[0]["stop"] == "end-stop" and not got.summaries[0]["fell"]
    # a slide whose limit it never reaches changes nothing: the run finishes as on the unlimited slide
    wide = katupitiya((SLIDE, SLIDE.replace("/>", ' range="-0.07 0.07"/>')), name="wide.xml")
    free = scenario.execute(scenario.Scenario(str(wide), "pole-placement-integral", config=config))
    assert free.result.stop == "finished"


def test_the_cli_reports_an_end_stop_like_a_fall(katupitiya, tmp_path):
    path = katupitiya((SLIDE, SLIDE.replace("/>", ' range="-0.05 0.05"/>')))
    r = run_cli("run", str(path), "--controller", "pole-placement-integral", "--theta0-deg", "3", "--quiet",
                "--json", str(tmp_path / "run.json"))
    assert r.returncode == 0, r.stderr
    assert ": end-stop at t = " in r.stdout and "the slide's range -0.05 .. 0.05 m" in r.stdout
    summary = json.loads((tmp_path / "run.json").read_text())
    assert summary["stop"] == "end-stop" and summary["fell"] is False


TWO_POLES = str(Path(__file__).parent / "data" / "dm_control_cartpole_two_poles.xml")


@pytest.mark.parametrize("source", ["cartpole_katupitiya", TWO_POLES])
def test_the_state_writer_puts_each_state_where_mujoco_sees_it_for_one_run_and_for_a_batch(source):
    # Plant.set_state, the one writer of single runs, batches and the certificate's test: against MuJoCo's own
    # kinematics (mj_forward): the cart's body moved by x and moving at x_dot, each link's body turned about +y
    # (toward +x) by the sum of the angles up to it and turning at the sum of the rates; a batch's rows bit for bit
    plant = load_plant(source)
    m, nh = plant.model, len(plant.hinges)
    angles, rates = np.array([0.1, -0.2, 0.15])[:nh], np.array([0.7, -0.4, 0.3])[:nh]
    states = np.array([[0.3, *angles, 0.5, *rates], [-0.2, *-angles, -0.1, *(2 * rates)]])
    up = mujoco.MjData(m)
    plant.reset(up)
    mujoco.mj_forward(m, up)
    links = [int(m.jnt_bodyid[m.joint(h).id]) for h in plant.hinges]
    rows_q, rows_v = np.zeros((len(states), m.nq)), np.zeros((len(states), m.nv))
    plant.set_state(rows_q, rows_v, states)  # a batch's rows
    for s, q, v in zip(states, rows_q, rows_v):
        d = mujoco.MjData(m)
        plant.reset(d)
        plant.set_state(d.qpos, d.qvel, s)
        assert np.array_equal(d.qpos, q) and np.array_equal(d.qvel, v)
        mujoco.mj_forward(m, d)
        assert d.xpos[plant.cart_body, 0] - up.xpos[plant.cart_body, 0] == pytest.approx(s[0], abs=1e-12)
        cart_v = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, plant.cart_body, cart_v, 0)
        assert cart_v[3] == pytest.approx(s[nh + 1], abs=1e-12)
        for k, body in enumerate(links):
            turn = d.xmat[body].reshape(3, 3) @ up.xmat[body].reshape(3, 3).T
            assert math.atan2(turn[0, 2], turn[2, 2]) == pytest.approx(sum(s[1 : 2 + k]), abs=1e-12)
            w = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, w, 0)
            assert w[1] == pytest.approx(sum(s[nh + 2 : nh + 3 + k]), abs=1e-12)
