"""invpend identify: a cart-pendulum's parameters from a closed-loop record (docs/identify.md).

The record is made by the package itself: doc 001's bundled rig with its masses, length and cart friction changed
by 20-30 % (variants: the values written into the MJCF are the truth), run closed loop with seeded sensor noise;
identify starts from the bundled values.
"""

from __future__ import annotations

import csv
import json
import re

import mujoco
import numpy as np
import pytest
from conftest import in_process, run_cli

from invpend_mj.analysis import identify, identify_data, identify_servo, identify_sim
from invpend_mj.errors import InputError
from invpend_mj.inputs import table
from invpend_mj.model import extract, variants
from invpend_mj.model.plant import load_plant

START = "cartpole_hamidi1973"
CHANGE = {"M_kg": 0.8, "m_kg": 1.3, "l_m": 1.2, "b_Nspm": 1.3}
"""The true plant: each parameter of the bundled rig times this."""
RUN = (
    "--controller",
    "pole-placement",
    "--setpoint-m",
    "1.0",
    "--theta0-deg",
    "15",
    "--duration-s",
    "8",
    "--measure",
    "x,theta",
    "--noise",
    "x=0.0001,theta=0.0002",
)


def _truth(folder, seed: int = 3):
    """Write the true plant's MJCF and its closed-loop MCAP record into ``folder``; return (truth, log)."""
    plant = load_plant(START)
    start = extract.find_cartpole(plant.model, plant.source).params.as_dict()
    truth = {n: start[n] * k for n, k in CHANGE.items()}
    xml = folder / "true.xml"
    xml.write_text(variants.variant(START, plant, truth, nozzle="servo", limits="position_rate").xml)
    log = folder / "run.mcap"
    done = in_process("run", str(xml), *RUN, "--seed", str(seed), "--mcap", str(log))
    assert done.returncode == 0, done.stderr
    return truth, log


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    return _truth(tmp_path_factory.mktemp("identify"))


def _csv_copy(log, path, outputs=identify_data.OUTPUTS, rows=slice(None), every: int = 1) -> None:
    """Write the MCAP record as the CSV identify reads: the sensors' ``outputs``, the force applied, in SI; its
    ``rows``, each ``every``-th of them labelled with the record's own step (every > 1: a slower log misread)."""
    rec = identify_data.read(log)
    columns = [rec.outputs[o][rows][::every] for o in outputs]
    force = rec.force[rows][::every]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("t_s", *outputs, "force_N"))
        for row in zip(rec.t[: force.size], *columns, force):
            w.writerow([repr(float(v)) for v in row])


def test_closed_loop_record_gives_the_true_parameters_within_2_percent_and_3_sigma(record, tmp_path):
    truth, log = record
    out, png = tmp_path / "fit.json", tmp_path / "fit.png"
    done = run_cli("identify", str(log), "--model", START, "--json", str(out), "--png", str(png))
    assert done.returncode == 0, done.stderr
    result = json.loads(out.read_text())
    assert set(result) == {"parameters", "correlation", "fit", "validation", "identifiable"}
    for name, true in truth.items():
        p = result["parameters"][name]
        assert p["start"] == pytest.approx(true / CHANGE[name], rel=1e-12)
        assert abs(p["value"] - true) < 0.02 * true, (name, p, true)
        assert abs(p["value"] - true) < 3 * p["std"], (name, p, true)
        assert result["correlation"][name][name] == pytest.approx(1.0)
    # the fit's residual is the sensors' noise (the std given to --noise), not model error
    assert result["fit"]["rms"]["x_m"] == pytest.approx(1e-4, rel=0.05)
    assert result["fit"]["rms"]["theta_rad"] == pytest.approx(2e-4, rel=0.05)
    assert result["identifiable"]["rank"] == 4
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_csv_copy_is_the_same_record(record, tmp_path):
    _, log = record
    copy = tmp_path / "run.csv"
    _csv_copy(log, copy)
    a, b = identify_data.read(log), identify_data.read(copy)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.force, b.force)
    assert a.outputs.keys() == b.outputs.keys()
    assert all(np.array_equal(a.outputs[k], b.outputs[k]) for k in a.outputs)


