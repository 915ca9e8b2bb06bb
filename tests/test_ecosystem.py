"""The ecosystem's cart-poles, as their public definitions write them (tests/data/): Gymnasium's
InvertedPendulum-v5 (its pole tilted at qpos0, RK4) and dm_control's cart-pole (RK4); a pole that
hangs at qpos0; each against an independent linearisation, the geometry, and expm."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import scipy.linalg
from conftest import in_process

from invpend_mj.linear import linearize
from invpend_mj.model.extract import find_cartpole

DATA = Path(__file__).resolve().parent / "data"
GYM = DATA / "gymnasium_inverted_pendulum.xml"
DMC = DATA / "dm_control_cartpole.xml"


def hanging(tmp_path: Path) -> Path:
    """Gymnasium's model with its pole hanging down at qpos0 (a swing-up task's start), hinge unlimited."""
    text = GYM.read_text().replace('fromto="0 0 0 0.001 0 0.6"', 'fromto="0 0 0 0 0 -0.6"')
    path = tmp_path / "hanging.xml"
    path.write_text(text.replace('range="-90 90" type="hinge"', 'limited="false" type="hinge"'))
    return path


def independent_poles(path: Path, hinge_qpos: float | None = None) -> np.ndarray:
    """Open-loop poles from centred differences of MuJoCo's qacc about qpos0, the joint "hinge" at
    ``hinge_qpos`` if given (a second linearisation, written here: qpos perturbed directly, every DOF
    a scalar joint)."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    q0 = m.qpos0.copy()
    if hinge_qpos is not None:
        q0[m.joint("hinge").qposadr[0]] = hinge_qpos

    def qacc(q, v):
        d.qpos[:], d.qvel[:], d.ctrl[:] = q, v, 0
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    eps, n = 1e-6, m.nv
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = eps
        A[n:, i] = (qacc(q0 + e, np.zeros(n)) - qacc(q0 - e, np.zeros(n))) / (2 * eps)
        A[n:, n + i] = (qacc(q0, e) - qacc(q0, -e)) / (2 * eps)
    return np.sort_complex(np.linalg.eigvals(A))


def validated(path: Path, tmp_path: Path, says: str = "upright equilibrium: hinge at") -> dict:
    """Return ``invpend validate``'s JSON of ``path``, having checked it exits 0 and its text ``says``."""
    out = tmp_path / "v.json"
    r = in_process("validate", str(path), "--json", str(out))
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert says in r.stdout
    return json.loads(out.read_text())


def poles(report_poles) -> np.ndarray:
    return np.sort_complex(np.array([complex(*p) if isinstance(p, list) else complex(p) for p in report_poles]))


