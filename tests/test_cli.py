"""The command line as a user meets it: output, JSON, and one-line errors with exit status 2."""

import json
import math
import os
import resource
import stat
import subprocess
import sys

import pytest
from conftest import run_cli

from invpend_mj.app.cli import main
from invpend_mj.io.files import temporary_beside, write_json
from invpend_mj.model import bundled


def test_models_lists_every_bundled_model(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == list(bundled.MODELS)


def test_validate_json_has_the_contract_keys(tmp_path):
    out = tmp_path / "v.json"
    proc = run_cli("validate", "cartpole_katupitiya", "--json", str(out), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    r = json.loads(out.read_text())
    for key in ("max_rel_diff_A", "max_rel_diff_B", "params", "A_analytic", "A_mujoco",
                "poles_analytic", "poles_mujoco", "tf_theta_u", "tf_x_u"):
        assert key in r
    assert r["params"]["M_kg"] == 2.0 and r["params"]["l_m"] == 0.5
    assert r["max_rel_diff_A"] < 1e-6
    assert "max relative difference" in proc.stdout
    assert [p.name for p in tmp_path.iterdir()] == ["v.json"]  # no temporary file left


def test_validate_free_flight_shows_the_double_integrator():
    proc = run_cli("validate", "vectored_nozzle_aircraft_free")
    assert proc.returncode == 0, proc.stderr
    assert "double integrator" in proc.stdout and "-1.90836" in proc.stdout


NO_HINGE = '<mujoco><worldbody><body name="c"><joint name="s" type="slide" axis="1 0 0"/><geom size="0.1"/></body></worldbody></mujoco>'
NO_SLIDE = '<mujoco><worldbody><body name="p"><joint name="h" type="hinge" axis="0 1 0"/><geom size="0.1" pos="0 0 1"/></body></worldbody></mujoco>'
TWO_POLES = """<mujoco><worldbody><body name="c"><joint name="track" type="slide" axis="1 0 0"/><geom size="0.1"/>
 <body name="p1"><joint name="left" type="hinge" axis="0 1 0"/><geom size="0.05" pos="0 0 1"/></body>
 <body name="p2"><joint name="right" type="hinge" axis="0 1 0"/><geom size="0.05" pos="0 0 0.5"/></body>
 </body></worldbody></mujoco>"""
TILTED = """<mujoco><worldbody><body name="c"><joint name="s" type="slide" axis="1 0 1"/><geom size="0.1"/>
 <body name="p"><joint name="h" type="hinge" axis="0 1 0"/><geom size="0.05" pos="0 0 1"/></body></body></worldbody></mujoco>"""


@pytest.mark.parametrize("text, message", [
    (None, "no such file"),
    ("<mujoco><worldbody>", "cannot parse MJCF"),
    (NO_HINGE, "no hinge joint found"),
    (NO_SLIDE, "no slide joint found"),
    (TWO_POLES, "the cart carries 2 pendulums side by side (left, right)"),
    (TILTED, "is not horizontal"),
])
def test_bad_models_give_one_line_and_exit_2(text, message, write_xml, tmp_path):
    path = write_xml(text) if text is not None else tmp_path / "missing.xml"
    proc = run_cli("validate", str(path), "--json", str(tmp_path / "out.json"))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out.json").exists()


TWO_CARTS = """<mujoco><worldbody>
 <body name="c1"><joint name="s1" type="slide" axis="1 0 0"/><geom size="0.1"/>
  <body name="p"><joint name="h" type="hinge" axis="0 1 0"/><geom size="0.05" pos="0 0 1"/></body></body>
 <body name="c2" pos="0 1 0"><joint name="s2" type="slide" axis="1 0 0"/><geom size="0.1"/></body>
</worldbody></mujoco>"""


def test_naming_the_joints_resolves_two_candidates(write_xml, capsys):
    # two carts on their own rails, one with the pendulum: the other does not touch it, so naming the
    # slide is the answer (two pendulums on one cart are refused instead: TWO_POLES above)
    path = write_xml(TWO_CARTS)
    assert main(["validate", str(path)]) == 2
    assert "2 candidate slide joints (s1, s2); pass --slider NAME" in capsys.readouterr().err
    assert main(["validate", str(path), "--slider", "s1"]) == 0
    assert main(["validate", str(path), "--slider", "nope"]) == 2


def test_usage_errors_exit_2(capsys):
    assert main(["validate"]) == 2
    assert main(["bogus"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("invpend: error:") for line in err)


@pytest.mark.parametrize("args, expected", [
    (["--map", "1"], "--map 1: expected a finite whole number, 2 to 1001"),
    (["--map", "100000"], "--map 100000"),
    (["--duration-s", "-1"], "--duration-s -1: expected a finite number of s, > 1 and <= 1e+06"),
    (["--resolution-deg", "0"], "--resolution-deg 0: expected a finite number of deg, 1e-06 to 10"),
    (["--limits", "position_limit"], "--limits applies to the nozzle aircraft"),
    (["--limits", "no_limits,no_limits"], "--limits no_limits,no_limits: no_limits is given twice"),
    (["--map", "3", "--map-case", "no_limits"], "--map-case no_limits: not among the swept cases (force_limit)"),
    (["--map-case", "force_limit"], "--map-case: needs --map"),
])
def test_sweep_bad_input_is_one_line_before_any_run(args, expected, capsys, tmp_path):
    out = tmp_path / "roa.json"
    assert main(["sweep", "roa", "cartpole_katupitiya", "--controller", "lqr", "--quiet", "--json", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and not out.exists()


def test_sweep_error_estimate_is_the_regions_distance_from_their_static_bounds(tmp_path, capsys):
    # the ideal nozzle's regions at h -> 0 are where the largest lateral force just holds the pendulum at rest,
    # atan(Z_max / (m g)) (tests/test_reproduce.py); at the model's 1 ms step they sit 0.02-0.04 deg below it,
    # and the estimate of that error must say so, neither less nor more than half again as much
    out = tmp_path / "roa.json"
    assert main(["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--limits",
                 "no_limits,position_limit", "--resolution-deg", "0.001", "--error-estimate", "--quiet",
                 "--json", str(out)]) == 0
    got = json.loads(out.read_text())
    m, g, T = 15180.0, 9.81, 148916.0
    for case, z_max in (("no_limits", T), ("position_limit", T * math.sin(math.radians(20)))):
        bound = math.degrees(math.atan(z_max / (m * g)))
        error, est = bound - got["roa_deg"][case], got["roa_error_est_deg"][case]
        assert 0.01 < error <= est <= 1.5 * error, (case, error, est)
        assert abs(got["roa_converged_deg"][case] - bound) < 0.2 * error
    assert "(h -> 0: 44.99" in capsys.readouterr().out


def test_sweep_exhaustive_gives_the_same_json_as_the_certified_decisions(tmp_path, capsys):
    # every run to the end and every map point run, against runs ending at their certified decisions and a map
    # that follows the boundary: the same answers (docs/certificate.md), the same certificate reported
    args = ["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--limits",
            "position_limit,nozzle_dynamics", "--resolution-deg", "0.5", "--duration-s", "6", "--map", "17", "--quiet"]
    assert main([*args, "--json", str(tmp_path / "fast.json")]) == 0
    assert main([*args, "--exhaustive", "--json", str(tmp_path / "brute.json")]) == 0
    fast, brute = (json.loads((tmp_path / f).read_text()) for f in ("fast.json", "brute.json"))
    assert fast == brute
    cert = fast["certificate"]["position_limit"]
    assert 0 < cert["theta0_deg"] < fast["roa_deg"]["position_limit"] and cert["theta_lost_deg"] > 18.8
    assert len(fast["map"]["certified_boundary_deg"]) > 10 and "certified up to" in capsys.readouterr().out


def test_output_files_get_the_users_umask_not_a_private_mode(tmp_path):
    old = os.umask(0o022)
    try:
        written = tmp_path / "s.json"
        write_json(written, {"a": 1})
        folder = temporary_beside(tmp_path / "report", folder=True)
    finally:
        os.umask(old)
    assert stat.S_IMODE(written.stat().st_mode) == 0o644  # what open() gives under umask 022
    assert stat.S_IMODE(folder.stat().st_mode) == 0o755  # what mkdir gives


@pytest.mark.parametrize("option, message", [("--mcap", "x.mcap: File too large"),
                                             ("--mp4", "x.mp4: ffmpeg killed by SIGXFSZ")])
def test_an_output_the_disk_refuses_is_one_line_exit_1_and_no_file(option, message, tmp_path):
    # a 100 kB file-size limit (RLIMIT_FSIZE) stands in for a full disk: writes past it fail
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))
    out = tmp_path / ("x" + option.replace("--", "."))
    r = subprocess.run([sys.executable, "-m", "invpend_mj", "run", "cartpole_katupitiya", "--controller", "lqr",
                        "--quiet", option, str(out)], capture_output=True, text=True, cwd=tmp_path,
                       preexec_fn=limit, timeout=120)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_negative_poles_parse_without_an_equals_sign_and_unstable_ones_are_flagged(capsys, tmp_path):
    assert main(["design", "cartpole_katupitiya", "--controller", "pole-placement", "--poles", "-1,-1.5,-2,-3"]) == 0
    assert "unstable" not in capsys.readouterr().err
    assert main(["design", "cartpole_katupitiya", "--controller", "pole-placement", "--poles", "1,-1.5,-2,-3"]) == 0
    err = capsys.readouterr().err
    assert "the closed loop is unstable: poles [1.+0.j] in the right half-plane" in err
    # --png of a law without a root locus is refused before anything is written
    out = tmp_path / "d.json"
    assert main(["design", "cartpole_katupitiya", "--controller", "lqr", "--json", str(out),
                 "--png", str(tmp_path / "d.png")]) == 2
    assert list(tmp_path.iterdir()) == []


def test_a_library_warning_is_one_line_on_stderr_even_where_warnings_are_errors(katupitiya, tmp_path):
    # a cart whose motor gives 1 uN brings nothing back (0.000 deg) and has no static bound, so the region's figure
    # asks matplotlib for the axis 0 .. 0, and matplotlib warns (a UserWarning: identical low and high xlims);
    # run_cli sets PYTHONWARNINGS=error, which would make it a traceback: the command's handler prints it instead,
    # one line naming it, and the command goes on (if a change draws that axis without a warning, find another)
    weak = katupitiya(('ctrlrange="-100 100"', 'ctrlrange="-1e-6 1e-6"'))
    png = tmp_path / "roa.png"
    r = run_cli("sweep", "roa", str(weak), "--controller", "lqr", "--png", str(png), "--quiet")
    assert r.returncode == 0 and png.stat().st_size > 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert lines[0].startswith("invpend: warning: Attempting to set identical low and high xlims")
    assert lines[0].endswith("(UserWarning)")