@pytest.mark.long
def test_a_csv_copy_gives_the_same_answer(record, tmp_path):
    _, log = record
    copy = tmp_path / "run.csv"
    _csv_copy(log, copy)
    answers = []
    for source in (log, copy):
        done = in_process("identify", str(source), "--model", START, "--json", "-")
        assert done.returncode == 0, done.stderr
        answers.append(json.loads(done.stdout)["parameters"])
    assert answers[0] == answers[1]


def _at_rest(path, rows: int = 4001, header: str = "t_s,x_m,theta_rad,force_N", step: float = 1e-3) -> None:
    """Write a CSV of a record at rest with no force: the outputs are seeded sensor noise (0.1 mm, 0.2 mrad)."""
    t = np.arange(rows) * step
    noise = np.random.default_rng(0).normal(size=(2, t.size)) * np.array([[1e-4], [2e-4]])
    np.savetxt(path, np.column_stack([t, noise[0], noise[1], 0 * t]), delimiter=",", fmt="%.17g", header=header,
               comments="", encoding="utf-8")  # fmt: skip


@pytest.mark.parametrize("fit, named, why", [
    (None, "M_kg, m_kg, l_m, b_Nspm", "change the outputs by less than their noise"),
    (" m_kg", "m_kg", "changes the outputs by less than their noise"),  # a name with a space: stripped
])  # fmt: skip
def test_a_zero_input_record_is_refused_naming_the_parameters(tmp_path, fit, named, why):
    """At rest with no force, the outputs are the sensors' noise whatever the masses, length and friction. Both
    halves of the line name the same parameters, in words that read right for one."""
    path, out = tmp_path / "rest.csv", tmp_path / "fit.json"
    _at_rest(path)
    done = in_process("identify", str(path), "--model", START, "--json", str(out), *(("--fit", fit) if fit else ()))
    assert done.returncode == 2
    line = done.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert str(path) in line and f"cannot determine {named} to 10 % ({named} {why}" in line, line
    assert not out.exists()


@pytest.mark.parametrize("std, rms, refused", [
    ((0.09, 0.0), (1.0, 1.5), ""),
    ((0.11, 0.0), (1.0, 1.0), "cannot determine M_kg (std 11 %) to 10 %"),
    ((0.0, 0.0), (1.0, 1.51), "the fit leaves theta_rad an rms 1.51 times the noise"),
])  # fmt: skip
def test_a_fit_is_accepted_only_if_it_determines_each_parameter_and_leaves_the_noise(std, rms, refused):
    """The acceptance after the fit: each std at most 10 % of its parameter's scale, each output's rms at most 1.5
    times its noise (docs/identify.md)."""
    one, two = np.ones(1), np.ones(2)
    result = identify.Result(names=("M_kg", "b_Nspm"), start=2 * two, scale=2 * two, value=2 * two,
                             std=2 * np.array(std), correlation=np.eye(2), outputs=("x_m", "theta_rad"),
                             noise=1e-4 * two, fit_rms=1e-4 * np.array(rms), validation_rms=two,
                             start_validation_rms=two, identifiable={}, curves={"one": one})  # fmt: skip
    if not refused:
        assert identify.accept(result, "r.csv") is result
        return
    with pytest.raises(InputError, match=re.escape(f"r.csv: {refused}")):
        identify.accept(result, "r.csv")


@pytest.mark.long
def test_a_record_the_model_does_not_explain_is_refused_naming_the_output(record, tmp_path):
    """A log of one row per 2 ms read as one per ms: the fit's rms is far above the noise the record shows (9 s)."""
    _, log = record
    path, out = tmp_path / "slow.csv", tmp_path / "fit.json"
    _csv_copy(log, path, rows=slice(0, 3000), every=2)
    done = in_process("identify", str(path), "--model", START, "--json", str(out))
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "the fit leaves" in done.stderr and "times the noise" in done.stderr and not out.exists(), done.stderr


