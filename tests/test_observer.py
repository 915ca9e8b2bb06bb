"""The estimator in the loop (invpend_mj.sim.observer): the separation principle, the Kalman gain against
python-control's dlqe on matrices built here, the observer's poles, the estimation error decaying at their rate on
MuJoCo, a noise-free run from the true state equal to the full-state run, seeds, the sensors read as MuJoCo's, the
log's topics, and bad input."""

from __future__ import annotations

import json
import math

import control
import mujoco
import numpy as np
import pytest
from conftest import in_process

from invpend_mj.design import laws
from invpend_mj.io import mcapread
from invpend_mj.model.plant import load_plant
from invpend_mj.sim import measurement, observer, simulate
from invpend_mj.sim.simulate import RunConfig

MODEL, LAW = "cartpole_katupitiya", "pole-placement"


@pytest.fixture(scope="module")
def doc002():
    rep = laws.design(MODEL, LAW)
    return rep.law, rep.design_model, load_plant(MODEL)


def zoh(lin, tc):
    """Ad, Bd of the force input by python-control's own zero-order hold (not the package's matrix exponential)."""
    d = control.c2d(control.ss(lin.A, lin.B[:, [0]], np.eye(len(lin.A)), 0), tc, method="zoh")
    return np.asarray(d.A), np.asarray(d.B)


def same_set(a, b, tol):
    a, b = sorted(np.asarray(a, dtype=complex), key=lambda z: (z.real, z.imag)), list(np.asarray(b, dtype=complex))
    for z in a:
        k = int(np.argmin([abs(z - w) for w in b]))
        assert abs(z - b.pop(k)) <= tol, (z, b)


@pytest.mark.parametrize("kind", ["luenberger", "kalman"])
def test_the_loop_with_the_observer_has_the_law_s_and_the_observer_s_eigenvalues(doc002, kind):
    law, lin, _ = doc002
    sens = measurement.Sensors(("x", "theta"), noise={"x": 1e-4, "theta": 1e-3})
    obs = observer.design(kind, lin, law, sens, 0.01)
    loop = np.linalg.eigvals(obs.closed_loop(law.K))
    Ad, Bd = zoh(lin, 0.01)
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    expected = np.concatenate([np.linalg.eigvals(Ad - Bd @ np.atleast_2d(law.K)), np.linalg.eigvals(Ad - obs.L @ C)])
    same_set(loop, expected, 1e-8)


def test_the_kalman_gain_is_python_control_s_dlqe(doc002):
    law, lin, _ = doc002
    tc, std, counts = 0.002, {"theta": 2e-3, "x": 5e-4}, {"theta": 4096.0}
    obs = observer.design("kalman", lin, law, measurement.Sensors(("x", "theta"), noise=std, counts=counts), tc)
    Ad, Bd = zoh(lin, tc)
    C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    R = np.diag([5e-4**2, 2e-3**2 + (2 * math.pi / 4096) ** 2 / 12])  # noise, and a count's width^2 / 12
    q = (abs(law.K[1]) * math.radians(0.1)) ** 2  # the default process noise: the force of 0.1 deg of theta
    L, _, _ = control.dlqe(Ad, Bd, C, np.array([[q]]), R)
    assert np.allclose(obs.L, L, rtol=1e-8, atol=0)


def test_the_luenberger_poles_are_where_they_were_placed(doc002):
    law, lin, _ = doc002
    obs = observer.design("luenberger", lin, law, measurement.Sensors(("x", "theta")), 0.001,
                          poles="-10,-11,-12+3j,-12-3j")
    same_set(obs.poles_s, [-10, -11, -12 + 3j, -12 - 3j], 1e-8)
    default = observer.design("luenberger", lin, law, measurement.Sensors(("x", "theta")), 0.001)
    same_set(default.poles_s, observer.OBSERVER_SPEEDUP * np.asarray(law.closed_loop_poles(lin)), 1e-8)


