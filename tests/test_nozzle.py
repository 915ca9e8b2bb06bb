"""The aircraft's nozzle: rate limit, position limit, servo dynamics, ideal and plugin switches."""

import math

import control
import mujoco
import numpy as np
import pytest

from invpend_mj import bundled, mcapread
from invpend_mj.cli import main
from invpend_mj.documents.doc000 import NOZZLE_LIMIT_RAD as DOC000_NOZZLE_LIMIT_RAD
from invpend_mj.documents.doc000 import NOZZLE_RATE_RADPS as DOC000_NOZZLE_RATE_RADPS
from invpend_mj.documents.doc000 import NOZZLE_TF as DOC000_NOZZLE_TF
from invpend_mj.errors import ModelError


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
