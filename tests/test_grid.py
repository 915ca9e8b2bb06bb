"""``invpend sweep grid`` (invpend_mj.analysis.grid, invpend_mj.model.variants): each point's summary equals ``invpend run``'s
for the same settings, model edits give the parameters they name (checked on MuJoCo's compiled model and the
extracted parameters against the formulas), the Parquet table opens in pandas with its definition, an
interrupted sweep resumes to the same bytes, and bad input is one line."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import in_process

from invpend_mj.model import extract, variants
from invpend_mj.model.plant import load_plant
from invpend_mj.sim.batch import SUMMARY

AIRCRAFT = ["vectored_nozzle_aircraft", "--controller", "pd-aircraft"]


def run_summary(*args: str, tmp_path) -> dict:
    out = tmp_path / "run.json"
    r = in_process("run", *args, "--json", str(out), "--quiet")
    assert r.returncode in (0, 1), r.stderr
    return json.loads(out.read_text())


def table(path) -> pd.DataFrame:
    return pd.read_parquet(path)


def same(a, b) -> bool:
    """Equal, a JSON null taken as the nan it stands for (a settling time of a run that fell)."""
    nan = lambda v: v is None or (isinstance(v, float) and math.isnan(v))
    return a == b or (nan(a) and nan(b))


def test_each_point_is_the_run_that_invpend_run_reports(tmp_path):
    out = tmp_path / "g.parquet"
    r = in_process(
        "sweep",
        "grid",
        *AIRCRAFT,
        "--duration-s",
        "6",
        "--vary",
        "theta0_deg=3,15",
        "--vary",
        "omega_z=1.5,3",
        "--out",
        str(out),
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    rows = table(out)
    assert list(rows["theta0_deg"]) == [3, 3, 15, 15] and list(rows["omega_z"]) == [1.5, 3, 1.5, 3]
    assert set(rows["stop"]) == {"finished", "fell"}  # both kinds of run compared
    for _, row in rows.iterrows():
        ran = run_summary(
            *AIRCRAFT,
            "--duration-s",
            "6",
            "--theta0-deg",
            f"{row.theta0_deg!r}",
            "--omega-z",
            f"{row.omega_z!r}",
            tmp_path=tmp_path,
        )
        for key in SUMMARY:
            assert same(row[key], ran[key]), (key, row[key], ran[key])


def test_noise_seeds_are_the_runs_of_those_seeds(tmp_path):
    out = tmp_path / "n.parquet"
    model = ["cartpole_katupitiya", "--controller", "lqr", "--duration-s", "3", "--theta0-deg", "4"]
    r = in_process(
        "sweep", "grid", *model, "--noise", "theta=0.003,x=0.001", "--vary", "seed=0,7", "--out", str(out), "--quiet"
    )
    assert r.returncode == 0, r.stderr
    rows = table(out)
    assert rows["settling_time_s"][0] != rows["settling_time_s"][1]  # the seeds draw different noise
    for _, row in rows.iterrows():
        ran = run_summary(*model, "--noise", "theta=0.003,x=0.001", "--seed", str(row.seed), tmp_path=tmp_path)
        assert all(same(row[key], ran[key]) for key in SUMMARY)


def test_a_law_fed_by_an_observer_is_the_run_that_invpend_run_reports(tmp_path):
    """Encoders with counts and noise, a Kalman filter per design (the varied pole sets each get theirs), seeds:
    each point's summary is ``invpend run``'s with the same options, bit for bit; the estimator is in the metadata."""
    out = tmp_path / "o.parquet"
    model = ["cartpole_katupitiya", "--controller", "pole-placement", "--duration-s", "3", "--theta0-deg", "4"]
    sensing = [
        "--measure",
        "x,theta",
        "--observer",
        "kalman",
        "--counts",
        "x=10000,theta=4096",
        "--noise",
        "theta=0.001",
    ]
    poles = ["-2,-3,-4,-5", "-3,-4,-5,-6"]
    r = in_process(
        "sweep",
        "grid",
        *model,
        *sensing,
        "--vary",
        f"poles={';'.join(poles)}",
        "--vary",
        "seed=0,5",
        "--out",
        str(out),
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    rows = table(out)
    assert len(rows) == 4 and set(rows["stop"]) == {"finished"}
    for _, row in rows.iterrows():
        ran = run_summary(*model, *sensing, "--poles", row.poles, "--seed", str(row.seed), tmp_path=tmp_path)
        assert all(same(row[key], ran[key]) for key in SUMMARY), row.to_dict()
    meta = json.loads(pq.read_schema(out).metadata[b"invpend-mj"])
    assert (
        meta["definition"]["estimator"]["measure"] == "x,theta" and meta["definition"]["estimator"]["kind"] == "kalman"
    )
    r = in_process(
        "sweep", "grid", *model, "--measure", "x,phi", "--vary", "m_kg=0.1,0.2", "--out", str(out), "--quiet"
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "phi" in r.stderr, r.stderr


def test_model_edits_give_the_parameters_they_name():
    plant = load_plant("cartpole_hamidi1973")
    before = extract.find_cartpole(plant.model, "m").params
    edited = variants.variant(
        "cartpole_hamidi1973",
        plant,
        {"m_kg": 0.2, "l_m": 0.3, "M_kg": 1.5, "b_Nspm": 0.4},
        nozzle="servo",
        limits="position_rate",
    )
    after = extract.find_cartpole(edited.model, "m").params
    assert (after.m, after.l, after.M, after.b) == pytest.approx((0.2, 0.3, 1.5, 0.4), rel=1e-12)
    # the pendulum's inertia about its centre of mass: denser by m / m0, stretched by (l / l0)^2
    assert after.I == pytest.approx(before.I * (0.2 / before.m) * (0.3 / before.l) ** 2, rel=1e-9)

    nominal = load_plant("vectored_nozzle_aircraft")
    nozzle = variants.variant(
        "vectored_nozzle_aircraft",
        nominal,
        {"thrust_N": 1.2e5, "nozzle_limit_deg": 15, "nozzle_rate_degps": 30, "servo_omega_radps": 12},
        nozzle="servo",
        limits="position_rate",
    )
    mj, i = nozzle.model, nozzle.model.actuator("nozzle").id
    assert nozzle.thrust == 1.2e5 and nozzle.force_limit == pytest.approx(1.2e5 * math.sin(math.radians(15)))
    assert math.degrees(nozzle.slewmax) == pytest.approx(30)
    J = mj.dof_M0[mj.jnt_dofadr[mj.joint("nozzle").id]]
    kp, kv = -mj.actuator_biasprm[i, 1], -mj.actuator_biasprm[i, 2]
    assert math.sqrt(kp / J) == pytest.approx(12) and kv / (2 * math.sqrt(kp * J)) == pytest.approx(1.0)  # zeta kept
    assert np.degrees(mj.jnt_range[mj.joint("nozzle").id]) == pytest.approx([-15, 15])


def test_a_changed_file_at_the_same_path_is_compiled_anew(katupitiya):
    """The variants a process keeps are keyed on the compiled model's content, not its path: a worker that served a
    file serves its edited version once it changed (the cart's mass, read back from the variant)."""
    from invpend_mj.analysis.grid import model_variants

    path = katupitiya()
    model = (str(path), "servo", "position_rate", None, None)
    first = model_variants(model, [(("m_kg", 0.2),)])[0]
    cart = '<inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/>'
    path.write_text(path.read_text().replace(cart, cart.replace('mass="2"', 'mass="3"'), 1))
    second = model_variants(model, [(("m_kg", 0.2),)])[0]
    M = [extract.find_cartpole(p.model, str(path)).params.M for p in (first, second)]
    assert M == pytest.approx([2.0, 3.0], rel=1e-12), M  # doc 002's 2 kg cart, then the file's 3 kg


def test_an_edit_that_changes_nothing_gives_the_same_runs(tmp_path):
    """Writing every body's inertia into the spec (so an edit changes only what it names) changes no bit."""
    mass = extract.find_cartpole(load_plant("cartpole_katupitiya").model, "m").params.m
    out = tmp_path / "same.parquet"
    r = in_process(
        "sweep",
        "grid",
        "cartpole_katupitiya",
        "--controller",
        "lqr",
        "--duration-s",
        "2",
        "--theta0-deg",
        "5",
        "--vary",
        f"m_kg={mass!r}",
        "--out",
        str(out),
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    ran = run_summary(
        "cartpole_katupitiya", "--controller", "lqr", "--duration-s", "2", "--theta0-deg", "5", tmp_path=tmp_path
    )
    assert all(same(table(out)[key][0], ran[key]) for key in SUMMARY)


def test_the_table_carries_its_definition_and_failed_points_their_reason(tmp_path):
    out = tmp_path / "t.parquet"
    r = in_process(
        "sweep",
        "grid",
        "cartpole_katupitiya",
        "--controller",
        "lqr",
        "--duration-s",
        "2",
        "--theta0-deg",
        "5",
        "--vary",
        "m_kg=-0.1,0.2",
        "--vary",
        "q_theta=5,50",
        "--out",
        str(out),
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    rows = table(out)
    assert list(rows["stop"]) == ["invalid", "invalid", "finished", "finished"]
    assert rows["error"][0] == "m_kg = -0.1: expected > 0" and pd.isna(rows["error"][2])
    assert np.isnan(rows["settling_time_s"][0])
    meta = json.loads(pq.read_schema(out).metadata[b"invpend-mj"])
    assert meta["schema"] == "invpend-mj/grid/1"
    assert meta["definition"]["vary"] == {"m_kg": [-0.1, 0.2], "q_theta": [5.0, 50.0]}
    assert meta["definition"]["model"] == "cartpole_katupitiya" and meta["definition"]["controller"] == "lqr"
    assert {"invpend_mj", "mujoco", "pyarrow"} <= set(meta["versions"])
    assert meta["law"]["name"] == "lqr" and meta["law"]["states"] == ["x", "theta", "x_dot", "theta_dot"]
    # each point's gains: LQR's on doc 002's model with the point's theta weight (python-control, independently)
    import control

    from invpend_mj.documents.doc002 import PARAMS
    from invpend_mj.linear import analytic

    lin = analytic.state_space(PARAMS)
    for row in (2, 3):
        K, _, _ = control.lqr(lin.A, lin.B, np.diag([1.0, rows["q_theta"][row], 0.1, 0.1]), [[0.01]])
        got = [rows[f"K_{s}"][row] for s in ("x", "theta", "x_dot", "theta_dot")]
        assert np.allclose(got, np.ravel(K), rtol=1e-9)
    assert pd.isna(rows["K_theta"][0])  # a point that could not run has no gains either
    # the q_theta weights changed the law (the others kept at their defaults): two different responses
    assert rows["settling_time_s"][2] != rows["settling_time_s"][3]


SWEEP = [
    "sweep",
    "grid",
    "cartpole_katupitiya",
    "--controller",
    "lqr",
    "--duration-s",
    "1",
    "--vary",
    "theta0_deg=0:25:20",
    "--vary",
    "m_kg=0.05:0.3:26",
]  # 520 points: shards of 256, 256, 8


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_sweep_resumes_to_the_same_table(tmp_path, signum):
    whole, cut = tmp_path / "whole.parquet", tmp_path / "cut.parquet"
    assert in_process(*SWEEP, "--out", str(whole), "--quiet").returncode == 0
    p = subprocess.Popen(
        [sys.executable, "-m", "invpend_mj", *SWEEP, "--out", str(cut), "--quiet"],
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )  # the installed package, as a user runs it
    checkpoint = tmp_path / "cut.parquet.checkpoint"
    deadline = time.monotonic() + 120
    while not list(checkpoint.glob("shard-*.json")) and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.01)
    p.send_signal(signum)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 128 + signum, err
    assert "of 520 points kept in" in err and "--resume" in err
    assert not cut.exists() and len(list(checkpoint.glob("shard-*.json"))) in (1, 2)
    again = in_process(*SWEEP, "--out", str(cut), "--quiet")
    assert again.returncode == 2 and "--resume finishes it" in again.stderr
    assert in_process(*SWEEP, "--out", str(cut), "--resume", "--quiet").returncode == 0
    assert cut.read_bytes() == whole.read_bytes()
    assert not checkpoint.exists()


@pytest.mark.parametrize("vary", [["theta0_deg=0:20:5"], ["theta0_deg=0:20:5", "omega_z=1.5,3"]])
def test_the_figure_is_a_png(tmp_path, vary):
    png = tmp_path / "g.png"
    args = [a for v in vary for a in ("--vary", v)]
    r = in_process(
        "sweep",
        "grid",
        *AIRCRAFT,
        "--duration-s",
        "2",
        *args,
        "--out",
        str(tmp_path / "g.parquet"),
        "--png",
        str(png),
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args, message",
    [
        (["--vary", "mass=1:2:3"], "--vary mass: not a name this sweep varies; valid: theta0_deg,"),
        (["--vary", "m_kg=2:1:3"], "expected LO <= HI"),
        (["--vary", "m_kg=1:2:0"], "expected LO <= HI, finite, and N >= 1"),
        (["--vary", "m_kg="], "expected NAME=LO:HI:N or NAME=V1,V2,..."),
        (["--vary", "m_kg=-1:-0.5:3"], "every point of the sweep is invalid; the first: m_kg = -1: expected > 0"),
        (["--vary", "seed=1,2"], "--vary seed: a seed draws the measurement noise; give --noise"),
        (["--vary", "thrust_N=1e5,2e5"], "--vary thrust_N: not a name this sweep varies"),
        (["--vary", "m_kg=0.1,0.2", "--vary", "m_kg=0.3"], "--vary: each name once"),
        (["--vary", "m_kg=0.1", "--duration-s", "0"], "--duration-s 0: expected a finite number of s, > 0"),
    ],
)
def test_bad_input_is_one_line(tmp_path, args, message):
    out = tmp_path / "x.parquet"
    r = in_process("sweep", "grid", "cartpole_katupitiya", "--controller", "lqr", *args, "--out", str(out))
    assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not out.exists() and not (tmp_path / "x.parquet.checkpoint").exists()


def test_an_unwritable_output_is_refused_before_anything_runs(tmp_path):
    r = in_process(
        "sweep",
        "grid",
        "cartpole_katupitiya",
        "--controller",
        "lqr",
        "--vary",
        "m_kg=0.1",
        "--out",
        str(tmp_path / "missing" / "x.parquet"),
    )
    assert r.returncode == 2 and "--out" in r.stderr and "does not exist" in r.stderr


def test_without_pyarrow_the_grid_says_what_to_install(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # as if the cluster extra were not installed
    r = in_process(
        "sweep",
        "grid",
        "cartpole_katupitiya",
        "--controller",
        "lqr",
        "--vary",
        "m_kg=0.1",
        "--out",
        str(tmp_path / "x.parquet"),
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and 'pip install "invpend-mj[cluster]"' in r.stderr


CART = "cartpole_katupitiya"
SHORT = ("sweep", "grid", CART, "--controller", "lqr", "--duration-s", "0.1", "--quiet")


def _refused(r, *words: str) -> None:
    """Exit 2, one line on stderr holding ``words``, no traceback."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert all(w in lines[0] for w in words), r.stderr


def test_a_grid_invalid_only_where_the_runs_go_is_refused_and_a_partly_invalid_one_is_a_table(tmp_path, monkeypatch):
    # a pole of 1e-6 m passes the client's checks (> 0) but MuJoCo cannot compile it (its inertia < mjMINVAL): the
    # point is invalid where its shard runs, as a mass <= 0 is in the client; a grid of such points only is refused
    monkeypatch.chdir(tmp_path)
    r = in_process(*SHORT, "--vary", "l_m=1e-300,1e-6", "--out", "g.parquet")
    _refused(r, "l_m")
    assert list(tmp_path.iterdir()) == []
    r = in_process(*SHORT, "--vary", "l_m=1e-6,0.5", "--out", "g.parquet")  # one sound point: the documented table
    assert r.returncode == 0, r.stderr
    rows = table(tmp_path / "g.parquet")
    assert list(rows["stop"] == "invalid") == [True, False] and "cannot compile" in rows["error"][0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.parquet"]


@pytest.mark.parametrize(
    "args, words",
    [
        (["--vary", "theta0_deg=1", "--theta0-deg", "3"], ["--vary theta0_deg", "--theta0-deg"]),
        (["--vary", "theta0_deg=1", "--theta0-deg", "0"], ["--vary theta0_deg", "--theta0-deg"]),  # the default
        (["--vary", "r=1,2", "--r", "3"], ["--vary r", "--r"]),
        (["--vary", "q_theta=1,2", "--q", "theta=5"], ["--vary q_theta", "--q theta=5"]),
    ],
)
def test_a_fixed_option_the_grid_would_drop_is_refused(tmp_path, args, words):
    out = tmp_path / "x.parquet"
    _refused(in_process(*SHORT, *args, "--out", str(out)), *words)
    assert list(tmp_path.iterdir()) == []


def test_a_varied_weight_joins_the_fixed_weights_of_others(tmp_path):
    # --q x=5 and --vary q_theta=7: the point's law is run's with --q x=5,theta=7 (not --q x=5's, theta at 1)
    out = tmp_path / "g.parquet"
    r = in_process(*SHORT, "--vary", "q_theta=7", "--q", "x=5", "--theta0-deg", "3", "--out", str(out))
    assert r.returncode == 0, r.stderr
    row = table(out).iloc[0]
    run = lambda q: run_summary(CART, "--controller", "lqr", "--q", q, "--theta0-deg", "3", "--duration-s", "0.1",
                                tmp_path=tmp_path)  # fmt: skip
    both, alone = run("x=5,theta=7"), run("x=5")
    assert same(row["max_force_N"], both["max_force_N"]) and not same(row["max_force_N"], alone["max_force_N"])


def test_no_output_at_the_checkpoint_and_a_file_there_is_not_called_one(tmp_path):
    out, place = tmp_path / "q.parquet", tmp_path / "q.parquet.checkpoint"
    _refused(in_process(*SHORT, "--vary", "m_kg=0.1", "--png", str(place), "--out", str(out)), "--png", "checkpoint")
    assert list(tmp_path.iterdir()) == []
    place.write_bytes(b"\x89PNG mine")
    for resume in ([], ["--resume"]):
        r = in_process(*SHORT, "--vary", "m_kg=0.1", "--out", str(out), *resume)
        _refused(r, str(place), "move it")
        assert "interrupted" not in r.stderr and "resume finishes" not in r.stderr
    assert sorted(tmp_path.iterdir()) == [place] and place.read_bytes() == b"\x89PNG mine"


def test_resume_refuses_a_stranger_in_the_checkpoint_before_it_runs(tmp_path, monkeypatch):
    from invpend_mj.analysis import grid

    out = tmp_path / "g.parquet"
    monkeypatch.setattr(grid, "write_table", lambda *a: (_ for _ in ()).throw(KeyboardInterrupt))  # a late Ctrl-C
    assert in_process(*SHORT, "--vary", "theta0_deg=1,2", "--out", str(out)).returncode == 130
    monkeypatch.undo()
    folder = tmp_path / "g.parquet.checkpoint"
    (folder / "notes.txt").write_text("mine")
    r = in_process(*SHORT, "--vary", "theta0_deg=1,2", "--out", str(out), "--resume")
    _refused(r, str(folder / "notes.txt"))
    assert not out.exists() and (folder / "notes.txt").read_text() == "mine"
    (folder / "notes.txt").unlink()
    assert in_process(*SHORT, "--vary", "theta0_deg=1,2", "--out", str(out), "--resume").returncode == 0
    assert sorted(tmp_path.iterdir()) == [out]
