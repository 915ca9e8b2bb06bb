"""The aircraft's nozzle: rate limit, position limit, servo dynamics, ideal and plugin switches."""

import json
import math

import control
import mujoco
import numpy as np
import pytest

from invpend_mj.analysis import certify, roa, roa_map, roa_sweep
from invpend_mj.app.cli import main
from invpend_mj.design import laws
from invpend_mj.documents.doc000 import NOZZLE_LIMIT_RAD as DOC000_NOZZLE_LIMIT_RAD
from invpend_mj.documents.doc000 import NOZZLE_RATE_RADPS as DOC000_NOZZLE_RATE_RADPS
from invpend_mj.documents.doc000 import NOZZLE_TF as DOC000_NOZZLE_TF
from invpend_mj.errors import ModelError
from invpend_mj.io import mcapread
from invpend_mj.model import bundled
from invpend_mj.model.allocation import nozzle_setpoint
from invpend_mj.sim.batch import run_batch


def run_nozzle(command, *, steps, timestep=None, **switches):
    """Step the aircraft with nozzle setpoint ``command(t)`` applied from the first step after t = 0."""
    model = bundled.load_model("vectored_nozzle_aircraft", **switches)
    if timestep:
        model.opt.timestep = timestep
    data = mujoco.MjData(model)
    t, act, phi = [0.0], [0.0], [0.0]
    for k in range(steps):
        data.ctrl[model.actuator("nozzle").id] = command(data.time) if k > 0 else 0.0
        mujoco.mj_step(model, data)
        t.append(data.time)
        act.append(data.act[model.actuator("nozzle").actadr[0]])
        phi.append(data.joint("nozzle").qpos[0])
    return np.array(t), np.array(act), np.array(phi), model


def test_setpoint_slews_at_exactly_60_deg_per_s_and_holds_at_20():
    t, act, _, model = run_nozzle(lambda t: math.radians(20), steps=600)
    h = model.opt.timestep
    steps = np.diff(act)
    moving = steps[steps > 0]
    # Doc 000 section 1: 60 deg/s; the engine moves the setpoint slewmax * h per step.
    np.testing.assert_allclose(moving[:-1], DOC000_NOZZLE_RATE_RADPS * h, rtol=1e-12)
    assert act.max() == pytest.approx(DOC000_NOZZLE_LIMIT_RAD, rel=1e-15)
    assert np.all(act[t > 0.4] == act[-1])


@pytest.mark.parametrize("timestep", [1e-3, 1e-4])
def test_nozzle_follows_the_servo_transfer_function(timestep):
    duration = 1.5
    t, act, phi, _ = run_nozzle(lambda t: math.radians(20), steps=round(duration / timestep), timestep=timestep)
    servo = control.tf(*DOC000_NOZZLE_TF)  # 400 / (s^2 + 40 s + 400), doc 000 section 1
    expected = control.forced_response(servo, T=t, U=act).outputs
    # implicitfast is first order: the error scales with h (measured 0.97e-3 rad at 1 ms,
    # 0.97e-4 at 0.1 ms); a bound of 1.2 rad/s * h checks both the dynamics and the order.
    assert np.abs(phi - expected).max() < 1.2 * timestep
    assert phi[-1] == pytest.approx(math.radians(20), abs=1e-6)


def test_position_limit_holds_for_any_command():
    for command in (lambda t: 100.0, lambda t: -7.0, lambda t: 50 * math.sin(9 * t)):
        _, act, phi, _ = run_nozzle(command, steps=3000)
        assert np.abs(act).max() <= DOC000_NOZZLE_LIMIT_RAD + 1e-15
        assert np.abs(phi).max() <= DOC000_NOZZLE_LIMIT_RAD + 1e-9


def test_ideal_nozzle_follows_its_rate_limited_setpoint():
    _, act, phi, _ = run_nozzle(lambda t: math.radians(20) * math.copysign(1, math.sin(3 * t)),
                                steps=3000, nozzle="ideal")
    # Deadbeat pid: lag ~1/IDEAL_BETA = 1e-3 of one step's motion (60 deg/s * 1 ms = 1e-3 rad).
    assert np.abs(act - phi).max() < 2e-6


