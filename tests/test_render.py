"""Real frames through EGL, real MP4 files probed with the bundled ffmpeg."""

from __future__ import annotations

import os
import re
import struct
import subprocess
import sys
import tempfile
import textwrap

import imageio_ffmpeg
import numpy as np
import pytest
from conftest import run_cli, segmentation

from invpend_mj.app import scenario
from invpend_mj.io import mcapread, video
from invpend_mj.io.frames import FrameRenderer
from invpend_mj.model.bundled import MODELS
from invpend_mj.model.plant import load_plant
from invpend_mj.sim import record
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig


def pose(r, plant, theta: float) -> None:
    """Pose the renderer's model at the equilibrium with the pendulum at ``theta`` (rad)."""
    qpos = plant.model.qpos0.copy() if plant.key is None else plant.model.key_qpos[plant.key].copy()
    qpos[plant.qpos_thetas[0]] += plant.theta_signs[0] * theta
    r.set_qpos(qpos)


def pendulum_pixels(plant, r, theta):
    """Return the (rows, cols) of the pixels showing the pendulum's geoms at angle theta, x = 0."""
    pose(r, plant, theta)
    seg = segmentation(r)
    pendulum = [g for g in range(plant.model.ngeom) if plant.model.geom_bodyid[g] == plant.pendulum_body]
    return np.nonzero(np.isin(seg, pendulum))


@pytest.mark.parametrize("model", list(MODELS))
def test_frames_are_not_blank_and_the_pole_leans_where_theta_says(model):
    plant = load_plant(model)
    with FrameRenderer(plant, width=160, height=120, camera="side") as r:
        pose(r, plant, 0.0)
        frame = r.render(overlay=("time", "0.00 s"))
        assert frame.shape == (120, 160, 3) and frame.std() > 10  # not one flat colour
        cols = {}
        for theta in (-0.3, 0.3):
            rows, c = pendulum_pixels(plant, r, theta)
            assert len(c) > 20
            top = rows <= np.quantile(rows, 0.25)  # the pole's top (the free airframe turns about its CG)
            cols[theta] = c[top].mean()
        # +x is to the right in the side camera; theta > 0 tilts the pole's top toward +x
        assert cols[0.3] > cols[-0.3] + 5


def test_a_size_beyond_the_offscreen_buffer_is_raised_not_refused():
    plant = load_plant("cartpole_katupitiya")
    assert plant.model.vis.global_.offwidth < 1400
    with FrameRenderer(plant, width=1400, height=800) as r:
        assert r.render().shape == (800, 1400, 3)


def probe(path):
    """Return ffmpeg's stream description, decoded frame count and decode errors of an MP4."""
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    info = subprocess.run([ffmpeg, "-hide_banner", "-i", str(path)], capture_output=True, text=True).stderr
    dec = subprocess.run([ffmpeg, "-hide_banner", "-v", "error", "-stats", "-i", str(path), "-f", "null", "-"],
                         capture_output=True, text=True).stderr
    frames = int(re.findall(r"frame=\s*(\d+)", dec)[-1])
    errors = [line for line in dec.splitlines() if line.strip() and not line.lstrip().startswith("frame=")
              and "frame=" not in line]
    return info, frames, errors


def top_level_boxes(path):
    data, boxes, i = path.read_bytes(), [], 0
    while i + 8 <= len(data):
        size, kind = struct.unpack(">I4s", data[i:i + 8])
        size = struct.unpack(">Q", data[i + 8:i + 16])[0] if size == 1 else size
        boxes.append(kind.decode())
        i += size
    return boxes