def test_the_estimation_error_decays_at_the_observer_s_rate_on_mujoco(doc002):
    """From rest at theta0 with theta_dot0 unknown to the estimator (it starts at 0): e[k] = (Ad - L C)^k e[0] on
    the linear model; on MuJoCo, from 0.5 deg, within 1 % of e[0]'s size over the first second."""
    law, lin, plant = doc002
    obs = observer.design("luenberger", lin, law, measurement.Sensors(("x", "theta")), 0.001)
    initial = {"theta": math.radians(0.5), "theta_dot": 0.05}
    run = simulate.run(plant, law, RunConfig(duration=1.0, initial=initial,
                                             estimator=observer.Estimator(measurement.Sensors(("x", "theta")), obs)))
    err = np.column_stack([run[f"err_{c}"] for c in ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps")])
    assert np.allclose(err[0], [0, 0, 0, -0.05])
    F = obs.Ad - obs.L @ obs.C
    predicted = np.array([np.linalg.matrix_power(F, k) @ err[0] for k in range(len(err))])
    assert np.abs(err - predicted).max() < 0.01 * np.abs(err[0]).max()
    assert np.abs(predicted[-1]).max() < 0.1 * np.abs(err[0]).max()  # a second: the slowest pole e^(-3.75 s^-1 t)


def test_noise_free_from_the_true_state_the_run_is_the_full_state_run(doc002):
    """To 1e-9 rad where the law's linear model is the plant to that precision: on MuJoCo from 0.01 deg (the
    nonlinear terms are below 1e-11 rad), and in the linear twin from 2 deg (its plant, MuJoCo's linearisation,
    is the document's model to about 1e-10)."""
    from invpend_mj.app import scenario

    law, lin, plant = doc002
    sens = measurement.Sensors(("x", "theta"))
    est = observer.Estimator(sens, observer.design("luenberger", lin, law, sens, 0.001), start="true")
    initial = {"theta": math.radians(0.01)}
    full = simulate.run(plant, law, RunConfig(duration=5.0, initial=initial))
    seen = simulate.run(plant, law, RunConfig(duration=5.0, initial=initial, estimator=est))
    assert np.abs(seen["theta_rad"] - full["theta_rad"]).max() < 1e-9
    assert np.abs(seen["x_m"] - full["x_m"]).max() < 1e-9
    initial = {"theta": math.radians(2.0)}
    twins = [
        scenario.execute(scenario.Scenario(MODEL, LAW, config=RunConfig(duration=10.0, initial=initial, estimator=e),
                                           law=law)).twin
        for e in (None, est)
    ]
    for state in ("x", "theta"):
        assert np.abs(twins[1][state] - twins[0][state]).max() < 1e-9


def test_with_noise_a_seed_reproduces_bit_for_bit(tmp_path):
    args = ["run", MODEL, "--controller", LAW, "--theta0-deg", "3", "--duration-s", "2", "--measure", "x,theta",
            "--observer", "kalman", "--noise", "theta=0.002,x=0.001", "--counts", "theta=4096", "--quiet"]
    paths = [tmp_path / f"{k}.json" for k in range(3)]
    for path, seed in zip(paths, ("5", "5", "6")):
        assert in_process(*args, "--seed", seed, "--json", str(path)).returncode == 0
    a, b, c = (p.read_text() for p in paths)
    assert a == b and a != c


def test_the_readings_are_mujoco_s_sensors():
    """The measured states are the model's jointpos / jointvel sensors (in the package's signs and origin)."""
    for model in ("cartpole_katupitiya", "cartpole_hamidi1973", "vectored_nozzle_aircraft"):
        plant = load_plant(model)
        names = measurement.find_sensors(plant, plant.state_names)
        data = simulate.initial_data(plant, plant.model, {"x": 0.3, "theta": 0.1, "x_dot": -0.2, "theta_dot": 0.4})
        mujoco.mj_forward(plant.model, data)
        read = plant.reader()(data.qpos.tolist(), data.qvel.tolist())
        signs = {"x": 1.0, "theta": plant.theta_signs[0], "x_dot": 1.0, "theta_dot": plant.theta_signs[0]}
        origin = {"x": plant.x_ref, "theta": plant.theta_refs[0], "x_dot": 0.0, "theta_dot": 0.0}
        for state, name, value in zip(plant.state_names, names, read):
            sensed = float(data.sensor(name).data[0])
            assert value == pytest.approx(signs[state] * (sensed - origin[state]), abs=1e-15)


def test_the_log_carries_the_measurements_the_estimate_and_its_error(tmp_path):
    log = tmp_path / "o.mcap"
    r = in_process("run", MODEL, "--controller", LAW, "--theta0-deg", "3", "--duration-s", "1", "--measure", "x,theta",
                   "--counts", "x=1000,theta=1024", "--measure-delay-s", "0.003", "--mcap", str(log), "--quiet")
    assert r.returncode == 0, r.stderr
    topics = mcapread.read_log(log).topics
    state, meas, est, err = (topics[t] for t in ("/state", "/measurement", "/estimate", "/estimation_error"))
    assert set(meas) == {"meas_x_m", "meas_theta_rad"}
    assert np.array_equal(err["err_theta_rad"], est["est_theta_rad"] - state["theta_rad"])
    # a reading is whole counts of the state 3 steps before
    q = 2 * math.pi / 1024
    assert np.allclose(meas["meas_theta_rad"][10:], q * np.round(state["theta_rad"][7:-3] / q), atol=1e-15)
    metadata = json.loads(mcapread.read_log(log).metadata["run"]["estimator"])
    assert metadata["kind"] == "luenberger" and metadata["measure_delay_s"] == pytest.approx(0.003)


def test_design_prints_the_observer_beside_the_law(tmp_path):
    out = tmp_path / "d.json"
    r = in_process("design", MODEL, "--controller", LAW, "--measure", "x,theta", "--observer-poles",
                   "-20,-21,-22,-23", "--json", str(out))
    assert r.returncode == 0, r.stderr
    assert "observer: luenberger, measuring x, theta" in r.stdout and "L[theta_dot]" in r.stdout
    poles = json.loads(out.read_text())["observer"]["poles_s"]
    same_set([complex(*p) for p in poles], [-20, -21, -22, -23], 1e-8)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--measure", "x,phi"], "--measure x,phi: unknown state 'phi'"),
        (["--measure", "x_dot"], "are not observable from these measurements"),
        (["--measure", "x,theta", "--observer-poles", "-1,-2"], "2 poles given; the observer has 4 states"),
        (["--measure", "x,theta", "--observer-poles", "-1,-2,3,-4"], "expected every pole in the left half-plane"),
        (["--measure", "x,theta", "--measure-delay-s", "0.0015"], "expected a whole number of 0.001 s steps"),
        (["--measure", "x,theta", "--observer", "kalman"], "the sensor of x is perfect"),
        (["--measure", "x,theta_dot", "--observer", "none"], "the law feeds back theta, x_dot, not measured"),
        (["--observer", "kalman"], "--observer: needs --measure"),
        (["--measure", "x", "--noise", "theta=0.1"], "--noise: theta is not measured"),
    ],
)
def test_bad_input_is_one_line(extra, message):
    r = in_process("run", MODEL, "--controller", LAW, "--theta0-deg", "2", "--duration-s", "1", *extra, "--quiet")
    assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_a_model_without_the_sensor_says_which_to_add(write_xml):
    path = write_xml("""<mujoco><worldbody><body name="cart"><joint name="slide" type="slide" axis="1 0 0"/>
        <geom type="box" size="0.1 0.1 0.1" mass="1"/><body name="pole"><joint name="pin" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="0.1"/></body></body></worldbody>
        <actuator><motor joint="slide" ctrlrange="-10 10"/></actuator></mujoco>""")
    r = in_process("run", str(path), "--controller", "lqr", "--theta0-deg", "2", "--duration-s", "1", "--measure",
                   "x,theta", "--quiet")
    assert r.returncode == 2 and 'add <jointpos joint="slide"/> to its <sensor> section' in r.stderr, r.stderr



