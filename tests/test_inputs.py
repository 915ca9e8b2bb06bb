"""The table of inputs (invpend_mj/table.py): every option declared once, the parsers and docs/cli.md made from
it, its verdicts drawn at random against its ranges, the issue's tracebacks refused in one line, every suggested
option one the command has, one LQR law for run and sweep grid, and a model's plant picked by --slider on every
command that takes a MODEL."""

from __future__ import annotations

import json
import math
import re
import resource
import subprocess
import sys
from pathlib import Path

import control
import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import in_process
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from invpend_mj.analysis.roa import CASES
from invpend_mj.app.arguments import build_parser
from invpend_mj.controllers import DESIGNS
from invpend_mj.inputs import commands, option, table

ROOT = Path(__file__).resolve().parents[1]
CART = "cartpole_katupitiya"
RUN = ("run", CART, "--controller", "lqr", "--duration-s", "0.05", "--quiet")


def _parsers() -> dict[str, object]:
    """Each command's parser (argparse's subparsers), by the command's name."""
    out = {}
    for verb, p in build_parser()._subparsers._group_actions[0].choices.items():
        if p._subparsers is None:
            out[verb] = p
        else:
            out.update({f"{verb} {k}": q for k, q in p._subparsers._group_actions[0].choices.items()})
    return out


PARSERS = _parsers()


def flags_of(command: str) -> set[str]:
    return {s for a in PARSERS[command]._actions for s in a.option_strings}


def test_the_tables_lists_are_the_codes():
    assert table.CONTROLLERS == tuple(DESIGNS) and table.ROA_CASES == tuple(CASES)
    for name in commands.COMMANDS:  # every parser option comes from the table, and only from it
        declared = {o.flag for o in commands.options_of(name) if not o.positional}
        assert flags_of(name) - {"-h", "--help"} == declared, name


def test_docs_cli_md_holds_the_generated_options():
    assert commands.markdown() in (ROOT / "docs" / "cli.md").read_text()


def _one_line(r, flag: str) -> None:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and flag in lines[0] and "Traceback" not in r.stderr, r.stderr


# the property: options drawn inside and outside the table's ranges, one at a time on a short run, and the verdict
# the table gives: accepted (not exit 2) or refused (exit 2, one line naming the option)
NUMBERS = {  # option -> the base it needs and a whole-step grid where the model wants one (h = 1 ms)
    "--theta0-deg": ((), None), "--x0-m": ((), None), "--r": ((), None), "--process-std-N": (("--measure", "x,theta",
    "--observer", "kalman", "--noise", "x=1,theta=1"), None), "--measure-delay-s": (("--measure", "x,theta"),
    1e-3), "--actuation-delay-s": ((), 1e-3), "--control-period-s": ((), 1e-3),
}  # fmt: skip
NEEDS = {"--seed": "3", "--measure-delay-s": "0.002", "--counts": "x=1000", "--observer": "kalman",
         "--fps": "30", "--observer-start": "true"}  # fmt: skip


def _option(flag: str) -> option.Option:
    return next(o for o in commands.options_of("run") if o.flag == flag)


@st.composite
def examples(draw):
    """Return (argv, the flag that must be named or None where it must be accepted)."""
    kind = draw(st.sampled_from(["inside", "outside", "garbage", "needs"]))
    if kind == "needs":
        flag = draw(st.sampled_from(sorted(NEEDS)))
        return [*RUN, flag, NEEDS[flag]], flag
    flag = draw(st.sampled_from(sorted(NUMBERS)))
    base, step = NUMBERS[flag]
    o = _option(flag)
    lo = o.low if o.low is not None else -1e6
    hi = min(o.high if o.high is not None else 1e6, 0.05 if o.below else math.inf)  # the run is 0.05 s
    if kind == "garbage":
        return [*RUN, *base, flag, draw(st.sampled_from(["nan", "inf", "-inf", "abc", "1e400", ""]))], flag
    if kind == "outside":
        value = draw(st.one_of(st.floats(hi, 1e300, exclude_min=o.open_high is False or hi != o.high),
                               st.floats(-1e300, lo, exclude_max=not o.open_low)))  # fmt: skip
        return [*RUN, *base, flag, repr(value)], flag
    width = hi - lo
    value = draw(st.floats(lo + 0.05 * width, hi - 0.05 * width)) if math.isfinite(width) else 0.0
    if flag == "--theta0-deg":  # inside: below the fall limit, the hinge's range (models/: +-90 deg) less 1 deg
        value = draw(st.floats(-89, 89, exclude_min=True, exclude_max=True))
    if flag == "--x0-m":
        value = draw(st.floats(-100, 100))
    if step is not None:
        value = step * max(1, math.floor(value / step))  # whole physics steps, at least one
        value = min(value, 0.049)
    return [*RUN, *base, flag, repr(value)], None