def test_plugin_rate_limiter_gives_the_same_nozzle_trajectory():
    common = dict(steps=1500)
    cmd = lambda t: math.radians(20) * math.copysign(1, math.sin(4 * t))
    _, act_n, phi_n, _ = run_nozzle(cmd, **common)
    _, act_p, phi_p, _ = run_nozzle(cmd, rate_limiter="plugin", **common)
    np.testing.assert_array_equal(act_p, act_n)   # same clamp and slew, bit for bit, after t > 0
    # The plugin's kd is explicit, the native kv implicit under implicitfast: O(h) apart.
    assert np.abs(phi_p - phi_n).max() < 1e-3


def test_plugin_and_native_identical_under_euler():
    model_n = bundled.load_model("vectored_nozzle_aircraft")
    model_p = bundled.load_model("vectored_nozzle_aircraft", rate_limiter="plugin")
    trajectories = []
    for model in (model_n, model_p):
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER  # both damping terms explicit
        data = mujoco.MjData(model)
        out = []
        for k in range(800):
            data.ctrl[0] = 0.3 if k > 0 else 0.0
            mujoco.mj_step(model, data)
            out.append(data.joint("nozzle").qpos[0])
        trajectories.append(np.array(out))
    np.testing.assert_allclose(trajectories[1], trajectories[0], rtol=0, atol=1e-15)


def test_ideal_nozzle_refuses_the_plugin():
    with pytest.raises(ModelError, match="--rate-limiter plugin needs the nozzle servo"):
        bundled.load_model("vectored_nozzle_aircraft", nozzle="ideal", rate_limiter="plugin")


def test_thrust_gives_lateral_force_T_sin_phi():
    """Fixed nozzle angle: MuJoCo's accelerations equal eqs (5)-(6) with u = T sin(phi), M = 0."""
    model = bundled.load_model("vectored_nozzle_aircraft")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("hover").id)
    phi, theta, theta_dot = math.radians(15), 0.2, -0.3
    data.joint("nozzle").qpos[0] = phi
    data.act[0] = phi  # servo at rest on its setpoint
    data.ctrl[0] = phi
    data.joint("hinge").qpos[0] = theta
    data.joint("hinge").qvel[0] = theta_dot
    mujoco.mj_forward(model, data)
    m, l, I, g, T = 15180.0, 5.4, 4.2138e5, 9.81, 148916.0
    u = T * math.sin(phi)
    # Eqs (5)-(6), M = 0: solve [[m, m l cos], [m l cos, I + m l^2]] [x'', th''] = [u + m l th'^2 sin, m g l sin].
    Mm = np.array([[m, m * l * math.cos(theta)], [m * l * math.cos(theta), I + m * l**2]])
    rhs = np.array([u + m * l * theta_dot**2 * math.sin(theta), m * g * l * math.sin(theta)])
    x_dd, th_dd = np.linalg.solve(Mm, rhs)
    assert data.joint("slider").qacc[0] == pytest.approx(x_dd, rel=1e-6)
    assert data.joint("hinge").qacc[0] == pytest.approx(th_dd, rel=1e-6)


