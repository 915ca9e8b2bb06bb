"""MCAP logs read back by the mcap package's own reader and ROS 1 decoder; a killed run's log."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time

import control
import imageio_ffmpeg
import numpy as np
import pytest
from conftest import in_process, nonlinear_loop, run_cli
from mcap.reader import make_reader
from mcap.writer import Writer
from mcap_ros1.decoder import DecoderFactory

from invpend_mj.app import scenario
from invpend_mj.design import laws
from invpend_mj.documents.doc002 import PARAMS as DOC002
from invpend_mj.errors import InputError
from invpend_mj.io import mcapread
from invpend_mj.linear import analytic
from invpend_mj.sim.simulate import RunConfig


def test_a_run_log_reads_back_with_the_mcap_reader(tmp_path):
    path = tmp_path / "run.mcap"
    config = RunConfig(duration=2.5, initial={"theta": 0.05}, seed=7)
    sc = scenario.Scenario("vectored_nozzle_aircraft", "pd-aircraft", config=config)
    out = scenario.execute(sc, mcap_path=path)
    n = len(out.result.data)
    assert n == 2501 and [p.name for p in tmp_path.iterdir()] == ["run.mcap"]  # no .part left
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        topics = {c.topic: summary.statistics.channel_message_counts[i] for i, c in summary.channels.items()}
        assert topics == {"/state": n, "/control": n, "/reference": n, "/qpos": n}
        assert summary.statistics.message_start_time == 0 and summary.statistics.message_end_time == 2_500_000_000
        assert len(summary.chunk_indexes) == 3  # one chunk per 1 s flush (1000 + 1000 + 501 rows)
        states = [(m.log_time, d) for _, _, m, d in reader.iter_decoded_messages(topics=["/state"])]
        assert [t for t, _ in states] == [round(k * 1e6) for k in range(n)]  # log_time = sim time, ns
        assert states[1000][1].theta_rad == out.result["theta_rad"][1000]
        assert states[1000][1].t_s == 1.0
        control = next(d for _, _, _, d in reader.iter_decoded_messages(topics=["/control"]))
        assert {"u_cmd_N", "u_applied_N", "nozzle_cmd_rad", "nozzle_setpoint_rad", "nozzle_angle_rad",
                "saturated", "rate_limited"} <= set(control.__slots__)
        qpos = next(d for _, _, _, d in reader.iter_decoded_messages(topics=["/qpos"]))
        assert set(qpos.__slots__) == {"qpos_slider", "qpos_nozzle", "qpos_hinge"}  # every joint, to replay
        meta = {m.name: m.metadata for m in reader.iter_metadata()}["run"]
        assert meta["model"] == "vectored_nozzle_aircraft" and meta["controller"] == "pd-aircraft"
        assert json.loads(meta["seed"]) == 7 and json.loads(meta["initial_state"]) == {"theta": 0.05}
        gains = json.loads(meta["gains"])
        assert gains["K"][1] == out.law.K[1] and "N per" in gains["K_unit"]
        assert set(json.loads(meta["versions"])) >= {"invpend_mj", "mujoco", "control", "numpy"}
        (att,) = list(reader.iter_attachments())
        assert att.name == "vectored_nozzle_aircraft.xml" and b"<mujoco" in att.data
    log = mcapread.read_log(path)
    assert log.complete and np.array_equal(log.topics["/control"]["u_applied_N"], out.result["u_applied_N"])


def test_a_killed_run_keeps_every_flushed_second(tmp_path):
    path = tmp_path / "long.mcap"
    env = dict(os.environ, PYTHONWARNINGS="error")
    proc = subprocess.Popen([sys.executable, "-m", "invpend_mj", "run", "cartpole_katupitiya", "--controller",
                             "pole-placement", "--theta0-deg", "2", "--duration-s", "3000", "--quiet",
                             "--mcap", str(path)], cwd=tempfile.gettempdir(), env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        parts = []  # the run's own FILE.<random>.part
        while time.monotonic() < deadline and (not parts or parts[0].stat().st_size < 1_000_000):
            parts = list(tmp_path.glob("long.mcap.*.part"))
            time.sleep(0.01)
        (part,) = parts
        snapshot = tmp_path / "snapshot.mcap"
        snapshot.write_bytes(part.read_bytes())  # what had been flushed just before the kill
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        proc.kill()
    assert not path.exists()
    with pytest.raises(InputError, match=rf"{part.name} is what a killed run left"):
        mcapread.read_log(path)
    before = mcapread.read_log(snapshot)
    log = mcapread.read_log(part)
    assert not log.complete and log.metadata["run"]["controller"] == "pole-placement"
    n = len(log.topics["/state"]["t_s"])
    assert n >= len(before.topics["/state"]["t_s"]) >= 3000 and n < 2_000_000
    # whole flush blocks only (1 s = 1000 rows), contiguous from t = 0: what is lost is the block in memory
    assert n % 1000 == 0
    assert np.array_equal(log.topics["/state"]["t_s"], np.arange(n) * 1e-3)
    assert len(log.topics["/control"]["u_cmd_N"]) == n
    with open(part, "rb") as f:  # no footer: the standard reader cannot iterate it, which is why it is a .part
        with pytest.raises(Exception):  # noqa: B017 (mcap raises a different error by where the file ends)
            list(make_reader(f).iter_messages())
    # its recovery, as docs/records.md says: render the .part itself, a video of every second it holds
    from invpend_mj.app.cli import main

    video = tmp_path / "v.mp4"
    assert main(["render", str(part), "--mp4", str(video), "--width", "32", "--height", "24", "--fps", "2",
                 "--quiet"]) == 0
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    dec = subprocess.run([ffmpeg, "-hide_banner", "-v", "error", "-stats", "-i", str(video), "-f", "null", "-"],
                         capture_output=True, text=True).stderr
    assert int(re.findall(r"frame=\s*(\d+)", dec)[-1]) == math.ceil((n - 1) * 1e-3 * 2 - 1e-9)  # 2 frames/s


def _interrupted_writer(path, blocks: list[np.ndarray], sig: signal.Signals):
    """Write ``blocks`` to an McapWriter at ``path``, then leave its block on an interruption by ``sig``."""
    from invpend_mj.interrupts import Interrupted
    from invpend_mj.io.mcaplog import McapWriter

    with pytest.raises(Interrupted) as caught:
        with McapWriter(path, columns=("t_s", "x_m"), topics={"/state": ("t_s", "x_m")},
                        metadata={"run": {"model": "m"}}) as writer:
            for block in blocks:
                writer.write(block)
            raise Interrupted(sig)
    return caught.value


def test_an_interrupted_log_is_finished_with_its_time_and_signal(tmp_path):
    path = tmp_path / "i.mcap"
    t = np.arange(7) * 0.25
    exc = _interrupted_writer(path, [np.column_stack([t[:4], -t[:4]]), np.column_stack([t[4:], -t[4:]])],
                              signal.SIGTERM)
    assert exc.log == path and [p.name for p in tmp_path.iterdir()] == ["i.mcap"]
    with open(path, "rb") as f:
        reader = make_reader(f)
        got = [(m.log_time, np.frombuffer(m.data, "<f8").tolist()) for _, _, m in reader.iter_messages()]
        meta = {r.name: dict(r.metadata) for r in reader.iter_metadata()}
        assert reader.get_summary().statistics.message_count == 7
    assert got == [(round(v * 1e9), [v, -v]) for v in t]
    assert meta == {"run": {"model": "m"}, "interrupted": {"signal": "SIGTERM", "interrupted_at_s": "1.5"}}


def test_a_log_interrupted_before_its_first_row_leaves_nothing_and_keeps_the_old_file(tmp_path):
    path = tmp_path / "i.mcap"
    path.write_bytes(b"the user's earlier file")
    exc = _interrupted_writer(path, [], signal.SIGINT)
    assert exc.log is None and [p.name for p in tmp_path.iterdir()] == ["i.mcap"]
    assert path.read_bytes() == b"the user's earlier file"


def test_bad_input_gives_one_line_exit_2_and_no_file(tmp_path, capsys):
    from invpend_mj.app.cli import main

    out = tmp_path / "x.mcap"
    cases = [
        (["--controller", "nope"], "--controller"),
        (["--controller", "lqr", "--theta0-deg", "95"], "--theta0-deg 95: expected |theta0| < 89 deg"),
        (["--controller", "lqr", "--control-period-s", "0.0015"], "whole multiple of the physics timestep 0.001 s"),
        (["--controller", "lqr", "--duration-s", "inf"], "--duration-s: inf: expected a finite number"),
        (["--controller", "lqr", "--noise", "theta=nan"], "--noise"),
        (["--controller", "lqr", "--disturbance", "kick:cart:1:1"], "--disturbance"),
        (["--controller", "lqr", "--disturbance", "impulse:cart:1:20"], "not before the run ends at 10 s"),
        (["--controller", "lqr", "--noise", "theta=0.001", "--seed", "-1"], "--seed -1: expected a finite whole"),
        (["--controller", "lqr", "--step-N", "1"], "--step-N: lqr has no reference input"),
        (["--controller", "root-locus-pd", "--setpoint-m", "1"],
         "--setpoint-m: root-locus-pd has no reference input"),
        # video options are checked before the run: a bad one leaves no log
        (["--controller", "lqr", "--mp4", str(tmp_path / "x.mp4"), "--camera", "nope"], "--camera nope"),
        (["--controller", "lqr", "--mp4", str(tmp_path / "x.mp4"), "--fps", "500"],
         "--fps 500: expected a finite number of 1/s, 1 to 240"),
    ]
    for args, expected in cases:  # in this process (a subprocess each is the same code, 3 s of imports slower)
        code = main(["run", "cartpole_katupitiya", *args, "--mcap", str(out), "--json", str(tmp_path / "s.json")])
        err = capsys.readouterr().err
        assert code == 2, (args, err)
        assert expected in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert list(tmp_path.iterdir()) == []
    r = run_cli("run", "cartpole_katupitiya", "--controller", "lqr", "--mcap", str(tmp_path / "no" / "x.mcap"))
    assert r.returncode == 2 and "does not exist" in r.stderr  # and as a user runs it


def test_run_and_sweep_commands_write_their_json(tmp_path):
    r = run_cli("run", "cartpole_katupitiya", "--controller", "pole-placement-integral", "--setpoint-m", "1.0",
                "--quiet", "--json", str(tmp_path / "s.json"))
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["output"] == "x" and s["steady_state_m"] == pytest.approx(1.0, abs=1e-3)
    assert {"peak_m", "settling_time_s", "rise_time_s", "max_force_N", "fell",
            "linear_max_abs_diff_theta_rad", "linear_max_abs_diff_x_m"} <= set(s)
    r = run_cli("run", "cartpole_katupitiya", "--controller", "pole-placement", "--theta0-deg", "2",
                "--quiet", "--json", str(tmp_path / "g.json"))
    g = json.loads((tmp_path / "g.json").read_text())  # a regulation: figures of theta, not of x
    assert g["output"] == "theta" and g["peak_rad"] == pytest.approx(math.radians(2), rel=1e-12)  # theta0
    # the linear closed loop (doc 002's eqs (2.8)-(2.9), the law's K) from 2 deg, by python-control: its 2 % band's
    # last exit 3.713 s; the run's, on MuJoCo with a 1 ms sample-and-hold at 2 deg, within 1 % (measured 0.17 %)
    lin = analytic.state_space(DOC002)
    law = laws.design_law("cartpole_katupitiya", "pole-placement", {})
    K = np.array([[law.K[law.states.index(n)] for n in lin.states]])
    t = np.linspace(0.0, 10.0, 1_000_001)
    theta = control.initial_response(control.ss(lin.A - lin.B @ K, lin.B, np.eye(4), 0), t,
                                     X0=[0, math.radians(2), 0, 0]).outputs[1]
    k = np.nonzero(np.abs(theta) > 0.02 * np.abs(theta).max())[0][-1]
    assert g["settling_time_s"] == pytest.approx(t[k], rel=0.01) and abs(g["steady_state_rad"]) < 1e-3 * math.radians(2)
    r = run_cli("sweep", "roa", "cartpole_katupitiya", "--controller", "pole-placement", "--resolution-deg", "1",
                "--duration-s", "10", "--quiet", "--json", str(tmp_path / "roa.json"),
                "--png", str(tmp_path / "roa.png"))
    assert r.returncode == 0, r.stderr
    roa = json.loads((tmp_path / "roa.json").read_text())
    # the documents' nonlinear equations (scipy, the law continuous, the force clipped at 100 N) bracket it: brought
    # back from 1 deg under it (|theta| <= 1 deg over the last second), fallen from 2 deg over it
    reach = roa["roa_deg"]["force_limit"]
    for theta0, back in ((reach - 1.0, True), (reach + 2.0, False)):
        t, states = nonlinear_loop(DOC002, law, [0, math.radians(theta0), 0, 0], r=0.0, duration=10.0,
                                   force_limit=100.0, dt=1e-3)
        tail = np.abs(states[1][t >= 9.0])
        assert bool(np.all(np.abs(states[1]) < math.pi / 2) and tail.max() <= math.radians(1)) == back, theta0
    assert (tmp_path / "roa.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _with_model_edited(src, dst, old: str, new: str) -> None:
    """Copy the MCAP log ``src`` to ``dst`` record by record, its attached MJCF edited (a log made by hand, or by a
    build that took what this one refuses)."""
    with open(src, "rb") as f, open(dst, "wb") as g:
        reader, writer = make_reader(f), Writer(g)
        summary = reader.get_summary()
        writer.start(profile=reader.get_header().profile, library="test")
        schemas = {i: writer.register_schema(s.name, s.encoding, s.data) for i, s in summary.schemas.items()}
        channels = {i: writer.register_channel(c.topic, c.message_encoding, schemas[c.schema_id], c.metadata)
                    for i, c in summary.channels.items()}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        for a in reader.iter_attachments():
            text = a.data.decode()
            if a.name.endswith(".xml"):
                assert old in text
                text = text.replace(old, new)
            writer.add_attachment(a.log_time, a.create_time, a.name, a.media_type, text.encode())
        for m in reader.iter_metadata():
            writer.add_metadata(m.name, m.metadata)
        writer.finish()


@pytest.mark.parametrize("old, new, named", [
    ('<flag contact="disable"/>', '<flag contact="disable" gravity="disable"/>', 'gravity="disable": refused'),
    ('<general name="force" joint="slider"', '<pid name="force" joint="slider" kp="1"', "has 2 controls"),
])
def test_render_refuses_a_log_whose_model_the_policy_refuses(old, new, named, tmp_path):
    from invpend_mj.app.cli import main

    log, edited, video = tmp_path / "r.mcap", tmp_path / "edited.mcap", tmp_path / "v.mp4"
    assert main(["run", "cartpole_katupitiya", "--controller", "lqr", "--theta0-deg", "2", "--duration-s", "0.2",
                 "--quiet", "--mcap", str(log)]) == 0
    _with_model_edited(log, edited, old, new)
    r = in_process("render", str(edited), "--mp4", str(video), "--width", "32", "--height", "24", "--quiet")
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and f"{edited}: its attached MJCF" in err[0], r.stderr
    assert named in err[0] and "Traceback" not in r.stderr
    assert not video.exists()