@seed(29)
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(examples())
def test_options_inside_their_range_are_accepted_and_outside_refused_naming_them(example):
    argv, named = example
    r = in_process(*argv)
    if named is None:
        assert r.returncode != 2, (argv, r.stderr)
    else:
        _one_line(r, named)


SLIDE = """<mujoco><worldbody><body name="c"><joint name="s" type="slide" axis="1 0 0" range="-1.8 1.8"/>
 <geom size="0.1" mass="1"/><body name="p"><joint name="h" type="hinge" axis="0 1 0"/>
 <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="0.1"/></body></body></worldbody>
 <actuator><motor joint="s" ctrlrange="-20 20"/></actuator>
 <sensor><jointpos joint="s"/><jointpos joint="h"/></sensor></mujoco>"""

# the issue's tracebacks and silently ignored options, each refused in one line naming the option
REFUSED = [
    ([*RUN, "--measure", "x,theta", "--measure-delay-s", "1e308"], "--measure-delay-s"),
    ([*RUN, "--actuation-delay-s", "1e20"], "--actuation-delay-s"),
    ([*RUN, "--measure", "x,theta", "--observer", "kalman", "--counts", "x=1000,theta=4096", "--process-std-N",
      "1e200"], "--process-std-N"),
    ([*RUN, "--measure", "x,theta", "--counts", "x=1e308"], "--counts"),
    ([*RUN, "--measure", "x,theta", "--observer", "kalman", "--noise", "x=0.001,theta=0.001", "--process-std-N",
      "1e5"], "--process-std-N"),  # in the table's range; 1e8 times the sensors' std (observer.NOISE_RATIO)
    ([*RUN, "--measure", "x,theta", "--observer-poles", "nan,-2,-3,-4"], "--observer-poles"),
    ([*RUN, "--measure", "x,theta", "--observer-poles", "-2,-2,-3,-4"], "--observer-poles"),
    ([*RUN, "--measure", "x,theta", "--observer-poles", "-1e6,-2e6,-3,-4"], "--observer-poles"),
    ([*RUN, "--measure", "x,theta", "--observer-poles", "-1+2j,-2,-3,-4"], "--observer-poles"),
    ([*RUN, "--mp4", "v.mp4", "--speed", "1e-300"], "--speed"),
    ([*RUN, "--measure-delay-s", "0.002"], "--measure-delay-s"),
    ([*RUN, "--measure", "x,theta", "--measure-delay-s", "0.0015"], "--measure-delay-s"),
    ([*RUN, "--seed", "3"], "--seed"),
    ([*RUN, "--fps", "60"], "--fps"),
    ([*RUN, "--step-N", "1"], "--step-N"),
    ([*RUN, "--setpoint-m", "1"], "--setpoint-m"),
    ([*RUN, "--limits", "position", "--limits", "none"], "--limits"),
    (["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--rate-limiter", "plugin"],
     "--rate-limiter"),
    (["sweep", "roa", CART, "--controller", "lqr", "--map-case", "force_limit"], "--map-case"),
    (["sweep", "roa", "vectored_nozzle_aircraft", "--controller", "pd-aircraft", "--limits",
      "no_limits,no_limits"], "--limits"),
    # degenerate values: a count, noise or process std whose square or width is no float, a delay of no step,
    # a run of 1e8 steps, an --error-estimate rerun below the smallest step
    ([*RUN, "--measure", "x,theta", "--counts", "theta=1e-300"], "--counts"),
    ([*RUN, "--measure", "x,theta", "--counts", "theta=0.5"], "--counts"),
    ([*RUN, "--actuation-delay-s", "1e-300"], "--actuation-delay-s 1e-300: expected a whole number"),
    ([*RUN, "--measure", "x,theta", "--observer", "kalman", "--noise", "x=0.001,theta=0.001", "--process-std-N",
      "1e-300"], "--process-std-N 1e-300"),
    ([*RUN, "--measure", "x,theta", "--observer", "kalman", "--noise", "x=1e-300,theta=1e-300"],
     "--noise x=1e-300,theta=1e-300"),
    ([*RUN[:4], "--quiet", "--dt-s", "1e-9", "--duration-s", "0.1"], "--dt-s 1e-09 is 1e+08 physics steps"),
    ([*RUN[:4], "--quiet", "--duration-s", "20000"], "the model's timestep 0.001 s is 2e+07 physics steps"),
    ([*RUN, "--error-estimate", "--dt-s", "1e-9"], "--error-estimate: its rerun at a quarter of the step"),
    ([*RUN[:4], "--quiet", "--error-estimate", "--duration-s", "5000"], "with --error-estimate's rerun"),
    (["sweep", "roa", CART, "--controller", "lqr", "--duration-s", "20000"], "2e+07 physics steps"),
    (["sweep", "grid", CART, "--controller", "lqr", "--vary", "x0_m=0,0.1", "--duration-s", "20000", "--out",
      "g.parquet"], "2e+07 physics steps"),
    # a switch of the aircraft's nozzle on a model without one, a path that is no log: named as given
    ([*RUN, "--nozzle", "ideal"], "--nozzle ideal: this model has no nozzle"),
    ([*RUN, "--limits", "none"], "--limits none: this model has no nozzle"),
    ([*RUN, "--rate-limiter", "plugin"], "--rate-limiter plugin: this model has no nozzle"),
    (["sweep", "roa", CART, "--controller", "lqr", "--rate-limiter", "plugin"], "--rate-limiter plugin: this model"),
    (["render", "/dev/null", "--mp4", "o.mp4"], "/dev/null: not a log file"),
    (["sweep", "grid", CART, "--controller", "lqr", "--vary", "r=0,1", "--out", "g.parquet"], "--vary r"),
    (["sweep", "grid", CART, "--controller", "lqr", "--vary", "x0_m=0,1", "--seed", "2", "--out", "g.parquet"],
     "--seed"),
    (["sweep", "grid", CART, "--controller", "lqr", "--vary", "x0_m=0,1", "--cluster", "local:100000", "--out",
      "g.parquet"], "--cluster"),
]  # fmt: skip
ON_SLIDE = [  # a user's model with a +-1.8 m slide
    (["run", "SLIDE", "--controller", "lqr", "--x0-m", "3", "--quiet"], "--x0-m"),
    (["run", "SLIDE", "--controller", "pole-placement", "--setpoint-m", "2", "--quiet"], "--setpoint-m"),
    (["sweep", "grid", "SLIDE", "--controller", "lqr", "--vary", "x0_m=0,2", "--out", "g.parquet"], "--vary x0_m"),
]


