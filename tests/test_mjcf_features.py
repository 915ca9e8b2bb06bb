"""Every MJCF feature that changes the answer is honoured or refused by name (README "Reliability").

Each user model here is doc 002's bundled cart-pendulum with one edit, so the unedited model is
the independent reference: a joint ``ref`` must give the same physical run shifted in qpos by
``ref``; a force limit must be the one MuJoCo clips the applied force to.
"""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from invpend_mj.app.cli import main
from invpend_mj.app.scenario import Scenario, execute
from invpend_mj.design.laws import design_law
from invpend_mj.io import mcapread
from invpend_mj.model.plant import load_plant
from invpend_mj.sim.batch import run_batch
from invpend_mj.sim.simulate import RunConfig

MOTOR = '<motor name="force" joint="slider" gear="1" ctrlrange="-100 100"/>'
HINGE = 'name="hinge" type="hinge"'
SLIDER = 'name="slider" type="slide"'
STATES = ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps", "u_cmd_N", "u_applied_N")


def test_joint_ref_gives_the_same_run_shifted_by_ref(katupitiya):
    base = katupitiya(name="base.xml")
    shifted = katupitiya((HINGE, HINGE + ' ref="0.297" springref="0.4"'), (SLIDER, SLIDER + ' ref="0.25"'),
                         name="ref.xml")
    config = RunConfig(duration=3.0, initial={"theta": 0.05, "x": 0.1})
    a, b = (execute(Scenario(str(p), "pole-placement", config=config)).result for p in (base, shifted))
    # MuJoCo's kinematics use qpos - ref: the same physics, to the rounding of qpos = ref + state over
    # 3000 steps and of each model's finite-difference linearisation behind its gains (about 1e-11)
    for column in STATES:
        assert_allclose(b[column], a[column], rtol=0, atol=1e-9, err_msg=column)
    assert_allclose(b["qpos_hinge"] - 0.297, a["qpos_hinge"], rtol=0, atol=1e-9)
    assert_allclose(b["qpos_slider"] - 0.25, a["qpos_slider"], rtol=0, atol=1e-9)
    # at rest upright (theta0 = 0) the law needs no force: the base model's answer
    still = execute(Scenario(str(shifted), "pole-placement", config=RunConfig(duration=1.0))).result
    assert np.abs(still["u_cmd_N"]).max() < 1e-9 and np.abs(still["theta_rad"]).max() < 1e-12
    # batched runs read the same states
    law = design_law(str(base), "pole-placement", {})
    initial = np.array([[0.0, 0.1, 0.0, 0.0], [0.05, -0.2, 0.0, 0.0]])
    ra, rb = (run_batch(load_plant(str(p)), law, initial, duration=2.0) for p in (base, shifted))
    assert_allclose(rb.final, ra.final, rtol=0, atol=1e-9)


@pytest.mark.parametrize("edit, limit", [
    ((MOTOR, MOTOR.replace("/>", ' forcelimited="true" forcerange="-5 5"/>')), 5.0),
    ((SLIDER, SLIDER + ' actuatorfrclimited="true" actuatorfrcrange="-3 3"'), 3.0),
    ((MOTOR, MOTOR.replace('gear="1" ctrlrange="-100 100"', 'gear="2" ctrlrange="-10 10" forcerange="-30 30"')), 20.0),
    ((MOTOR, MOTOR.replace('gear="1" ctrlrange="-100 100"', 'gear="2" ctrlrange="-10 10" forcerange="-4 4"')), 8.0),
])
def test_the_force_limit_is_the_tightest_of_the_models_limits(edit, limit, katupitiya, tmp_path, capsys):
    path = katupitiya(edit)
    summary, log = tmp_path / "s.json", tmp_path / "r.mcap"
    assert main(["run", str(path), "--controller", "pole-placement", "--theta0-deg", "20", "--duration-s", "3",
                 "--quiet", "--json", str(summary), "--mcap", str(log)]) == 0
    s = json.loads(summary.read_text())
    assert s["force_limit_N"] == limit
    # MuJoCo's own clipping is the independent reference: the applied force sits at the limit
    # exactly when the run says the actuator saturated
    applied = mcapread.read_log(log).topics["/control"]["u_applied_N"]
    assert np.abs(applied).max() <= limit * (1 + 1e-12)
    at_limit = np.count_nonzero(np.abs(applied) >= limit * (1 - 1e-12))
    assert at_limit > 0 and abs(s["saturated_time_s"] - at_limit * 1e-3) <= 2e-3
    capsys.readouterr()
    assert main(["design", str(path), "--controller", "pole-placement", "--plant", "mujoco", "--theta0-deg", "20"]) == 0
    assert f"more than the actuator's {limit:g} N" in capsys.readouterr().err