def test_gymnasiums_tilted_pole_is_balanced_at_the_equilibrium_its_geometry_gives(tmp_path):
    v = validated(GYM, tmp_path)
    # the pole's only geom is a uniform capsule from (0, 0, 0) to (0.001, 0, 0.6): its centre of mass
    # is at (0.0005, 0, 0.3); turning it upright about +y takes -atan(0.0005 / 0.3)
    expected = -math.degrees(math.atan2(0.0005, 0.3))
    assert v["equilibrium_offset_deg"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert abs(expected + 0.0955) < 1e-4
    assert v["max_rel_diff_A"] <= 1e-6 and v["max_rel_diff_B"] <= 1e-6
    np.testing.assert_allclose(poles(v["poles_mujoco"]), independent_poles(GYM, math.radians(expected)),
                               rtol=1e-6, atol=1e-6)


def test_a_hanging_pole_is_balanced_upright_half_a_turn_away(tmp_path):
    path = hanging(tmp_path)
    v = validated(path, tmp_path)
    assert v["equilibrium_offset_deg"] == pytest.approx(180.0, abs=1e-9)
    np.testing.assert_allclose(poles(v["poles_mujoco"]), independent_poles(path, math.pi), rtol=1e-6, atol=1e-6)
    r = in_process("run", str(path), "--controller", "lqr", "--theta0-deg", "2", "--duration-s", "5", "--quiet",
                "--json", "-")
    summary = json.loads(r.stdout)
    assert r.returncode == 0 and not summary["fell"] and summary["equilibrium_offset_deg"] == pytest.approx(180)
    assert abs(summary["steady_state_rad"]) < math.radians(2) / 2  # brought back toward the upright


def test_an_upright_equilibrium_outside_the_hinges_range_is_refused(tmp_path):
    path = hanging(tmp_path)
    path.write_text(path.read_text().replace('limited="false" type="hinge"', 'range="-90 90" type="hinge"'))
    r = in_process("validate", str(path))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert str(path) in r.stderr and "does not hold its upright equilibrium" in r.stderr


@pytest.mark.parametrize("path", [GYM, DMC], ids=["gymnasium", "dm_control"])
def test_an_ecosystem_cartpole_designs_on_its_own_analytic_model_and_stays_up(path, tmp_path):
    out = tmp_path / "d.json"
    r = in_process("design", str(path), "--controller", "lqr", "--json", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["plant"] == "analytic"
    assert "closed-loop poles, analytic model" in r.stdout and "closed-loop poles, MuJoCo linearisation" in r.stdout
    for key in ("poles_analytic", "poles_mujoco"):
        assert poles(d[key]).real.max() < 0
    r = in_process("run", str(path), "--controller", "lqr", "--theta0-deg", "2", "--duration-s", "5", "--quiet",
                "--json", "-")
    summary = json.loads(r.stdout)
    assert r.returncode == 0 and summary["stop"] == "finished" and not summary["fell"]


def test_the_rk4_transition_is_expm_to_rk4s_order():
    # one RK4 step of a linear system is the Taylor series of expm(A h) to h^4: the difference is
    # (A h)^5 / 120 + O(h^6), so halving h divides it by 32
    m = mujoco.MjModel.from_xml_path(str(DMC))
    cart = find_cartpole(m, str(DMC))
    A = linearize.cartpole(m, cart).A
    diff = {}
    for h in (0.04, 0.02):
        dis = linearize.discrete(m, cart, h)
        idx = [dis.states.index(s) for s in ("x", "theta", "x_dot", "theta_dot")]
        Ad = dis.Ad[np.ix_(idx, idx)]
        diff[h] = np.abs(Ad - scipy.linalg.expm(A * h)).max()
        assert diff[h] <= 1.5 * np.abs(np.linalg.matrix_power(A * h, 5)).max() / 120
    assert 25 < diff[0.04] / diff[0.02] < 40


def test_the_step_differences_equal_mujocos_transition_where_it_has_one():
    m = mujoco.MjModel.from_xml_path(str(DMC))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    nx = 2 * m.nv + m.na
    A, B = np.zeros((nx, nx)), np.zeros((nx, m.nu))
    mujoco.mjd_transitionFD(m, d, 1e-6, True, A, B, None, None)
    Ad, Bd = linearize._step_differences(m, d)
    np.testing.assert_allclose(Ad, A, atol=1e-8)
    np.testing.assert_allclose(Bd, B, atol=1e-8)


def test_a_batch_from_gymnasiums_tilted_pole_starts_at_its_equilibrium_as_a_single_run_does():
    from invpend_mj.design import laws
    from invpend_mj.model.plant import load_plant
    from invpend_mj.sim import batch, simulate
    from invpend_mj.sim.simulate import RunConfig

    plant = load_plant(str(GYM))
    law = laws.design_law(str(GYM), "lqr", {})
    theta0 = np.radians([1.0, -3.0, 5.0])
    grid = batch.run_batch(plant, law, np.column_stack([np.zeros(3), theta0, np.zeros(3), np.zeros(3)]), duration=2.0)
    for i, th in enumerate(theta0):
        r = simulate.run(plant, law, RunConfig(duration=2.0, initial={"theta": float(th)}))
        assert r["theta_rad"][0] == th
        assert np.array_equal(grid.final[i], [r[c][-1] for c in ("x_m", "theta_rad", "x_dot_mps", "theta_dot_radps")])


SIBLING = """<mujoco><worldbody>
  <body name="cart"><joint name="slider" type="slide" axis="1 0 0"/><geom type="box" size=".1 .1 .1" mass="1"/>
  </body>
  <body name="pole"><joint name="hinge" type="hinge" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0 0 .5" size=".02"/></body>
</worldbody><actuator><motor joint="slider" ctrlrange="-1 1"/></actuator></mujoco>"""


@pytest.mark.parametrize("edit, expected", [
    (lambda t: t.replace('<joint axis="0 1 0" name="hinge"', '<joint axis="0 0 1" name="hinge"'),
     "is not perpendicular"),
    (lambda t: SIBLING, "joint 'hinge' is not under the slide joint 'slider'"),
    (lambda t: t.replace('range="-1 1" type="slide"/>',
                         'range="-1 1" type="slide"/><joint name="s2" type="slide" axis="0 1 0" limited="false"/>'),
     "2 candidate slide joints"),
    (lambda t: t.replace('<motor ctrllimited="true" ctrlrange="-3 3" gear="100" joint="slider" name="slide"/>', ""),
     "no force actuator drives the slide"),
    (lambda t: t.replace('name="slide"/>', 'name="slide"/><motor joint="hinge" name="torque"/>'),
     "actuator 'torque' drives the hinge joint 'hinge'"),
], ids=["vertical-hinge", "hinge-not-under-slider", "two-sliders", "no-actuator", "actuator-on-hinge"])
def test_a_model_that_is_not_a_cartpole_is_one_line_exit_2_and_nothing_written(tmp_path, edit, expected):
    path = tmp_path / "m.xml"
    path.write_text(edit(GYM.read_text()))
    out = tmp_path / "s.json"
    r = in_process("run", str(path), "--controller", "lqr", "--duration-s", "1", "--quiet", "--json", str(out))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and expected in r.stderr, r.stderr
    assert str(path) in r.stderr and not out.exists()


def test_a_video_of_a_model_without_a_follow_camera_tracks_its_cart(tmp_path):
    import subprocess

    import imageio_ffmpeg

    video = tmp_path / "gym.mp4"
    r = in_process("run", str(GYM), "--controller", "lqr", "--theta0-deg", "5", "--duration-s", "1", "--quiet",
                "--mp4", str(video), "--fps", "10")
    assert r.returncode == 0, r.stderr
    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(video), "-f", "rawvideo",
                          "-pix_fmt", "rgb24", "-"], capture_output=True, check=True).stdout
    frames = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 480, 640, 3)
    assert len(frames) == 10
    # the pole (rgba 0 0.7 0.7) is drawn: cyan pixels, with more green and blue than red
    cyan = (frames[..., 1].astype(int) - frames[..., 0] > 60) & (frames[..., 2].astype(int) - frames[..., 0] > 60)
    assert cyan.reshape(len(frames), -1).sum(axis=1).min() > 200