def test_a_batch_with_the_estimator_equals_the_one_by_one_runs_bit_for_bit(doc002):
    from invpend_mj.sim.batch import run_batch
    from invpend_mj.sim.signals import Noise

    law, lin, plant = doc002
    sens = measurement.Sensors(("x", "theta"), noise={"theta": 1e-3}, counts={"x": 1e4, "theta": 4096.0}, delay=0.003)
    est = observer.Estimator(sens, observer.design("kalman", lin, law, sens, 0.002))
    noise, seeds = Noise({"theta": 1e-3}), [4, 5, 6]
    X0 = np.zeros((3, 4))
    X0[:, 1] = np.radians([2.0, 6.0, 40.0])
    got = run_batch(plant, law, X0, duration=2.0, control_period=0.002, noise=noise.vector(plant.state_names),
                    seeds=seeds, estimator=est, summarise=True)
    for i, seed in enumerate(seeds):
        config = RunConfig(duration=2.0, initial={"theta": X0[i, 1]}, control_period=0.002, noise=noise, seed=seed,
                           estimator=est)
        alone = simulate.run(plant, law, config)
        assert got.stop[i] == alone.stop
        if alone.stop == "finished":
            last = [alone[c][-1] for c in ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps")]
            assert np.array_equal(got.final[i], last)
    assert list(got.stop) == ["finished", "finished", "fell"]


def test_an_actuation_delay_applies_each_command_that_many_steps_later(tmp_path, doc002):
    log = tmp_path / "d.mcap"
    r = in_process("run", MODEL, "--controller", LAW, "--theta0-deg", "2", "--duration-s", "1",
                   "--actuation-delay-s", "0.02", "--mcap", str(log), "--quiet")
    assert r.returncode == 0, r.stderr
    control = mcapread.read_log(log).topics["/control"]
    applied, command = control["u_applied_N"], control["u_cmd_N"]
    assert np.all(applied[:20] == 0) and np.array_equal(applied[20:], command[:-20])  # 20 steps of 1 ms, exactly
    # a batch with the delay is the one-by-one runs, bit for bit
    from invpend_mj.sim.batch import run_batch

    law, _, plant = doc002
    X0 = np.zeros((2, 4))
    X0[:, 1] = np.radians([1.0, 3.0])
    got = run_batch(plant, law, X0, duration=1.0, actuation_delay=0.007)
    for i in range(2):
        alone = simulate.run(plant, law, RunConfig(duration=1.0, initial={"theta": X0[i, 1]}, actuation_delay=0.007))
        assert np.array_equal(got.final[i], [alone[c][-1] for c in ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps")])


@pytest.mark.parametrize(
    "model, delay, message",
    [
        (MODEL, "0.0005", "--actuation-delay-s 0.0005: expected a whole number of 0.001 s steps"),
        ("vectored_nozzle_aircraft", "0.01", "the aircraft's nozzle has its servo and rate limit"),
    ],
)
def test_a_bad_actuation_delay_is_one_line(model, delay, message):
    controller = LAW if model == MODEL else "pd-aircraft"
    r = in_process("run", model, "--controller", controller, "--duration-s", "1", "--actuation-delay-s", delay, "--quiet")
    assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_the_video_overlay_shows_the_measured_and_estimated_theta_beside_the_true_one(doc002):
    from invpend_mj.io.video import overlay_text

    _, _, plant = doc002
    s = {"t_s": [0.5], "x_m": [0.01], "theta_rad": [math.radians(1.0)], "meas_theta_rad": [math.radians(1.05)],
         "est_theta_rad": [math.radians(0.98)], "u_applied_N": [1.0], "saturated": [0], "rate_limited": [0]}
    labels, values = (text.splitlines() for text in overlay_text(plant, {k: np.array(v) for k, v in s.items()}, 0,
                                                                   None))
    shown = dict(zip(labels, values))
    assert shown["θ"].strip() == "+1.00°" and shown["θ measured"].strip() == "+1.05°"
    assert shown["θ estimated"].strip() == "+0.98°"


def test_the_linear_twin_runs_the_observer_too(doc002):
    """From 0.5 deg with a rate the estimator does not know (it starts at 0), MuJoCo's loop is linear to about 1e-6
    rad: the twin with the observer follows the observed run that closely, while the observed run parts from the
    full-state one by far more (the estimate's transient)."""
    from invpend_mj.app import scenario

    law, lin, plant = doc002
    sens = measurement.Sensors(("x", "theta"))
    est = observer.Estimator(sens, observer.design("luenberger", lin, law, sens, 0.001, poles="-4,-5,-6,-7"))
    initial = {"theta": math.radians(0.5), "theta_dot": 0.02}
    runs = {
        name: scenario.execute(scenario.Scenario(MODEL, LAW, config=RunConfig(duration=5.0, initial=initial,
                                                                              estimator=e), law=law))
        for name, e in (("full", None), ("observer", est))
    }
    assert runs["observer"].summary.linear_max_abs_diff_theta_rad < 5e-6
    parted = np.abs(runs["observer"].result["theta_rad"] - runs["full"].result["theta_rad"]).max()
    assert parted > 100 * runs["observer"].summary.linear_max_abs_diff_theta_rad


def test_a_chain_runs_on_its_observer_and_a_batch_of_it_equals_its_single_runs(write_xml):
    """dm_control's two-pole cart with position sensors on its slider and both hinges: a Luenberger observer (poles
    3x the LQR's) from the three positions at the model's 10 ms. The loop with it has eig(Ad - Bd K) and eig(Ad - L C)
    (1e-8); fed the estimate from 2 deg it stays up; a batch with it equals the one-by-one runs bit for bit (the
    update summed as written for any size: six states, three readings)."""
    from pathlib import Path

    from invpend_mj.sim.batch import run_batch

    source = Path(__file__).parent / "data" / "dm_control_cartpole_two_poles.xml"
    sensors = "<sensor>" + "".join(f'<jointpos joint="{j}"/>' for j in ("slider", "hinge_1", "hinge_2")) + "</sensor>"
    path = str(write_xml(source.read_text().replace("</mujoco>", sensors + "\n</mujoco>")))
    rep, plant = laws.design(path, "lqr"), load_plant(path)
    law, lin, h = rep.law, rep.design_model, plant.model.opt.timestep
    est = observer.from_options(plant, law, lin, measure="x,theta1,theta2", kind="luenberger", poles=None,
                                counts=None, delay=0.0, noise={}, process_std=None, start="measured", tc=h)
    Ad, Bd = zoh(lin, h)
    C = np.eye(6)[:3]
    expected = np.concatenate([np.linalg.eigvals(Ad - Bd @ np.atleast_2d(law.K)),
                               np.linalg.eigvals(Ad - est.observer.L @ C)])
    same_set(np.linalg.eigvals(est.observer.closed_loop(law.K)), expected, 1e-8)
    X0 = np.zeros((2, 6))
    X0[:, 1] = np.radians([2.0, 3.0])
    X0[1, 5] = 0.05  # a rate the estimate does not know at first
    got = run_batch(plant, law, X0, duration=5.0, estimator=est)
    for i, x0 in enumerate(X0):
        alone = simulate.run(plant, law, RunConfig(duration=5.0, initial=dict(zip(plant.state_names, x0)),
                                                   estimator=est))
        assert alone.stop == got.stop[i] == "finished"
        assert abs(alone["theta1_rad"][-1]) < math.radians(0.1)
        last = [alone[c][-1] for c in ("x_m", "theta1_rad", "theta2_rad", "x_dot_mps", "theta1_dot_radps",
                                       "theta2_dot_radps")]
        assert np.array_equal(got.final[i], last)
