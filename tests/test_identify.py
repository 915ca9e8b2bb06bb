"""invpend identify: a cart-pendulum's parameters from a closed-loop record (docs/identify.md).

The record is made by the package itself: doc 001's bundled rig with its masses, length and cart friction changed
by 20-30 % (variants: the values written into the MJCF are the truth), run closed loop with seeded sensor noise;
identify starts from the bundled values.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from conftest import in_process, run_cli

from invpend_mj.analysis import identify, identify_data, identify_servo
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


def _csv_copy(log, path) -> None:
    """Write the MCAP record as the CSV identify reads: the sensors' x and theta, the force applied, in SI."""
    rec = identify_data.read(log)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(identify_data.CSV_COLUMNS)
        for row in zip(rec.t, rec.outputs["x_m"], rec.outputs["theta_rad"], rec.force):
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


def test_a_zero_input_record_is_refused_naming_the_parameters(tmp_path):
    """At rest with no force, the outputs are the sensors' noise whatever the masses, length and friction."""
    t = np.arange(4001) * 1e-3
    noise = np.random.default_rng(0).normal(size=(2, t.size)) * np.array([[1e-4], [2e-4]])
    path, out = tmp_path / "rest.csv", tmp_path / "fit.json"
    np.savetxt(
        path,
        np.column_stack([t, noise[0], noise[1], 0 * t]),
        delimiter=",",
        fmt="%.17g",
        header="t_s,x_m,theta_rad,force_N",
        comments="",
    )
    done = in_process("identify", str(path), "--model", START, "--json", str(out))
    assert done.returncode == 2
    line = done.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert str(path) in line and "cannot determine" in line
    for name in identify.NAMES:
        assert name in line
    assert not out.exists()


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