def _with_model(argv: list[str], tmp_path: Path, text: str = SLIDE) -> list[str]:
    path = tmp_path / "slide.xml"
    path.write_text(text)
    return [str(path) if a == "SLIDE" else str(tmp_path / a) if a.endswith((".mp4", ".parquet")) else a for a in argv]


@pytest.mark.parametrize("argv, flag", REFUSED + ON_SLIDE)
def test_the_issues_inputs_are_refused_in_one_line_before_anything_is_written(argv, flag, tmp_path):
    r = in_process(*_with_model(argv, tmp_path))
    _one_line(r, flag)
    assert [p.name for p in tmp_path.iterdir()] == ["slide.xml"]
    suggested = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*[a-zA-Z0-9]", r.stderr))  # every option it points at
    command = argv[0] if argv[0] != "sweep" else f"sweep {argv[1]}"
    assert suggested <= flags_of(command), (suggested - flags_of(command), r.stderr)


def test_lqr_weights_not_named_keep_their_defaults_in_run_and_grid(tmp_path):
    # one law: --q theta=10 is the default Q with theta's weight 10, as sweep grid --vary q_theta=10 is;
    # its gains against python-control's LQR on the document's linear model with Q = diag(1, 10, 0.1, 0.1)
    from invpend_mj.documents import plant_of
    from invpend_mj.linear import analytic

    lin = analytic.state_space(plant_of(CART))
    K, _, _ = control.lqr(lin.A, lin.B[:, [0]], np.diag([1.0, 30.0, 0.1, 0.1]), [[0.01]])
    r = in_process("design", CART, "--controller", "lqr", "--q", "theta=30", "--json", str(tmp_path / "d.json"))
    assert r.returncode == 0, r.stderr
    np.testing.assert_allclose(json.loads((tmp_path / "d.json").read_text())["K"], np.ravel(K), rtol=1e-9)
    out = tmp_path / "g.parquet"
    r = in_process("sweep", "grid", CART, "--controller", "lqr", "--duration-s", "0.1", "--vary", "q_theta=30,40",
                   "--out", str(out), "--quiet")  # fmt: skip
    assert r.returncode == 0, r.stderr
    row = pq.read_table(out).to_pylist()[0]
    np.testing.assert_allclose([row[f"K_{s}"] for s in lin.states], np.ravel(K), rtol=1e-9)