def test_run_and_sweep_take_the_plugin_rate_limiter(tmp_path, capsys):
    log = tmp_path / "p.mcap"
    assert main(["run", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--step-N", "50932",
                 "--duration-s", "2", "--rate-limiter", "plugin", "--quiet", "--mcap", str(log)]) == 0
    meta = mcapread.read_log(log).metadata["run"]
    assert meta["rate_limiter"] == "plugin"
    xml = mcapread.read_log(log).attachments["vectored_nozzle_aircraft.xml"].decode()
    assert 'plugin="mujoco.pid"' in xml  # the log replays the model it ran on
    assert main(["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--rate-limiter", "plugin",
                 "--limits", "nozzle_dynamics", "--resolution-deg", "1", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["run", "cartpole_katupitiya", "--controller", "lqr", "--rate-limiter", "plugin", "--quiet"]) == 2
    assert "pid actuator named 'nozzle'" in capsys.readouterr().err


AIRCRAFT_LAW = laws.design_law("vectored_nozzle_aircraft", "pd-aircraft", {})
SERVO = {
    rl: roa_sweep.sweep_plants(limits="nozzle_dynamics", rate_limiter=rl)["nozzle_dynamics"] for rl in bundled.RATE_LIMITERS
}
"""Doc 000's case (iv), the nozzle servo with +-20 deg and 60 deg/s, with either rate limiter."""


def mujoco_loop_poles(plant) -> np.ndarray:
    """Return the poles of the linearised closed loop in (theta, theta_dot, phi, phi_dot) by centred differences of
    MuJoCo's own accelerations (mj_forward), the law's setpoint applied and the rate limiter caught up (act = ctrl)."""
    m, d = plant.model, mujoco.MjData(plant.model)
    joint = m.actuator_trnid[plant.actuator, 0]
    iq, iv, ia = plant.qpos_thetas[0], plant.dof_thetas[0], m.actuator_actadr[plant.actuator]
    sgn = plant.theta_signs[0]
    k = dict(zip(AIRCRAFT_LAW.states, AIRCRAFT_LAW.K))

    def rates(z):
        plant.reset(d)  # the keyframe: hover thrust, and the plugin form's time > 0
        d.qpos[iq] += sgn * z[0]
        d.qvel[iv] += sgn * z[1]
        d.qpos[m.jnt_qposadr[joint]], d.qvel[m.jnt_dofadr[joint]] = z[2], z[3]
        d.ctrl[plant.actuator] = d.act[ia] = nozzle_setpoint(-(k["theta"] * z[0] + k["theta_dot"] * z[1]),
                                                             plant.thrust, plant.nozzle_limit)
        mujoco.mj_forward(m, d)
        return np.array([sgn * d.qvel[iv], sgn * d.qacc[iv], d.qvel[m.jnt_dofadr[joint]], d.qacc[m.jnt_dofadr[joint]]])

    eps = 1e-7
    jac = np.column_stack([(rates(e) - rates(-e)) / (2 * eps) for e in np.eye(4) * eps])
    return np.sort_complex(np.linalg.eigvals(jac))


def test_the_plugin_and_native_rate_limiters_give_one_region_certificate_and_linearised_loop():
    # issue 36: the plugin took the whole first command at t = 0 (it slews only while time > 0) and the
    # certificate read its kp, kv as 0 (the plugin keeps them in its config): 16.714 deg and no certificate
    # against 13.547. Now both keyframes start a run at time > 0 and the certificate reads the plugin's config
    cases = {rl: {"nozzle_dynamics": p} for rl, p in SERVO.items()}
    sweeps = {rl: roa_sweep.sweep("vectored_nozzle_aircraft", c, AIRCRAFT_LAW) for rl, c in cases.items()}
    native, plugin = (sweeps[rl].roa_deg["nozzle_dynamics"] for rl in bundled.RATE_LIMITERS)
    assert abs(plugin - native) <= 0.01
    assert abs(native - 13.54) <= 0.01  # doc 000 case (iv) solved independently of MuJoCo: 13.54 deg
    reach = {rl: s.certificates["nozzle_dynamics"]["theta0_deg"] for rl, s in sweeps.items()}
    assert reach["plugin"] == pytest.approx(reach["native"], rel=1e-9)
    poles = {}
    for rl, plant in SERVO.items():
        loop = certify.certify(plant, AIRCRAFT_LAW).loop
        a, _ = loop.jacobian(np.zeros(len(loop.states)), 0.0)
        poles[rl] = np.sort_complex(np.linalg.eigvals(a))
        assert loop.states == ("theta", "theta_dot", "phi", "phi_dot")
        np.testing.assert_allclose(mujoco_loop_poles(plant), poles[rl], rtol=1e-6)  # MuJoCo's own loop
    np.testing.assert_allclose(poles["plugin"], poles["native"], rtol=1e-6)


def test_the_plugin_and_native_rate_limiters_agree_on_the_runs_about_the_boundary():
    # full 20 s runs (no decisions) from states about the region's boundary: along theta0 at 0.01 to 0.05 deg
    # either side of it (the plugin's kd, explicit under implicitfast, moves a run by O(h): only runs nearer the
    # boundary than that may differ), and over the (theta0, theta_dot0) plane about it
    edge = math.radians(13.5507)  # the native form's boundary (between 13.5467 and 13.5546 deg)
    rng = np.random.default_rng(36)
    near = edge + rng.choice([-1, 1], 16) * np.radians(rng.uniform(0.01, 0.05, 16))
    x0 = np.zeros((40, 4))
    x0[:16, 1] = near
    x0[16:, 1] = rng.uniform(-1, 1, 24) * roa_map.MAP_SPAN[0] * edge  # the span of a map (rad/s per rad)
    x0[16:, 3] = rng.uniform(-1, 1, 24) * roa_map.MAP_SPAN[1] * edge
    back = {rl: roa.brought_back(run_batch(p, AIRCRAFT_LAW, x0, duration=roa.DURATION)) for rl, p in SERVO.items()}
    np.testing.assert_array_equal(back["plugin"], back["native"])
    np.testing.assert_array_equal(back["native"][:16], near < edge)
    assert 0.2 < back["native"][16:].mean() < 0.8
    # the first steps from the edge: the setpoint slews from the same start (bit for bit while it slews)
    slews = {}
    for rl, p in SERVO.items():
        d = mujoco.MjData(p.model)
        p.reset(d)
        assert d.time > 0 if rl == "plugin" else d.time == 0
        d.qpos[p.qpos_thetas[0]] += p.theta_signs[0] * edge
        out = []
        for _ in range(100):
            state = p.reader()(d.qpos, d.qvel)
            d.ctrl[p.actuator] = nozzle_setpoint(-float(np.dot(AIRCRAFT_LAW.K, state)), p.thrust, p.nozzle_limit)
            mujoco.mj_step(p.model, d)
            out.append((d.time, d.act[p.model.actuator_actadr[p.actuator]]))
        slews[rl] = np.array(out)
    np.testing.assert_array_equal(slews["plugin"], slews["native"])
    step = DOC000_NOZZLE_RATE_RADPS * SERVO["native"].model.opt.timestep
    assert np.all(np.abs(np.diff(slews["native"][:, 1])) <= step * (1 + 1e-12))


def test_sweep_roa_names_its_own_option_for_the_plugin(capsys):
    # sweep roa has no --nozzle: the plugin form is its nozzle_dynamics case, and the message says so
    assert main(["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--rate-limiter", "plugin",
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pass --limits nozzle_dynamics" in err and "--nozzle" not in err


def test_the_plugin_and_native_runs_agree_within_their_stated_discretisation_error(tmp_path):
    # issue 36: the two forms must agree to within the discretisation error the package states for a run
    # (run --error-estimate: theta at h against h/4, Richardson): doc 000's 10 s run from 2 deg with either
    theta, error = {}, {}
    for rl in bundled.RATE_LIMITERS:
        log, summary = tmp_path / f"{rl}.mcap", tmp_path / f"{rl}.json"
        assert main(["run", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--theta0-deg", "2",
                     "--rate-limiter", rl, "--error-estimate", "--quiet", "--mcap", str(log), "--json",
                     str(summary)]) == 0
        state = mcapread.read_log(log).topics["/state"]
        theta[rl] = (state["t_s"], state["theta_rad"])
        error[rl] = json.loads(summary.read_text())["error_est_theta_rad"]
    np.testing.assert_array_equal(theta["plugin"][0], theta["native"][0])  # the same instants
    apart = np.abs(theta["plugin"][1] - theta["native"][1]).max()
    assert 0 < apart < min(error.values()), (apart, error)


def test_where_the_forms_differ_it_is_the_steps_first_order_error_and_both_tend_to_one_value(tmp_path):
    # the plugin's kd is explicit, the native kv implicit under implicitfast: the nozzle angle, so the lateral
    # force T sin(phi), differs by O(h) (max_force_N 15122 N native, 15052 plugin at 1 ms). Extrapolated to
    # h -> 0 (Richardson, first order, from h and h/4) the two forms give one value (measured 0.002 N apart)
    def summary(rl, dt):
        out = tmp_path / f"{rl}{dt}.json"
        assert main(["run", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--theta0-deg", "2",
                     "--duration-s", "1", "--rate-limiter", rl, "--dt-s", dt, "--quiet", "--json", str(out)]) == 0
        return json.loads(out.read_text())

    runs = {rl: (summary(rl, "0.001"), summary(rl, "0.00025")) for rl in bundled.RATE_LIMITERS}
    for key, apart in (("max_force_N", 0.1), ("peak_rad", 1e-8)):
        at_h = {rl: coarse[key] for rl, (coarse, _) in runs.items()}
        limit = {rl: fine[key] + (fine[key] - coarse[key]) / 3 for rl, (coarse, fine) in runs.items()}
        assert abs(limit["plugin"] - limit["native"]) < apart, (key, limit)
        gap = abs(at_h["plugin"] - at_h["native"])
        assert gap > 10 * apart  # a real difference at h = 1 ms ...
        assert gap <= abs(at_h["plugin"] - limit["plugin"]) + abs(at_h["native"] - limit["native"]) + apart  # ... h's