def test_a_cart_resting_on_a_floor_is_refused_naming_the_contact(tmp_path):
    # dm_control's cart-pole with its cart lowered onto the floor: with contact on, the floor's friction
    # would act on the cart, which the cart-pendulum model does not have; with contact off (as dm_control
    # writes it) the same cart validates
    lowered = DMC.read_text().replace('<body name="cart" pos="0 0 1">', '<body name="cart" pos="0 0 0.04">')
    path = tmp_path / "resting.xml"
    path.write_text(lowered.replace('<flag contact="disable" energy="enable"/>', ""))
    r = in_process("validate", str(path))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "touches" in r.stderr and "geom 'floor'" in r.stderr and "geom 'cart'" in r.stderr
    path.write_text(lowered)
    assert in_process("validate", str(path)).returncode == 0


@pytest.mark.parametrize("integrator", ["Euler", "implicit", "implicitfast", "RK4"])
def test_every_integrator_validates_designs_runs_and_sweeps_at_the_files_own_timestep(tmp_path, integrator):
    path = tmp_path / f"{integrator}.xml"
    path.write_text(DMC.read_text().replace('integrator="RK4"', f'integrator="{integrator}"'))
    v = validated(path, tmp_path)
    assert v["discrete"]["integrator"] == integrator.lower() and v["discrete"]["dt_s"] == 0.01
    # the transition is the integrator's: within its order of the exact expm(A h) (Euler's O(h^2) per step)
    assert v["discrete"]["max_abs_diff_vs_zoh"] < (1e-7 if integrator == "RK4" else 1e-2)
    r = in_process("run", str(path), "--controller", "pole-placement", "--theta0-deg", "2", "--duration-s", "3",
                "--quiet", "--json", "-")
    assert r.returncode == 0 and not json.loads(r.stdout)["fell"], r.stderr
    r = in_process("sweep", "roa", str(path), "--controller", "lqr", "--resolution-deg", "2", "--duration-s", "3",
                "--quiet", "--json", "-")
    assert r.returncode == 0 and "Traceback" not in r.stderr and json.loads(r.stdout)["roa_deg"], r.stderr


def test_an_include_is_resolved_beside_the_model_and_a_missing_one_is_named(tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "options.xml").write_text('<mujoco><option timestep="0.002"/></mujoco>')
    main = tmp_path / "main.xml"
    main.write_text(DMC.read_text().replace('<option timestep="0.01" integrator="RK4">',
                                            '<include file="parts/options.xml"/><option integrator="RK4">'))
    v = validated(main, tmp_path)  # run_cli works in another folder than the model's
    assert v["discrete"]["dt_s"] == 0.002
    (tmp_path / "parts" / "options.xml").unlink()
    r = in_process("validate", str(main))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert str(main) in r.stderr and "parts/options.xml" in r.stderr


@pytest.mark.parametrize("path, offset", [(GYM, -math.degrees(math.atan2(0.0005, 0.3))),
                                          (DATA / "dm_control_cartpole_two_poles.xml", [0.0, 0.0])])
def test_validate_design_and_run_say_the_integrator_step_and_each_hinges_offset(tmp_path, path, offset):
    m = mujoco.MjModel.from_xml_path(str(path))
    integrator = {mujoco.mjtIntegrator.mjINT_RK4: "rk4", mujoco.mjtIntegrator.mjINT_EULER: "euler"}[m.opt.integrator]
    for args in (("validate",), ("design", "--controller", "lqr"), ("run", "--controller", "lqr", "--duration-s",
                                                                    "0.5", "--quiet")):
        r = in_process(args[0], str(path), *args[1:], "--json", "-")
        assert r.returncode == 0, r.stderr
        out = json.loads(r.stdout)
        assert out["integrator"] == integrator and out["timestep_s"] == m.opt.timestep, args
        assert out["equilibrium_offset_deg"] == pytest.approx(offset, rel=1e-9, abs=1e-12), args