TWO_CARTS = """<mujoco><worldbody>
 <body name="c1"><joint name="s1" type="slide" axis="1 0 0"/><geom size="0.1" mass="1"/>
  <body name="p"><joint name="h" type="hinge" axis="0 1 0"/>
  <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="0.1"/></body></body>
 <body name="c2" pos="0 1 0"><joint name="s2" type="slide" axis="1 0 0"/><geom size="0.1" mass="1"/></body>
</worldbody><actuator><motor joint="s1" ctrlrange="-20 20"/></actuator></mujoco>"""


def test_a_two_cart_model_runs_sweeps_and_renders_with_slider(tmp_path):
    model = tmp_path / "two.xml"
    model.write_text(TWO_CARTS)
    log, grid = tmp_path / "run.mcap", tmp_path / "g.parquet"
    commands = {
        "run": ["run", str(model), "--controller", "lqr", "--theta0-deg", "3", "--duration-s", "0.5", "--quiet",
                "--mcap", str(log)],
        "sweep roa": ["sweep", "roa", str(model), "--controller", "lqr", "--resolution-deg", "1", "--duration-s", "2",
                      "--quiet"],
        "sweep grid": ["sweep", "grid", str(model), "--controller", "lqr", "--duration-s", "0.2", "--vary",
                       "theta0_deg=1,2", "--out", str(grid), "--quiet"],
        "validate": ["validate", str(model)],
        "design": ["design", str(model), "--controller", "lqr"],
    }  # fmt: skip
    for name, argv in commands.items():
        refused = in_process(*argv)
        _one_line(refused, "--slider")
        assert "--slider" in flags_of(name), name
        r = in_process(*argv, "--slider", "s1")
        assert r.returncode == 0, (name, r.stderr)
    assert log.stat().st_size > 0 and pq.read_table(grid).num_rows == 2
    r = in_process("render", str(log), "--mp4", str(tmp_path / "v.mp4"), "--width", "64", "--height", "48", "--quiet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "v.mp4").stat().st_size > 1000


def test_a_hinge_on_the_other_cart_is_named_as_a_hinge_not_under_the_slide_given(tmp_path):
    model = tmp_path / "two.xml"
    model.write_text(TWO_CARTS.replace('mass="1"/></body>', 'mass="1"/><body name="p2"><joint name="h2" '
                                       'type="hinge" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0 0 0.5" '
                                       'size="0.02" mass="0.1"/></body></body>'))  # fmt: skip
    _one_line(in_process("validate", str(model), "--hinge", "h2"), "pass --slider NAME")
    r = in_process("validate", str(model), "--hinge", "h2", "--slider", "s1")
    _one_line(r, "--hinge h2: joint 'h2' is a hinge joint but not under the slide joint 's1'")
    assert "--slider" in r.stderr
    assert in_process("validate", str(model), "--hinge", "h2", "--slider", "s2").returncode == 0


GRID = ["sweep", "grid", CART, "--controller", "lqr", "--duration-s", "0.1", "--vary", "theta0_deg=1,2", "--quiet"]


def test_a_failed_grid_leaves_no_checkpoint_and_a_damaged_one_is_named(tmp_path):
    # a 3 kB file-size limit (RLIMIT_FSIZE) stands in for a full disk: the checkpoint's definition and first shard
    # fit, the table does not; the sweep fails (exit 1) and takes its own checkpoint with it
    out = tmp_path / "g.parquet"
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (3000, 3000))
    r = subprocess.run([sys.executable, "-m", "invpend_mj", *GRID, "--out", str(out)], capture_output=True,
                       text=True, cwd=tmp_path, preexec_fn=limit, timeout=300)  # fmt: skip
    assert r.returncode == 1 and "File too large" in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []
    folder = tmp_path / "g.parquet.checkpoint"
    folder.mkdir()
    (folder / "definition.json").write_text('{"model": ')  # truncated
    r = in_process(*GRID, "--out", str(out), "--resume")
    _one_line(r, str(folder / "definition.json"))
    assert "remove the checkpoint folder" in r.stderr


