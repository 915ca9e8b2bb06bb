"""The documents' plants as Gymnasium environments (invpend_mj.envs, docs/envs.md): Gymnasium's own checker on every id,
the reference policies against the linear closed loop and doc 000's eq (21), the dynamics against ``invpend run``'s
record bit for bit, the vector env against single envs bit for bit, autoreset included."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import gymnasium as gym  # the [gym] extra; the test extra installs it
import mujoco
import numpy as np
import pytest
import scipy.linalg
from gymnasium.utils.env_checker import check_env

import invpend_mj.envs
from invpend_mj.design import laws
from invpend_mj.documents import doc000, doc002
from invpend_mj.errors import InputError
from invpend_mj.linear import analytic
from invpend_mj.sim import observer, simulate
from invpend_mj.sim.signals import Reference

DATA = Path(__file__).parent / "data"
USER_MODEL = {"model": str(DATA / "gymnasium_inverted_pendulum.xml")}
STATES = ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps")
BOX_ADVICE = ("recommend using a symmetric and normalized space", "is probably too low", "is probably too high")
"""check_env's advice on Box spaces, which these envs take (the actuator's own units, unbounded velocities)."""


def make(env_id: str, **kwargs):
    return gym.make(env_id, **({**USER_MODEL, **kwargs} if env_id.endswith("CartPole-v0") else kwargs))


CHAIN = {"model": str(DATA / "gymnasium_inverted_double_pendulum.xml")}


@pytest.mark.parametrize("env_id, kwargs", [*((i, {}) for i in invpend_mj.envs.IDS), ("invpend_mj/CartPole-v0", CHAIN)])
def test_check_env_passes_for_every_id_render_included(env_id, kwargs):
    env = make(env_id, render_mode="rgb_array", **kwargs)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # raises on any failed check; renders rgb_array through the spec too
    others = [str(w.message) for w in seen if not any(a in str(w.message) for a in BOX_ADVICE)]
    assert others == []
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (360, 480, 3) and frame.dtype == np.uint8 and frame.std() > 0  # a picture, not a blank
    env.close()


def test_the_overlay_is_off_by_default_and_draws_text_at_the_top_left_when_asked():
    aircraft = "invpend_mj/VectoredNozzleAircraft-v0"
    plain, text = (gym.make(aircraft, render_mode="rgb_array", overlay=o) for o in (False, True))
    for env in (plain, text):
        env.reset(options={"initial": {"theta": 0.05}})
    a, b = plain.render(), text.render()
    assert (a[:90, :240] != b[:90, :240]).any() and np.array_equal(a[120:], b[120:])


def test_human_render_is_refused_with_the_reason():
    with pytest.raises(InputError, match="off-screen only"):
        gym.make("invpend_mj/CartpoleKatupitiya-v0", render_mode="human")


def test_importing_the_package_does_not_import_gymnasium():
    code = "import sys, invpend_mj, invpend_mj.app.cli; print('gymnasium' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tempfile.gettempdir())
    assert out.returncode == 0 and out.stdout.strip() == "False", out.stderr


def episode(env, policy, initial, steps):
    """Run ``policy`` from ``initial`` (names -> SI); return the observations, the return, and how it ended."""
    obs, _ = env.reset(options={"initial": initial})
    rows, total = [obs], 0.0
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        rows.append(obs)
        total += reward
        if terminated or truncated:
            break
    return np.array(rows), total, terminated, truncated


def test_doc002_pole_placement_keeps_the_pole_up_1000_steps_from_2_deg_as_the_linear_loop():
    env = gym.make("invpend_mj/CartpoleKatupitiya-v0")
    policy = env.unwrapped.reference_policy("pole-placement")
    theta0 = math.radians(2.0)
    rows, total, terminated, truncated = episode(env, policy, {"theta": theta0}, 1000)
    assert total == 1000 and truncated and not terminated
    # the independent value: doc 002's analytic linear model sampled and held over each 10 ms step (zero-order hold:
    # one matrix exponential), u = -K x; MuJoCo's nonlinear plant stays within 2 % of theta0 of it all the way
    lin = analytic.state_space(doc002.PARAMS)
    assert lin.states == env.unwrapped.observation_names
    K = np.array([policy.law.K[policy.law.states.index(s)] for s in lin.states])
    block = np.zeros((5, 5))
    block[:4, :4], block[:4, 4] = lin.A, lin.B[:, 0]
    hold = scipy.linalg.expm(block * env.unwrapped.dt)
    x, linear = np.array([0.0, theta0, 0.0, 0.0]), []
    for _ in range(1000):
        x = hold[:4, :4] @ x + hold[:4, 4] * -(K @ x)
        linear.append(x)
    assert np.abs(rows[1:] - np.array(linear)).max() < 0.02 * theta0
    assert np.abs(rows[:, 1]).max() <= theta0 * 1.0001


def test_aircraft_pd_holds_doc000s_step_at_eq21s_angle():
    env = gym.make("invpend_mj/VectoredNozzleAircraft-v0")  # 1000 steps of 10 ms
    U = float(doc000.PRINTED["u_max"])
    policy = env.unwrapped.reference_policy("pd-aircraft", reference=U)
    rows, total, terminated, _ = episode(env, policy, {}, 1000)
    p = doc000.PARAMS
    theta_inf = -p.l / (p.I * doc000.OMEGA_Z**2) * U  # eq (21) with eq (20)'s gains: -l U / (I omega_z^2)
    assert not terminated and total == 1000
    assert rows[-1][1] == pytest.approx(theta_inf, rel=0.01)
    assert abs(rows[-1][3]) < 1e-3  # come to rest there


def test_aircraft_pd_brings_the_steps_angle_back_once_the_step_is_released():
    env = gym.make("invpend_mj/VectoredNozzleAircraft-v0")
    p = doc000.PARAMS
    theta_inf = -p.l / (p.I * doc000.OMEGA_Z**2) * float(doc000.PRINTED["u_max"])  # -9.35 deg, eq (21)
    rows, total, terminated, _ = episode(env, env.unwrapped.reference_policy("pd-aircraft"), {"theta": theta_inf}, 1000)
    assert not terminated and total == 1000
    assert abs(rows[-1][1]) < 1e-4 * abs(theta_inf)  # back upright by 10 s (double pole at -omega_z = -2 1/s)


def test_a_chain_is_an_env_with_its_states_and_lqr_keeps_it_up():
    env = gym.make("invpend_mj/CartPole-v0", **CHAIN)
    assert env.unwrapped.observation_names == ("x", "theta1", "theta2", "x_dot", "theta1_dot", "theta2_dot")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (6,)
    rows, total, terminated, _ = episode(env, env.unwrapped.reference_policy("lqr"), {"theta1": 0.02}, 1000)
    assert total == 1000 and not terminated and np.abs(rows[-1][1:3]).max() < 1e-3


@pytest.mark.parametrize("env_id", invpend_mj.envs.IDS)
def test_a_zero_policy_falls(env_id):
    env = make(env_id)
    zero = lambda obs: np.zeros(1)
    rows, total, terminated, truncated = episode(env, zero, {"theta": math.radians(2.0)}, 1000)
    assert terminated and not truncated and total < 1000
    assert abs(rows[-1][1]) >= env.unwrapped.theta_limit  # it ended because |theta| reached the limit


@pytest.mark.parametrize(
    "model, law, control_period, reference, theta0_deg",
    [
        ("cartpole_katupitiya", "pole-placement", 0.001, 0.0, 5.0),
        ("cartpole_hamidi1973", "three-state", 0.01, 0.0, 3.0),  # the env's default period
        ("vectored_nozzle_aircraft", "pd-aircraft", 0.002, float(doc000.PRINTED["u_max"]), 0.0),  # rate limit acting
    ],
)
def test_env_dynamics_equal_invpend_runs_bit_for_bit(model, law, control_period, reference, theta0_deg):
    env_id = next(i for i, m in zip(invpend_mj.envs.IDS, invpend_mj.envs.BUNDLED.values()) if m == model)
    env = gym.make(env_id, control_period_s=control_period, max_episode_steps=-1)
    policy = env.unwrapped.reference_policy(law, reference=reference)
    initial = {"theta": math.radians(theta0_deg)}
    duration = 2.0
    steps = round(duration / env.unwrapped.dt)
    rows, _, terminated, _ = episode(env, policy, initial, steps)
    plant = env.unwrapped.plant
    config = simulate.RunConfig(
        duration=duration, initial=initial, reference=Reference(reference), control_period=control_period
    )
    result = simulate.run(plant, laws.design_law(model, law, {}), config)
    record = np.column_stack([result[c] for c in STATES])[:: env.unwrapped.frame_skip]
    assert not terminated and len(rows) == len(record) == steps + 1
    assert np.array_equal(rows, record)  # bit for bit
    if plant.drive == "nozzle":
        assert result["rate_limited"].any()  # the nozzle's rate limit acted in this run
        nozzle = result["qpos_nozzle"][-1]
        assert env.unwrapped.data.qpos[plant.nozzle_qpos] == nozzle


def test_measured_env_equals_invpend_run_measure_with_no_observer_bit_for_bit():
    """Doc 001's rig reads theta, theta_dot and x_dot (its three-state law's states), theta from a 4096-count
    encoder, 2 ms late; ``invpend run --measure ... --counts ... --measure-delay-s ... --observer none``."""
    model, law, measure, counts = "cartpole_hamidi1973", "three-state", "theta,theta_dot,x_dot", "theta=4096"
    delay, tc = 0.002, 0.005
    env = gym.make(
        "invpend_mj/CartpoleHamidi1973-v0", control_period_s=tc, max_episode_steps=-1, measure=measure, counts=counts,
        measure_delay_s=delay,
    )  # fmt: skip
    policy = env.unwrapped.reference_policy(law)
    initial = {"theta": math.radians(3.0)}
    obs, _ = env.reset(options={"initial": initial})
    states, readings = [env.unwrapped.state()], [obs]
    for _ in range(400):
        obs, *_ = env.step(policy(obs))
        states.append(env.unwrapped.state())
        readings.append(obs)
    plant, designed = env.unwrapped.plant, laws.design_law(model, law, {})
    estimator = observer.from_options(
        plant, designed, laws.design_model(model, law, {}), measure=measure, kind="none", poles=None,
        counts=counts, delay=delay, noise={}, process_std=None, start="measured", tc=tc,
    )  # fmt: skip
    config = simulate.RunConfig(duration=2.0, initial=initial, control_period=tc, estimator=estimator)
    result = simulate.run(plant, designed, config)
    every = env.unwrapped.frame_skip
    assert np.array_equal(np.array(states), np.column_stack([result[c] for c in STATES])[::every])
    measured = ["meas_theta_rad", "meas_theta_dot_radps", "meas_x_dot_mps"]
    assert np.array_equal(np.array(readings), np.column_stack([result[c] for c in measured])[::every])


def singles_against_vector(env_id: str, n: int, steps: int, seed: int, action, **kwargs):
    """Step ``n`` single envs (seeds seed..seed+n-1, reset after each end as next-step autoreset does) and one vector
    env of n copies with the same actions; assert every observation, reward and end equal; return the ends seen."""
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    obs, _ = vec.reset(seed=seed)
    assert np.array_equal(obs, np.array([e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]))
    ended, ends = np.zeros(n, dtype=bool), np.zeros(2, dtype=int)
    for k in range(steps):
        actions = action(k, obs)
        obs, reward, terminated, truncated, _ = vec.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:
                o, r, t, tr = env.reset()[0], 0.0, False, False
            else:
                o, r, t, tr, _ = env.step(actions[i])
            assert np.array_equal(o, obs[i]) and (r, t, tr) == (reward[i], terminated[i], truncated[i]), (k, i)
            ended[i] = t or tr
        ends += terminated.sum(), truncated.sum()
    return ends


def test_vector_env_copies_equal_single_envs_bit_for_bit_with_autoreset():
    rng = np.random.default_rng(3)
    full = np.array([[100.0], [0.0], [-100.0], [0.0], [100.0]])  # three copies pushed over, two nudged at random
    push = lambda k, obs: np.where(full != 0, full, rng.uniform(-1.0, 1.0, full.shape))
    ends = singles_against_vector(
        "invpend_mj/CartpoleKatupitiya-v0", 5, 400, 11, push, theta_limit_deg=8.0, max_episode_steps=70
    )
    assert ends[0] > 0 and ends[1] > 0  # episodes that fell and episodes cut by the time limit, each reset after


def test_vector_env_measured_channels_equal_single_envs_noise_counts_and_delay_included():
    rng = np.random.default_rng(4)
    push = lambda k, obs: rng.uniform(-100.0, 100.0, (len(obs), 1))
    channels = dict(measure="x,theta", noise={"theta": 2e-3}, counts="theta=4096", measure_delay_s=0.004)
    ends = singles_against_vector(
        "invpend_mj/CartpoleKatupitiya-v0", 4, 150, 2, push, theta_limit_deg=10.0, frame_skip=3, **channels
    )
    assert ends[0] > 0  # copies restarted: their readings start afresh, as a single env's


def test_vector_env_reference_policy_equals_the_single_envs():
    aircraft = "invpend_mj/VectoredNozzleAircraft-v0"
    vec = gym.make_vec(aircraft, num_envs=3, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    policy = vec.unwrapped.reference_policy("pd-aircraft", reference=float(doc000.PRINTED["u_max"]))
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 3 and all(f.shape == (360, 480, 3) for f in frames)
    vec.close()
    ends = singles_against_vector(
        "invpend_mj/VectoredNozzleAircraft-v0", 3, 300, 5, lambda k, obs: policy(obs), frame_skip=3
    )
    assert ends.sum() == 0


def test_measured_channels_are_quantised_counts_of_the_state():
    env = gym.make("invpend_mj/CartpoleKatupitiya-v0", measure="x,theta", counts="theta=4096,x=10000")
    obs, _ = env.reset(options={"initial": {"theta": math.radians(1.234), "x": 0.01237}})
    assert env.observation_space.shape == (2,)
    assert obs[1] * 4096 / (2 * math.pi) == round(math.radians(1.234) * 4096 / (2 * math.pi))
    assert obs[0] * 10000 == pytest.approx(round(0.01237 * 10000), abs=1e-9)
    with pytest.raises(InputError, match="theta_dot"):  # LQR feeds back the rates, which are not measured
        env.unwrapped.reference_policy("lqr")


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"frame_skip": 0}, "frame_skip=0"),
        ({"frame_skip": 2, "control_period_s": 0.005}, "disagree"),
        ({"control_period_s": 0.0015}, "whole number of 0.001 s steps"),
        ({"theta_limit_deg": 95.0}, "theta_limit_deg=95"),
        ({"noise": {"x": 0.01}}, "need measure"),
        ({"measure": "x,phi"}, "unknown state 'phi'"),
    ],
)
def test_bad_options_are_refused_by_name(kwargs, words):
    with pytest.raises(InputError, match=words):
        gym.make("invpend_mj/CartpoleKatupitiya-v0", **kwargs)


def test_unknown_reset_options_are_refused():
    env = gym.make("invpend_mj/CartpoleKatupitiya-v0")
    with pytest.raises(InputError, match="only 'initial'"):
        env.reset(options={"inital": {"theta": 0.1}})
    with pytest.raises(InputError, match=re.escape("expected |theta0| <")):
        env.reset(options={"initial": {"theta": 2.0}})  # past the fall limit, as invpend run refuses it
    vec = gym.make_vec("invpend_mj/CartpoleKatupitiya-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(InputError, match="only 'reset_mask'"):
        vec.reset(options={"initial": {"theta": 0.1}})


KATUPITIYA = "invpend_mj/CartpoleKatupitiya-v0"


def vector(env_id: str = KATUPITIYA, n: int = 3, **kwargs):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def test_a_simulation_mujoco_resets_terminates_with_the_reason_single_and_vector(tmp_path):
    """A user's cart motor of ctrlrange 1e12 pushed with 1e9 (1e11 N through gear 100): the cart's speed passes
    MuJoCo's 1e10 bound and MuJoCo resets the data (its BADQACC counter rises, the state back at qpos0: alive to a
    look at the state alone), which a run stops as "warning"; the env ends the episode there, the vector env that
    copy alone."""
    xml = (DATA / "gymnasium_inverted_pendulum.xml").read_text().replace('ctrlrange="-3 3"', 'ctrlrange="-1e12 1e12"')
    path = tmp_path / "strong.xml"
    path.write_text(xml)
    env = gym.make("invpend_mj/CartPole-v0", model=str(path))
    env.reset(seed=0)
    k, terminated = 0, False
    while not terminated and k < 50:
        obs, reward, terminated, truncated, info = env.step(np.array([1e9]))
        k += 1
    last = obs
    assert terminated and reward == 0.0 and info["stop"] == "warning" and "mjWARN_BADQACC" in info["message"]
    assert env.unwrapped.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
    vec = vector("invpend_mj/CartPole-v0", 2, model=str(path))
    vec.reset(seed=0)
    for _ in range(k):
        obs, reward, terminated, truncated, info = vec.step(np.array([[1e9], [0.0]]))
    assert terminated.tolist() == [True, False] and reward.tolist() == [0.0, 1.0]
    assert info["stop"][0] == "warning" and info["_stop"].tolist() == [True, False]
    assert "mjWARN_BADQACC" in info["message"][0] and np.array_equal(obs[0], last)  # as the single env, bit for bit
    obs, reward, terminated, truncated, info = vec.step(np.zeros((2, 1)))  # copy 0 autoreset: its counters afresh
    assert reward.tolist() == [0.0, 1.0] and not terminated.any() and info == {}


def test_a_fall_says_so_in_info():
    env = gym.make(KATUPITIYA)
    env.reset(options={"initial": {"theta": 0.5}})
    for _ in range(200):
        *_, terminated, _, info = env.step(np.zeros(1))
        if terminated:
            break
    assert terminated and info["stop"] == "fell" and "fell at t" in info["message"]


@pytest.mark.parametrize(
    "initial, words",
    [
        ({"theta_dot": 1e200}, "theta_dot"),  # MuJoCo would reset it at the first step: the tester's case
        ({"theta_dot": 700.0}, "theta_dot"),  # past invpend run's --theta-dot0-degps range, 36000 deg/s
        ({"x_dot": 1e9}, "x_dot"),
        ({"x": 2e6}, "x"),
        ({"theta": "0.1"}, "theta"),
        ({"theta": True}, "theta"),
        ({"theta": None}, "theta"),
    ],
)
def test_absurd_initial_states_are_refused(initial, words):
    env = gym.make(KATUPITIYA)
    with pytest.raises(InputError, match=re.escape(words)):
        env.reset(options={"initial": initial})


def test_an_initial_state_already_past_the_envs_own_limits_is_refused():
    with pytest.raises(InputError, match="theta_limit_deg"):
        gym.make(KATUPITIYA, theta_limit_deg=10.0).reset(options={"initial": {"theta": 0.2}})  # 11.5 deg
    with pytest.raises(InputError, match="x_limit_m"):
        gym.make(KATUPITIYA, x_limit_m=0.5).reset(options={"initial": {"x": -0.5}})
    with pytest.raises(InputError, match="initial"):
        gym.make(KATUPITIYA).reset(options={"initial": [0.1]})


@pytest.mark.parametrize("action", [np.array([np.nan]), np.array([np.inf]), None, "1"])
def test_a_non_finite_or_missing_action_is_refused(action):
    env = gym.make(KATUPITIYA)
    env.reset(seed=0)
    with pytest.raises(InputError, match=re.escape("shape (1,)")):
        env.step(action)
    vec = vector()
    vec.reset(seed=0)
    with pytest.raises(InputError, match=re.escape("shape (3, 1)")):
        vec.step(np.array([[0.0], [np.nan if action is not None else 0.0], [None if action is None else 0.0]]))


@pytest.mark.parametrize("action", [np.array([1.0, 2.0]), np.array([[1.0]]), 1.0, np.array([]), [[0.5]]])
def test_an_action_of_the_wrong_shape_is_refused(action):
    env = gym.make(KATUPITIYA)
    env.reset(seed=0)
    with pytest.raises(InputError, match=re.escape("expected shape (1,)")):
        env.step(action)
    assert gym.spaces.Box(-1.0, 1.0, (1,), np.float64).contains(np.array([0.5]))  # what it takes instead


@pytest.mark.parametrize("actions", [np.zeros((3, 2)), np.zeros(3), np.zeros((2, 1)), np.zeros((3, 1, 1))])
def test_a_vector_action_of_the_wrong_shape_is_refused(actions):
    vec = vector()
    vec.reset(seed=0)
    with pytest.raises(InputError, match=re.escape("expected shape (3, 1)")):
        vec.step(actions)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"measure": "x,theta", "noise": {"theta": -1.0}}, "noise"),
        ({"measure": "x,theta", "noise": {"theta": math.nan}}, "noise"),
        ({"measure": "x,theta", "noise": {"theta": math.inf}}, "noise"),
        ({"measure": "x,theta", "noise": {"theta": "big"}}, "noise"),
        ({"measure": "x,theta", "noise": [0.1]}, "noise"),
        ({"measure": "theta", "noise": {"x": 1e-3}}, "noise"),  # x not measured
        ({"measure": "x,theta", "measure_delay_s": -0.001}, "measure_delay_s"),
        ({"measure": "x,theta", "measure_delay_s": math.nan}, "measure_delay_s"),
        ({"measure": "x,theta", "measure_delay_s": math.inf}, "measure_delay_s"),
        ({"measure": "x,theta", "measure_delay_s": 0.0015}, "measure_delay_s"),
        ({"measure": "x,theta", "counts": "theta=0"}, "counts"),
        ({"measure": ["x", "theta"]}, "measure"),
        ({"measure": "x,phi"}, "measure"),
        ({"control_period_s": 0.0015}, "control_period_s"),
        ({"control_period_s": -0.01}, "control_period_s"),
        ({"control_period_s": "0.01"}, "control_period_s"),
        ({"frame_skip": 2.0}, "frame_skip"),
        ({"theta_limit_deg": "10"}, "theta_limit_deg"),
        ({"theta_limit_deg": math.nan}, "theta_limit_deg"),
        ({"x_limit_m": "1"}, "x_limit_m"),
        ({"x_limit_m": math.nan}, "x_limit_m"),
        ({"reset_noise_scale": "0.1"}, "reset_noise_scale"),
        ({"reset_noise_scale": 5.0}, "reset_noise_scale"),  # past the 89 deg fall limit: a reset could start fallen
        ({"reset_noise_scale": 0.2, "theta_limit_deg": 10.0}, "reset_noise_scale"),
        ({"reset_noise_scale": 0.5, "x_limit_m": 0.4}, "reset_noise_scale"),
        ({"overlay": "yes"}, "overlay"),
        ({"width": 0}, "width"),
        ({"width": -5}, "width"),
        ({"width": 100.5}, "width"),
        ({"height": 10**6}, "height"),
        ({"height": "360"}, "height"),
        ({"nozzle": "magic"}, "nozzle"),
        ({"limits": 3}, "limits"),
        ({"model": "cartpole_hamidi1973"}, "model"),  # a fixed id's plant is its own
    ],
)
def test_bad_options_are_refused_naming_the_envs_keyword(kwargs, words):
    with pytest.raises(InputError, match=re.escape(words)) as refused:
        gym.make(KATUPITIYA, **kwargs)
    message = str(refused.value)
    assert "\n" not in message and "--" not in message, message  # one line, no CLI flag


@pytest.mark.parametrize("kwargs, words", [({"model": 123}, "model"), ({"model": ["a.xml"]}, "model"), ({}, "model")])
def test_cartpole_v0s_model_must_be_a_path(kwargs, words):
    with pytest.raises(InputError, match=words):
        gym.make("invpend_mj/CartPole-v0", **kwargs)


def test_a_fixed_vector_id_refuses_model_too():
    with pytest.raises(InputError, match="only invpend_mj/CartPole-v0 takes model="):
        vector(model="cartpole_hamidi1973")


@pytest.mark.parametrize("nthread", [0, -1, 10**6, 2.0, "2"])
def test_a_vector_envs_threads_are_checked(nthread):
    with pytest.raises(InputError, match="nthread"):
        vector(nthread=nthread)


@pytest.mark.parametrize(
    "name, options, words",
    [
        ("bogus", {}, "reference_policy('bogus')"),
        ("lqr", {"omega_z": 2.0}, "omega_z"),
        ("pd-aircraft", {"omega_z": -2.0}, "omega_z"),
        ("lqr", {"r": "0.01"}, "r"),
        (3, {}, "reference_policy(3)"),
    ],
)
def test_reference_policy_options_are_refused_by_the_envs_names(name, options, words):
    env = gym.make(KATUPITIYA if name != "pd-aircraft" else "invpend_mj/VectoredNozzleAircraft-v0")
    with pytest.raises(InputError, match=re.escape(words)) as refused:
        env.unwrapped.reference_policy(name, **options)
    assert "--" not in str(refused.value)


@pytest.mark.parametrize("obs", [np.zeros(3), np.zeros(5), np.zeros((2, 3)), np.array([np.nan, 0, 0, 0]), "x"])
def test_a_policy_refuses_an_observation_of_the_wrong_shape(obs):
    policy = gym.make(KATUPITIYA).unwrapped.reference_policy("pole-placement")
    with pytest.raises(InputError, match=re.escape("(4,)")):
        policy(obs)