def test_run_mp4_plays_everywhere_and_equals_the_render_of_its_log(tmp_path):
    mp4, log, replay = tmp_path / "run.mp4", tmp_path / "run.mcap", tmp_path / "replay.mp4"
    r = run_cli("run", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--step-N", "50932",
                "--duration-s", "2", "--mcap", str(log), "--mp4", str(mp4), "--width", "161", "--height", "120",
                "--fps", "25", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "162 x 120" in r.stderr  # made even, said so, not stretched
    info, frames, errors = probe(mp4)
    assert "h264" in info and "yuv420p" in info and "162x120" in info
    assert frames == 50 and not errors  # 2 s at 25 frames/s
    assert "Duration: 00:00:02.00" in info
    boxes = top_level_boxes(mp4)
    assert boxes.index("moov") < boxes.index("mdat")  # +faststart
    r = run_cli("render", str(log), "--mp4", str(replay), "--width", "162", "--height", "120", "--fps", "25", "--quiet")
    assert r.returncode == 0, r.stderr
    assert replay.read_bytes() == mp4.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.mp4", "run.mcap", "run.mp4"]


def test_frames_from_a_log_equal_frames_from_the_run_pixel_for_pixel(tmp_path):
    sc = scenario.Scenario("vectored_nozzle_aircraft", "pd-aircraft",
                           config=RunConfig(duration=1.0, reference=Reference(80000.0)))
    out = scenario.execute(sc, mcap_path=tmp_path / "a.mcap", with_twin=False)
    log = mcapread.read_log(tmp_path / "a.mcap")
    run_columns = {c: out.result[c] for c in out.result.columns}
    times = video.frame_times(1.0, fps=10, speed=1.0)
    frames = {}
    for name, plant, columns in (("run", out.plant, run_columns),
                                 ("log", mcapread.plant_of_log(log), record.from_log(log))):
        track, _ = video.track_of(columns)
        s = video.sample_track(track, times)
        with FrameRenderer(plant, width=96, height=64) as r:
            frames[name] = []
            for i in range(len(times)):
                r.set_qpos([s[c][i] for c in ("qpos_slider", "qpos_nozzle", "qpos_hinge")])
                limit = "saturated" if s["saturated"][i] else None
                frames[name].append(r.render(limit=limit).copy())
    assert any(out.result["saturated"])  # 80 kN is past the nozzle's 50.9 kN: the red nozzle shows
    for a, b in zip(frames["run"], frames["log"]):
        assert np.array_equal(a, b)


def test_frame_times_sample_simulation_time_exactly():
    t = video.frame_times(10.0, fps=30.0, speed=1.0)
    assert len(t) == 300 and t[1] == pytest.approx(1 / 30) and t[-1] < 10.0
    assert len(video.frame_times(10.0, fps=30.0, speed=2.0)) == 150


def test_a_missing_gl_backend_is_one_line_and_exit_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "invpend_mj", "run", "cartpole_katupitiya", "--controller",
                        "lqr", "--mp4", str(tmp_path / "x.mp4"), "--quiet"], capture_output=True, text=True,
                       env=dict(os.environ, MUJOCO_GL="glfw", DISPLAY=""), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "MUJOCO_GL=glfw" in r.stderr
    assert "MUJOCO_GL=egl" in r.stderr and not (tmp_path / "x.mp4").exists()