def test_resume_refuses_a_truncated_or_foreign_shard_and_finishes_from_a_sound_one(tmp_path, monkeypatch):
    # a Ctrl-C after the last shard, as the table is written, leaves the checkpoint: its definition and a shard
    from invpend_mj.analysis import grid

    out = tmp_path / "g.parquet"

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(grid, "write_table", interrupted)
    assert in_process(*GRID, "--out", str(out)).returncode == 130
    monkeypatch.undo()
    folder = tmp_path / "g.parquet.checkpoint"
    (shard,) = folder.glob("shard-*.json")
    sound = shard.read_text()
    assert len(json.loads(sound)["rows"]) == 2
    shard.write_text(sound[: len(sound) // 2])  # truncated: a disk that filled, a copy cut short
    r = in_process(*GRID, "--out", str(out), "--resume")
    _one_line(r, str(shard))
    assert "cannot be read" in r.stderr and "remove the checkpoint folder" in r.stderr and not out.exists()
    shard.write_text(json.dumps({"points": [0, 7], "rows": [{}, {}]}))  # JSON, but not of this sweep's 2 points
    r = in_process(*GRID, "--out", str(out), "--resume")
    _one_line(r, str(shard))
    assert "is not a shard of this sweep's 2 points" in r.stderr and not out.exists()
    shard.write_text(sound)  # the sound shard: the sweep finishes from it and the checkpoint goes
    r = in_process(*GRID, "--out", str(out), "--resume")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert pq.read_table(out).num_rows == 2 and not folder.exists()


def _error_messages() -> dict[str, set[str]]:
    """Every option named in the text of an error raised in the package (``raise XError(...)``), with the files."""
    import ast

    found: dict[str, set[str]] = {}
    for path in sorted([*(ROOT / "invpend_mj").rglob("*.py"), *(ROOT / "controllers").rglob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
                for part in ast.walk(node.exc):
                    if isinstance(part, ast.Constant) and isinstance(part.value, str):
                        for flag in re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*[a-zA-Z0-9]", part.value):
                            found.setdefault(flag, set()).add(path.name)
    return found


def test_every_option_an_error_message_names_is_an_option_of_a_command():
    # a message may point only at a real option (the walk above checks, per command, the messages it gives)
    flags = {o.flag for name in commands.COMMANDS for o in commands.options_of(name)} | {"--help"}
    named = _error_messages()
    assert len(named) > 30  # the walk finds the messages (a broken walk finds none)
    assert {f: where for f, where in named.items() if f not in flags} == {}


_BASE = {
    "validate": [CART],
    "design": [CART, "--controller", "lqr"],
    "run": [CART, "--controller", "lqr", "--duration-s", "0.05"],
    "render": ["x.mcap"],
    "identify": ["x.csv"],
    "reproduce": [],
    "sweep roa": [CART, "--controller", "lqr"],
    "sweep grid": [CART, "--controller", "lqr", "--vary", "m_kg=0.1"],
}
"""Each command that takes a path, with what else it needs to start."""
_OUTPUT_FLAGS = [
    (command, o.flag) for command in commands.COMMANDS for o in commands.options_of(command)
    if o.kind == "path" and not o.positional
]  # fmt: skip


def _with(command: str, flag: str, value: str) -> list[str]:
    """``command`` with ``flag value`` and a file for each other required path option."""
    others = [x for o in commands.options_of(command) if o.required and o.kind == "path" and o.flag != flag
              for x in (o.flag, "o.bin")]  # fmt: skip
    return [*command.split(), *_BASE[command], *others, flag, value]


def test_every_output_option_is_in_the_table_of_commands_that_start():
    assert {c for c, _ in _OUTPUT_FLAGS} == set(_BASE) and ("sweep grid", "--out") in _OUTPUT_FLAGS


@pytest.mark.parametrize("command, flag", _OUTPUT_FLAGS)
def test_an_empty_path_is_refused_in_one_line(tmp_path, monkeypatch, command, flag):
    monkeypatch.chdir(tmp_path)
    _one_line(in_process(*_with(command, flag, "")), f"{flag} '': expected a file name")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command, flag", [(c, f) for c, f in _OUTPUT_FLAGS if f != "--json"])
def test_a_dash_is_standard_output_only_for_json(tmp_path, monkeypatch, command, flag):
    monkeypatch.chdir(tmp_path)
    r = in_process(*_with(command, flag, "-"))
    _one_line(r, f"{flag} '-': expected a file name")
    assert "only for --json" in r.stderr and list(tmp_path.iterdir()) == []


def test_run_json_to_stdout_and_mcap_to_a_dash_is_refused_before_it_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _one_line(in_process(*RUN, "--json", "-", "--mcap", "-"), "--mcap '-'")
    _one_line(in_process(*RUN, "--json", "a.json", "--mcap", "./a.json"), "name the same file")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "command",
    [
        ["run", CART, "--duration-s", "0.05"],
        ["sweep", "roa", CART, "--resolution-deg", "5"],
        ["sweep", "grid", CART, "--vary", "theta0_deg=1", "--out", "g.parquet"],
    ],
)
def test_reference_scaling_without_a_set_point_is_refused(tmp_path, monkeypatch, command):
    monkeypatch.chdir(tmp_path)
    _one_line(in_process(*command, "--controller", "pole-placement", "--reference-scaling"), "--reference-scaling")
    assert list(tmp_path.iterdir()) == []


def test_reference_scaling_with_a_set_point_is_taken_and_the_cart_settles_at_it(tmp_path):
    # eq (2.26): N = K x_f + u_f makes the cart's steady state the set point; run scales a set point so with or
    # without the switch (scenario.for_run), so the switch is taken with one, and the cart settles at 0.1 m
    for scaling in ([], ["--reference-scaling"]):
        out = tmp_path / f"{len(scaling)}.json"
        r = in_process("run", CART, "--controller", "pole-placement", "--setpoint-m", "0.1", "--duration-s", "10",
                       "--quiet", "--json", str(out), *scaling)  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert abs(json.loads(out.read_text())["steady_state_m"] - 0.1) < 1e-4