@pytest.mark.parametrize("actuator, kind", [
    ('<position name="servo" joint="slider" kp="10" ctrlrange="-1 1"/>', "position"),
    ('<velocity name="servo" joint="slider" kv="10"/>', "velocity"),
    ('<intvelocity name="servo" joint="slider" kp="10" actrange="-1 1"/>', "intvelocity"),
    ('<damper name="servo" joint="slider" kv="10" ctrlrange="0 1"/>', "damper"),
    ('<general name="servo" joint="slider" biastype="affine" biasprm="1 0 0"/>', "biased general"),
    ('<general name="servo" joint="slider" dyntype="filter" dynprm="0.1"/>', "filter"),
    (MOTOR + '<position name="servo" joint="hinge" kp="1"/>', "position"),
])
@pytest.mark.parametrize("command", [["validate"], ["design", "--controller", "lqr", "--plant", "mujoco"],
                                     ["run", "--controller", "lqr", "--duration-s", "1", "--quiet"]])
def test_actuators_that_are_not_force_actuators_are_refused_by_name(actuator, kind, command, katupitiya, capsys):
    path = katupitiya((MOTOR, actuator))
    assert main([command[0], str(path), *command[1:]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and "actuator 'servo'" in err[0] and kind in err[0], err


@pytest.mark.parametrize("edit, word", [((HINGE, HINGE + ' stiffness="2"'), "stiffness"),
                                        ((SLIDER, SLIDER + ' frictionloss="0.1"'), "frictionloss"),
                                        ((SLIDER, SLIDER + ' range="1 2" limited="true"'), "range")])
def test_springs_dry_friction_and_a_track_range_off_the_equilibrium_are_refused(edit, word, katupitiya, capsys):
    path = katupitiya(edit)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0], err


def test_unnamed_joints_and_actuators_work_and_are_named_by_index(katupitiya, tmp_path, capsys):
    path = katupitiya((HINGE, 'type="hinge"'), (MOTOR, '<motor joint="slider" gear="1" ctrlrange="-100 100"/>'),
                      ('<jointpos name="theta" joint="hinge"/>', ""),
                      ('<jointvel name="theta_dot" joint="hinge"/>', ""))
    out = tmp_path / "v.json"
    assert main(["validate", str(path), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["hinge"] == "joint #1"
    assert main(["design", str(path), "--controller", "lqr", "--plant", "mujoco"]) == 0
    assert main(["run", str(path), "--controller", "lqr", "--theta0-deg", "3", "--duration-s", "1", "--quiet"]) == 0
    assert main(["sweep", "roa", str(path), "--controller", "lqr", "--resolution-deg", "2", "--duration-s", "3",
                 "--quiet"]) == 0
    two = katupitiya(('<body name="pole" pos="0 0 0.05">', '<body pos="0 0 0.05"><joint type="hinge" axis="0 1 0"/>'
                      '<inertial pos="0 0 0.3" mass="0.1" diaginertia="1e-6 1e-6 1e-6"/></body><body name="pole" pos="0 0 0.05">'),
                     (HINGE, 'type="hinge"'), ('<jointpos name="theta" joint="hinge"/>', ""),
                     ('<jointvel name="theta_dot" joint="hinge"/>', ""), name="two.xml")
    capsys.readouterr()
    assert main(["validate", str(two)]) == 2
    assert "the cart carries 2 pendulums side by side (joint #1, joint #2)" in capsys.readouterr().err
