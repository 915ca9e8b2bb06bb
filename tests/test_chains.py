"""A cart that carries a chain of links (dm_control's two_poles and three_poles, Gymnasium's InvertedDoublePendulum-v5,
tests/data/), and carts with several pendulums: found whole, each link's parameters and the chain's Lagrangian model
against an independent linearisation, designed, run, swept, drawn; a single pendulum as a chain of one link; and the
refusals a chain shares with a pendulum."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import mujoco
import numpy as np
import pytest
from conftest import in_process, segmentation
from test_ecosystem import DATA, DMC, independent_poles, poles, validated

from invpend_mj.io import mcapread
from invpend_mj.model.extract import find_cartpole
from invpend_mj.sim import record

SIDE_BY_SIDE = """<mujoco><worldbody>
  <body name="cart"><joint name="slider" type="slide" axis="1 0 0"/><geom type="box" size=".1 .1 .1" mass="1"/>
    <body name="pole"><joint name="hinge" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 .5" size=".02"/></body>
    <body name="pole2" pos="0 .3 0"><joint name="hinge2" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 .5" size=".02"/></body>
  </body></worldbody><actuator><motor joint="slider" ctrlrange="-10 10"/></actuator></mujoco>"""


@pytest.mark.parametrize("text, args, expected", [
    ((DATA / "dm_control_cartpole_two_poles.xml").read_text(), ("run", "--controller", "three-state"),
     "--controller three-state: a law for a single pendulum; a chain of 2 links takes lqr, pole-placement, "
     "pole-placement-integral"),
    ((DATA / "dm_control_cartpole_two_poles.xml").read_text(), ("design", "--controller", "lqr", "--slider", "slider"),
     "a chain of 2 hinges (hinge_1, hinge_2); a chain is modelled whole (invpend_mj.model.chain): leave out --slider"),
    ((DATA / "dm_control_cartpole_two_poles.xml").read_text(), ("validate", "--hinge", "hinge_1"),
     "joint 'hinge_2' inside the pendulum"),
    (SIDE_BY_SIDE, ("validate",), "2 pendulums side by side (hinge, hinge2)"),
    (SIDE_BY_SIDE, ("validate", "--hinge", "hinge"), "joint 'hinge2' moves a load on the cart beside the pendulum"),
], ids=["chain-single-pendulum-law", "chain-slider-named", "chain-one-hinge-chosen", "side-by-side",
        "side-by-side-one-chosen"])
def test_a_cart_with_several_pendulums_is_refused_not_half_modelled(tmp_path, text, args, expected):
    path = tmp_path / "several.xml"
    path.write_text(text)
    r = in_process(args[0], str(path), *args[1:])
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and expected in r.stderr, r.stderr
    assert "pass --hinge" not in r.stderr


@pytest.mark.parametrize("name, links", [("dm_control_cartpole_two_poles", 2), ("dm_control_cartpole_three_poles", 3),
                                         ("gymnasium_inverted_double_pendulum", 2)])
def test_a_chain_of_links_validates_its_lagrangian_model_against_mujoco(tmp_path, name, links):
    path = DATA / f"{name}.xml"
    v = validated(path, tmp_path, says="a chain of")
    assert len(v["params"]["links"]) == links and len(v["states"]) == 2 * (links + 1)
    assert v["max_rel_diff_A"] <= 1e-6 and v["max_rel_diff_B"] <= 1e-6 and v["controllable"]
    np.testing.assert_allclose(poles(v["poles_analytic"]), independent_poles(path), rtol=1e-6, atol=1e-6)
    m = mujoco.MjModel.from_xml_path(str(path))
    # Gymnasium's gravity leans 1e-5 m/s^2 along the rail: the whole machine's weight component, held by the cart
    assert v["gravity_along_rail_mps2"] == pytest.approx(m.opt.gravity[0], abs=1e-15)
    assert v["holding_force_N"] == pytest.approx(-m.body_subtreemass[m.body("cart").id] * m.opt.gravity[0], rel=1e-12,
                                                 abs=1e-15)


def independent_ab(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Return (A, B) of the model in MuJoCo's own (qpos, qvel) about qpos0 by centred differences written here,
    B per newton on the slide (the chains' hinges turn about +y: theta_k is qpos, the slide is x)."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    n = m.nv

    def qacc(q, v, f):
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, v, f
        mujoco.mj_forward(m, d)
        return d.qacc.copy()

    A, B, eps, zero = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 1)), 1e-6, np.zeros(n)
    A[:n, n:] = np.eye(n)
    for i in range(n):
        e = np.eye(n)[i] * eps
        A[n:, i] = (qacc(m.qpos0 + e, zero, zero) - qacc(m.qpos0 - e, zero, zero)) / (2 * eps)
        A[n:, n + i] = (qacc(m.qpos0, e, zero) - qacc(m.qpos0, -e, zero)) / (2 * eps)
    slide = np.eye(n)[m.joint("slider").dofadr[0]]
    B[n:, 0] = (qacc(m.qpos0, zero, slide) - qacc(m.qpos0, zero, -slide)) / 2
    return A, B


CHAINS = ["dm_control_cartpole_two_poles", "dm_control_cartpole_three_poles", "gymnasium_inverted_double_pendulum"]


@pytest.mark.parametrize("name", CHAINS)
def test_a_chain_designs_by_lqr_runs_from_2_deg_and_logs_every_link(tmp_path, name):
    path = DATA / f"{name}.xml"
    r = in_process("design", str(path), "--controller", "lqr", "--json", str(tmp_path / "d.json"))
    assert r.returncode == 0, r.stderr
    d = json.loads((tmp_path / "d.json").read_text())
    n = len(d["states"]) // 2 - 1
    assert d["states"][: n + 1] == ["x", *(f"theta{k + 1}" for k in range(n))]
    # the same weights on an independent linearisation give the same gains (python-control's LQR)
    A, B = independent_ab(path)
    q = np.diag([d["gains"]["q"][s] for s in d["states"]])
    K = control.lqr(A, B, q, np.array([[d["gains"]["r"]]]))[0][0]
    np.testing.assert_allclose(d["K"], K, rtol=1e-5)
    assert max(complex(*p).real if isinstance(p, list) else p for p in d["poles_mujoco"]) < 0
    log = tmp_path / "run.mcap"
    r = in_process("run", str(path), "--controller", "lqr", "--theta0-deg", "2", "--duration-s", "5", "--quiet",
                "--mcap", str(log), "--json", "-")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert not summary["fell"] and summary["stop"] == "finished"
    state = mcapread.read_log(log).topics["/state"]
    qpos = mcapread.read_log(log).topics["/qpos"]
    m = mujoco.MjModel.from_xml_path(str(path))
    hinges = [m.joint(j).name for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == n
    for k, hinge in enumerate(hinges):  # each link's angle is its hinge's qpos (upright at 0, +y axis)
        np.testing.assert_array_equal(state[f"theta{k + 1}_rad"], qpos[f"qpos_{hinge}"])
    assert state["theta1_rad"][0] == pytest.approx(math.radians(2), rel=1e-12)
    assert np.abs(state["theta1_rad"][-1]) < math.radians(0.5)


def longer_chain(tmp_path: Path, links: int) -> Path:
    """dm_control's three_poles cart with ``links`` poles of half its poles' length (0.5 m, 0.1 kg), each pole's
    body nested in the one below as the suite builds them: controllable (PBH singular value 0.16 for four, 0.12
    for five links, unscaled) with a controllability matrix of condition number 4e10 and 7e13."""
    text = (DATA / "dm_control_cartpole_three_poles.xml").read_text()
    text = text.replace('fromto="0 0 0 0 0 1"', 'fromto="0 0 0 0 0 0.5"').replace('pos="0 0 1"', 'pos="0 0 0.5"')
    inner = "".join(f'<body name="pole_{k}" childclass="pole" pos="0 0 0.5"><joint name="hinge_{k}"/>'
                    f'<geom name="pole_{k}"/>' for k in range(4, links + 1)) + "</body>" * (links - 3)
    path = tmp_path / f"chain{links}.xml"
    path.write_text(text.replace('<geom name="pole_3"/>', '<geom name="pole_3"/>' + inner))
    return path


@pytest.mark.parametrize("links", [4, 5])
def test_a_chain_of_four_or_five_links_is_controllable_and_designed(tmp_path, links):
    # the rank of the controllability matrix with a 1e-10 relative cutoff refused these (its condition number
    # grows with the links); the PBH test on the balanced model accepts them, and python-control's LQR on an
    # independent linearisation stabilises them
    path = longer_chain(tmp_path, links)
    A, B = independent_ab(path)
    assert A.shape == (2 * links + 2, 2 * links + 2)
    pbh = min(np.linalg.svd(np.hstack([A - lam * np.eye(len(A)), B]), compute_uv=False)[-1]
              for lam in np.linalg.eigvals(A))
    assert pbh > 0.1  # far from uncontrollable, unscaled
    r = in_process("design", str(path), "--controller", "lqr", "--json", "-")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    q = np.diag([d["gains"]["q"][s] for s in d["states"]])
    K = control.lqr(A, B, q, np.array([[d["gains"]["r"]]]))[0]
    np.testing.assert_allclose(d["K"], K[0], rtol=1e-5)
    closed = control.ss(A - B @ np.array(d["K"])[None, :], B, np.eye(len(A)), 0)
    assert np.all(closed.poles().real < 0)
    assert in_process("validate", str(path)).stdout.count("controllable from the cart's force: yes") == 1


def test_pole_placement_places_a_chains_poles_and_the_documents_poles_are_refused_for_it(tmp_path):
    path = DATA / "dm_control_cartpole_two_poles.xml"
    wanted = [-2, -3, -4, -5, -6, -7]
    r = in_process("design", str(path), "--controller", "pole-placement", "--poles", ",".join(map(str, wanted)),
                "--json", "-")
    assert r.returncode == 0, r.stderr
    K = np.array(json.loads(r.stdout)["K"])
    A, B = independent_ab(path)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - B @ K[None, :]).real), sorted(wanted), rtol=1e-5)
    r = in_process("design", str(path), "--controller", "pole-placement")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "give its 6 closed-loop poles" in r.stderr


def test_a_chains_noise_names_its_links_and_a_pendulums_name_is_refused(tmp_path):
    path = DATA / "dm_control_cartpole_two_poles.xml"
    ok = in_process("run", str(path), "--controller", "lqr", "--duration-s", "1", "--noise", "theta2=1e-4", "--quiet")
    assert ok.returncode == 0, ok.stderr
    out = tmp_path / "x.mcap"
    bad = in_process("run", str(path), "--controller", "lqr", "--noise", "theta=1e-4", "--mcap", str(out), "--quiet")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "unknown state 'theta' (states: x, theta1, theta2, x_dot, theta1_dot, theta2_dot)" in bad.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_double_pendulums_region_of_attraction_maps_both_link_angles(tmp_path):
    path = DATA / "gymnasium_inverted_double_pendulum.xml"
    r = in_process("sweep", "roa", str(path), "--controller", "lqr", "--resolution-deg", "0.5", "--duration-s", "5",
                "--map", "5", "--quiet", "--json", "-", "--png", str(tmp_path / "roa.png"))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    reach = s["roa_deg"]["force_limit"]
    assert 0 < reach < 89 and s["map"]["axes"] == ["theta1_0_deg", "theta2_0_deg"]
    ok = np.array(s["map"]["brought_back"])
    assert ok.shape == (5, 5) and ok[2, 2] == 1 and (tmp_path / "roa.png").stat().st_size > 10_000
    # the map is odd-symmetric and its centre row is the sweep along theta1: brought back inside the reach
    assert np.array_equal(ok, ok[::-1, ::-1])
    th1 = np.array(s["map"]["theta1_0_deg"])
    assert all(ok[2, i] == (abs(t) <= reach) for i, t in enumerate(th1) if abs(abs(t) - reach) > 0.5)


def test_a_video_of_a_double_pendulum_draws_both_links(tmp_path):
    import subprocess

    import imageio_ffmpeg

    from invpend_mj.io.frames import FrameRenderer

    log, video = tmp_path / "dp.mcap", tmp_path / "dp.mp4"
    r = in_process("run", str(DATA / "gymnasium_inverted_double_pendulum.xml"), "--controller", "lqr", "--theta0-deg",
                "8", "--duration-s", "1", "--quiet", "--mcap", str(log), "--mp4", str(video), "--fps", "10")
    assert r.returncode == 0, r.stderr
    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(video), "-f", "rawvideo",
                          "-pix_fmt", "rgb24", "-"], capture_output=True, check=True).stdout
    first = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 480, 640, 3)[0].astype(int)
    # where MuJoCo's segmentation of the recorded first pose puts each link, the video shows the pole's cyan
    plant, columns = mcapread.recorded(log)
    renderer = FrameRenderer(plant, width=640, height=480)
    try:
        qpos = [columns[c][0] for c in record.qpos_columns(plant.model)]
        renderer.set_qpos(np.array(qpos))
        seg = segmentation(renderer)
    finally:
        renderer.close()
    m, rows = plant.model, []
    cyan = (first[..., 1] - first[..., 0] > 60) & (first[..., 2] - first[..., 0] > 60)
    for hinge in ("hinge", "hinge2"):
        body = m.jnt_bodyid[m.joint(hinge).id]
        mask = np.isin(seg, [g for g in range(m.ngeom) if m.geom_bodyid[g] == body])
        assert mask.sum() > 300 and cyan[mask].mean() > 0.6, hinge  # shading and H.264's chroma blur the rest
        rows.append(np.nonzero(mask)[0].mean())
    assert rows[1] < rows[0] and cyan[~np.isin(seg, list(range(m.ngeom)))].mean() < 0.01  # link 2 above link 1


def test_a_single_pendulums_chain_model_is_the_documents_model():
    from invpend_mj.linear import analytic, lagrangian
    from invpend_mj.model import extract

    m = mujoco.MjModel.from_xml_path(str(DMC))
    one = lagrangian.state_space(extract.find_chain(m, str(DMC)))
    single = analytic.state_space(find_cartpole(m, str(DMC)).params)
    np.testing.assert_allclose(one.A, single.A, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(one.B, single.B, rtol=1e-12, atol=1e-12)


def test_a_batch_of_a_chain_equals_its_single_runs_bit_for_bit():
    from invpend_mj.design import laws
    from invpend_mj.model.plant import load_plant
    from invpend_mj.sim import batch, simulate
    from invpend_mj.sim.simulate import RunConfig

    path = str(DATA / "dm_control_cartpole_three_poles.xml")
    plant, law = load_plant(path), laws.design_law(path, "lqr", {})
    X0 = np.zeros((3, 8))
    X0[0, 1], X0[1, 2], X0[2, 3], X0[2, 7] = 0.05, -0.04, 0.005, 0.02  # theta1; theta2; theta3 and its rate
    X0[1, 1] = 1.2  # far enough to fall
    got = batch.run_batch(plant, law, X0, duration=2.0)
    for i, x0 in enumerate(X0):
        r = simulate.run(plant, law, RunConfig(duration=2.0, initial=dict(zip(plant.state_names, x0))))
        assert got.stop[i] == r.stop
        if r.stop == "finished":
            last = [r[record.state_column(s)][-1] for s in plant.state_names]
            assert np.array_equal(got.final[i], last)
    assert list(got.stop) == ["finished", "fell", "finished"]  # both ends of the stop rules are exercised


@pytest.mark.parametrize("name", ["dm_control_cartpole.xml", "dm_control_cartpole_two_poles.xml"])
def test_zero_gravity_is_refused_for_a_chain_as_for_a_pendulum_naming_it(tmp_path, name):
    # nothing stands a pendulum up without gravity: up = -g / |g| has no direction (a chain's was 0/0, nan)
    text = (DATA / name).read_text()
    path = tmp_path / name
    path.write_text(text.replace("<option ", '<option gravity="0 0 0" ', 1))
    assert np.all(mujoco.MjModel.from_xml_path(str(path)).opt.gravity == 0)
    for command in ("validate", "design"):
        r = in_process(command, str(path), *(("--controller", "lqr") if command == "design" else ()))
        err = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(err) == 1 and "Traceback" not in r.stderr, r.stderr
        assert str(path) in err[0] and "gravity is zero" in err[0], r.stderr