def test_a_simulation_that_diverges_raises_with_mujocos_warnings_silenced(capfd):
    plant = load_plant(START)
    data = [mujoco.MjData(plant.model) for _ in range(2)]
    state = np.zeros((2, mujoco.mj_stateSize(plant.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    ctrl = np.zeros((2, 50, plant.model.nu))
    state[1, 1 + plant.model.nq + plant.dof_x] = 1e11  # a cart speed past MuJoCo's huge value (1e10)
    with pytest.raises(identify_sim.Diverged, match="Nan, Inf or huge value"):
        identify_sim.rollout_checked([plant.model] * 2, data, state, ctrl)
    captured = capfd.readouterr()
    assert "Nan" not in captured.out + captured.err
    assert identify_sim.rollout_checked([plant.model], data, state[:1], ctrl[:1]).shape[:2] == (1, 50)


def _rest_lines(n: int = 200) -> list[str]:
    return ["t_s,x_m,theta_rad,force_N", *(f"{k * 1e-3!r},0,0,0" for k in range(n))]


@pytest.mark.parametrize("lines, expected", [
    (["t_s,x_m,theta_rad,force_N"], "a header and no rows"),
    (["t_s,x_m,theta_rad,force_N", "0,0,0,0", "0.001,0,0"], "row 3 has 3 values; the header has 4 columns"),
    (["t_s,x_m,theta_rad,force_N", "0,abc,0,0"], "row 2, column x_m: 'abc' is not a number"),
    ([*_rest_lines()[:50], "0.049,1e308,0,0", *_rest_lines()[51:]], "x_m holds 1e+308; expected |x_m| <= 1e+06"),
    ([*_rest_lines()[:50], "0.049,0,4,0", *_rest_lines()[51:]], "theta_rad holds 4; expected |theta_rad| <= 3.14159"),
    ([*_rest_lines()[:50], "0.049,0,0,1e13", *_rest_lines()[51:]], "force_N holds 1e+13; expected |force_N| <= 1e+12"),
    ([_rest_lines()[0], *(f"{k},0,0,0" for k in range(200))], f"rows are 1 s apart, {START}'s timestep is 0.001 s"),
])  # fmt: skip
def test_a_bad_csv_value_is_refused_in_one_line(tmp_path, lines, expected):
    path, out = tmp_path / "bad.csv", tmp_path / "fit.json"
    path.write_text("\n".join(lines) + "\n")
    done = in_process("identify", str(path), "--model", START, "--json", str(out))
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert expected in done.stderr and str(path) in done.stderr and not out.exists(), done.stderr


def test_a_record_is_read_by_its_content_a_bom_and_a_folder(tmp_path):
    log = tmp_path / "run.mcap"
    run = ("--controller", "pole-placement", "--duration-s", "0.3", "--measure", "x,theta", "--noise", "theta=0.001")
    assert in_process("run", START, *run, "--mcap", str(log)).returncode == 0
    named_csv = tmp_path / "run.csv"
    named_csv.write_bytes(log.read_bytes())  # an MCAP log under a .csv name: read by its magic bytes
    a, b = identify_data.read(log), identify_data.read(named_csv)
    assert np.array_equal(a.t, b.t) and all(np.array_equal(a.outputs[k], b.outputs[k]) for k in a.outputs)
    bom = tmp_path / "bom.csv"
    _at_rest(bom, rows=300, header="\ufefft_s,x_m,theta_rad,force_N")
    assert bom.read_bytes()[:3] == b"\xef\xbb\xbf" and identify_data.read(bom).t.size == 300
    done = in_process("identify", str(tmp_path), "--model", START)
    assert done.returncode == 2 and "a folder; expected an MCAP log" in done.stderr, done.stderr


def test_a_foreign_csv_is_refused_naming_the_column(tmp_path):
    path, out = tmp_path / "rig.csv", tmp_path / "fit.json"
    path.write_text("t_s,x_m,theta_deg,force_N\n0,0,0,0\n")
    done = in_process("identify", str(path), "--model", START, "--json", str(out))
    assert done.returncode == 2
    assert "'theta_deg'" in done.stderr and str(path) in done.stderr
    assert not out.exists()


def test_fit_names_are_the_cart_pendulums_vary_names_and_the_servos():
    assert table.IDENTIFIED == (*identify.NAMES, identify_servo.NAME)
    assert identify.NAMES == variants.CART and identify_servo.NAME in variants.NOZZLE


AIRCRAFT = "vectored_nozzle_aircraft"


def test_the_free_airframe_is_refused_saying_which_models_are_taken(tmp_path):
    done = in_process("identify", str(tmp_path / "none.mcap"), "--model", f"{AIRCRAFT}_free")
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "a free airframe; identify takes a single pendulum on a cart" in done.stderr and AIRCRAFT in done.stderr


def test_a_log_of_another_structure_is_refused_naming_both(tmp_path):
    """The rig with its track's joint renamed: a log of it does not say where --model's slider is."""
    plant = load_plant(START)
    xml, log = tmp_path / "rail.xml", tmp_path / "run.mcap"
    text = variants.variant(START, plant, {}, nozzle="servo", limits="position_rate").xml
    assert text.count('"slider"') >= 1
    xml.write_text(text.replace('"slider"', '"rail"'))
    assert (
        in_process(
            "run", str(xml), "--controller", "pole-placement", "--duration-s", "0.3", "--mcap", str(log)
        ).returncode
        == 0
    )
    done = in_process("identify", str(log), "--model", START)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "rail.xml (joints rail, hinge)" in done.stderr and f"--model {START}" in done.stderr, done.stderr


@pytest.mark.parametrize("step_N, identified", [("20000", True), ("0", False)])
def test_the_aircrafts_servo_frequency_from_a_nozzle_step_within_1_percent(tmp_path, step_N, identified):
    """Doc 000's servo is 400/(s^2 + 40 s + 400): omega = 20 rad/s; the true aircraft's is 25. A step of the
    lateral force U steps the nozzle's command; with none the nozzle stays put and omega cannot be told."""
    plant = load_plant(AIRCRAFT)
    xml, log, out = tmp_path / "true.xml", tmp_path / "run.mcap", tmp_path / "fit.json"
    xml.write_text(variants.variant(AIRCRAFT, plant, {"servo_omega_radps": 25.0}, nozzle="servo",
                                    limits="position_rate").xml)  # fmt: skip
    run = ("--controller", "pd-aircraft", "--step-N", step_N, "--duration-s", "2", "--mcap", str(log))
    assert in_process("run", str(xml), *run).returncode == 0
    done = in_process("identify", str(log), "--model", AIRCRAFT, "--json", str(out))
    if not identified:
        assert done.returncode == 2 and "cannot determine servo_omega_radps" in done.stderr and not out.exists()
        return
    assert done.returncode == 0, done.stderr
    p = json.loads(out.read_text())["parameters"]["servo_omega_radps"]
    assert p["start"] == pytest.approx(20.0, rel=1e-12)
    assert abs(p["value"] - 25.0) < 0.01 * 25.0 and p["std"] > 0, p  # the record has no noise: no 3 sigma to test


@pytest.mark.long
def test_a_friction_the_model_starts_without_is_found(tmp_path):
    """Doc 002's cart has no friction: b_Nspm starts at 0 (its scale then 0.1 (M + m)), the true cart has 0.5 N s/m."""
    plant = load_plant("cartpole_katupitiya")
    start = extract.find_cartpole(plant.model, plant.source).params.as_dict()
    truth = {"M_kg": start["M_kg"] * 0.8, "m_kg": start["m_kg"] * 1.3, "l_m": start["l_m"] * 1.2, "b_Nspm": 0.5}
    xml, log = tmp_path / "true.xml", tmp_path / "run.mcap"
    xml.write_text(variants.variant("cartpole_katupitiya", plant, truth, nozzle="servo", limits="position_rate").xml)
    assert in_process("run", str(xml), *RUN, "--seed", "5", "--mcap", str(log)).returncode == 0
    done = in_process("identify", str(log), "--model", "cartpole_katupitiya", "--json", "-")
    assert done.returncode == 0, done.stderr
    fitted = json.loads(done.stdout)["parameters"]
    assert fitted["b_Nspm"]["start"] == 0
    for name, true in truth.items():
        assert abs(fitted[name]["value"] - true) < min(0.02 * true, 3 * fitted[name]["std"]), (name, fitted[name])


@pytest.mark.parametrize("option, expected", [
    (("--control-period-s", "0.005"), "held over the 0.005 s control period"),
    (("--measure-delay-s", "0.002"), "delayed by 0.002 s"),
])  # fmt: skip
def test_measurements_held_or_delayed_are_refused(tmp_path, option, expected):
    """Held, the same noise sits on several rows (the std would come out too small); delayed, a row's measurement
    is not the outputs at its time."""
    log = tmp_path / "run.mcap"
    run = ("--controller", "pole-placement", "--duration-s", "0.3", "--measure", "x,theta", "--noise", "theta=0.001")
    assert in_process("run", START, *run, *option, "--mcap", str(log)).returncode == 0
    done = in_process("identify", str(log), "--model", START)
    assert done.returncode == 2 and expected in done.stderr and done.stderr.count("\n") == 1, done.stderr