def test_an_unloadable_gl_library_still_simulates_and_refuses_only_videos(tmp_path):
    # EGL's library made unfindable (for the package's check; MuJoCo imports with the real one): non-rendering
    # commands work, and rendering is one line naming the backend, exit 2
    script = textwrap.dedent(f"""
        import sys
        from invpend_mj.io import gl_backend
        gl_backend.LIBRARIES["egl"] = "invpend-no-such-library"
        from invpend_mj.app.cli import main
        ok = main(["validate", "cartpole_katupitiya"])
        refused = main(["run", "cartpole_katupitiya", "--controller", "lqr", "--quiet",
                        "--mp4", {str(tmp_path / "x.mp4")!r}])
        sys.exit(10 * ok + refused)
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
                       env=dict(os.environ, MUJOCO_GL="egl"))
    assert r.returncode == 2, r.stderr  # validate 0, run --mp4 2
    assert r.stderr.count("\n") == 1 and "MUJOCO_GL=egl: cannot load its library" in r.stderr
    assert "libinvpend-no-such-library not found" in r.stderr and not (tmp_path / "x.mp4").exists()


def _without_gl_choice() -> dict[str, str]:
    """The environment of a user who chose no backend (no MUJOCO_GL, no PYOPENGL_PLATFORM, no display)."""
    return {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}


def test_importing_the_package_chooses_no_gl_backend():
    script = "import os, invpend_mj, invpend_mj.app.cli, invpend_mj.io.frames, invpend_mj.io.video; " \
             "assert 'MUJOCO_GL' not in os.environ and 'PYOPENGL_PLATFORM' not in os.environ, os.environ"
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=_without_gl_choice(),
                       cwd=tempfile.gettempdir())  # the installed package, as a user's shell imports it
    assert r.returncode == 0, r.stderr


def test_a_renderer_made_after_mujoco_was_imported_renders_on_egl():
    # MuJoCo reads MUJOCO_GL when it is imported: unset, its GLContext is glfw's, which cannot work without a
    # display; the renderer must still make an EGL context when it is made, set no MUJOCO_GL, and draw what a
    # user's MUJOCO_GL=egl draws
    script = textwrap.dedent("""
        import hashlib, os
        import mujoco
        print(mujoco.GLContext.__module__)
        from invpend_mj.io.frames import FrameRenderer
        from invpend_mj.model.plant import load_plant
        plant = load_plant("cartpole_katupitiya")
        with FrameRenderer(plant, width=64, height=48) as r:
            r.set_qpos(plant.upright_qpos)
            frame = r.render()
        print(frame.std() > 10, "MUJOCO_GL" in os.environ, hashlib.sha256(frame.tobytes()).hexdigest())
    """)
    runs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=tempfile.gettempdir())
            for env in (_without_gl_choice(), dict(_without_gl_choice(), MUJOCO_GL="egl"))]
    assert [r.returncode for r in runs] == [0, 0], [r.stderr for r in runs]
    (glfw, unset), (egl, chosen) = (r.stdout.splitlines() for r in runs)
    assert glfw == "mujoco.glfw" and egl == "mujoco.egl"  # what MuJoCo chose at its import
    assert unset.startswith("True False ") and chosen.startswith("True True ")  # drawn; no MUJOCO_GL set by us
    assert unset.split()[-1] == chosen.split()[-1]  # the same pixels as the user's own choice of egl


def test_the_high_profile_keeps_mujocos_effects_and_looks_different():
    plant = load_plant("cartpole_katupitiya")
    frames = {}
    for quality in ("fast", "high"):
        with FrameRenderer(plant, width=128, height=96, quality=quality) as r:
            pose(r, plant, 0.2)
            frames[quality] = r.render().astype(int)
            assert r.model.vis.quality.offsamples == (0 if quality == "fast" else plant.model.vis.quality.offsamples)
    assert np.abs(frames["fast"] - frames["high"]).mean() > 0.5  # shadows and multisampling change pixels


def test_a_free_flight_video_replays_every_joint(tmp_path):
    # the free airframe climbs or sinks (z) and pitches: a replay that set only x and theta would miss z
    sc = scenario.Scenario("vectored_nozzle_aircraft_free", "pd-aircraft",
                           config=RunConfig(duration=2.0, initial={"theta": 0.1}))
    out = scenario.execute(sc, mcap_path=tmp_path / "f.mcap", with_twin=False)
    z = out.result["qpos_z"]
    assert abs(z[-1] - z[0]) > 1e-3
    log = mcapread.read_log(tmp_path / "f.mcap")
    plant = mcapread.plant_of_log(log)
    with FrameRenderer(plant, width=64, height=48) as r:
        r.set_qpos([log.topics["/qpos"][c][-1] for c in ("qpos_x", "qpos_z", "qpos_pitch", "qpos_nozzle")])
        body = plant.model.body("airframe").id  # slide joint z: its qpos is the offset from the body's place
        assert r.data.xpos[body][2] == pytest.approx(plant.model.body_pos[body][2] + z[-1], abs=1e-12)


def test_a_frame_renderer_closes_twice_and_gives_fresh_frames():
    plant = load_plant("cartpole_katupitiya")
    r = FrameRenderer(plant, width=64, height=48)
    pose(r, plant, 0.0)
    first = r.render()
    first[:] = 0  # a frame is the caller's: drawing the next one does not touch it, nor it the next
    pose(r, plant, 0.3)
    second = r.render()
    assert second is not first and second.std() > 10 and not first.any()
    r.close()
    r.close()  # a second close does nothing
    with FrameRenderer(plant, width=64, height=48) as again:  # the context is free again for a new one
        assert again.render().shape == (48, 64, 3)


def _frame(path, t):
    """Return the RGB frame an MP4 shows at t s, decoded from the file."""
    import imageio.v3 as iio

    return iio.imread(video.poster_png(path, t))


def _columns(frame, mask):
    """Return the mean column of the pixels where ``mask(r, g, b)`` holds, and how many there are."""
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    cols = np.nonzero(mask(r, g, b))[1]
    return (float(cols.mean()) if len(cols) else float("nan")), len(cols)


CART_BLUE = lambda r, g, b: (b > 140) & (b > r + 60) & (b > g + 30)  # noqa: E731  the carts' rgba 0.2 0.45 0.8
POST_GREEN = lambda r, g, b: (g > 140) & (g > r + 60) & (g > b + 60)  # noqa: E731
PUSH_MAGENTA = lambda r, g, b: (r > 90) & (b > 80) & (g < 0.5 * r) & (g < 0.5 * b)  # noqa: E731


def test_a_move_to_a_set_point_is_filmed_from_a_fixed_camera_with_the_set_point_marked(tmp_path):
    mp4 = tmp_path / "move.mp4"
    r = run_cli("run", "cartpole_katupitiya", "--controller", "pole-placement-integral", "--setpoint-m", "1",
                "--theta0-deg", "2", "--duration-s", "5", "--mp4", str(mp4), "--width", "320", "--height", "240",
                "--quiet")
    assert r.returncode == 0, r.stderr
    start, end = _frame(mp4, 0.0), _frame(mp4, 4.9)
    (c0, n0), (c1, n1) = _columns(start, CART_BLUE), _columns(end, CART_BLUE)
    assert n0 > 50 and n1 > 50
    # a following camera keeps the cart where it is; the fixed one sees it travel 1 m to the right, in view
    assert 0 < c0 < c1 < 320 and c1 - c0 > 0.25 * 320
    post, n = _columns(end, POST_GREEN)
    assert n > 20 and abs(post - c1) < 0.1 * 320  # the cart has arrived at its set point's post
    assert 0.25 * 320 < post - c0  # and the post stood there from the start
    assert _columns(start, POST_GREEN)[1] > 20


def test_a_push_is_drawn_while_it_acts_and_a_while_after(tmp_path):
    mp4 = tmp_path / "push.mp4"
    r = run_cli("run", "cartpole_hamidi1973", "--controller", "three-state", "--disturbance",
                "impulse:pendulum:0.01:0.5", "--duration-s", "1.5", "--mp4", str(mp4), "--quiet")
    assert r.returncode == 0, r.stderr
    before, during, after = (_columns(_frame(mp4, t), PUSH_MAGENTA)[1] for t in (0.3, 0.6, 1.3))
    assert before == 0 and after == 0 and during > 30
    assert video.PUSH_SHOWN_S < 1.3 - 0.5


def test_the_overlay_says_x_the_limit_with_plus_minus_and_a_push_in_words():
    plant = load_plant("cartpole_katupitiya")
    s = {"t_s": np.array([1.5]), "theta_rad": np.array([0.01]), "x_m": np.array([0.25]),
         "u_applied_N": np.array([-3.0]), "saturated": np.array([False]), "rate_limited": np.array([False])}
    labels, values = video.overlay_text(plant, s, 0, ("m", np.array([1.0])), "+0.01 N s on the bob")
    assert labels.splitlines() == ["time", "θ", "cart x", "force", "set point", "push"]
    assert values.splitlines() == ["  1.50 s", "  +0.57°", " +0.250 m", "   -3.00 N (limit ±100 N)", "+1 m",
                                   "+0.01 N s on the bob"]
