"""The CLI's contract, property-based (Hypothesis): generated options and generated MJCF models.

Whatever the input, every command ends with exit status 0, 1 or 2 and never a traceback; a
failed command leaves no output file; nothing but the named outputs appears or changes in the
folder; and a model that ``validate`` accepts has an analytic linear model that agrees with
MuJoCo's (a feature that changes the answer and slipped through would show here). A fixed seed
and bounded example counts keep it near 10 s; ``benchmarks/contract_soak.py`` runs 20 times as many.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from pathlib import Path

from conftest import tree
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from invpend_mj import mcapread
from invpend_mj.cli import main

GARBAGE = st.sampled_from(["", "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "-0", "abc", "1,2", "=", "0x10"])
NUMBER = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), GARBAGE)
SMALL = st.floats(-50, 50).map(repr)


def numbers(strategy=NUMBER):
    return st.one_of(strategy, NUMBER)


def _poles():
    return st.lists(numbers(st.floats(-30, -0.1).map(repr)), min_size=0, max_size=5).map(",".join)


def _pairs(names):
    return st.lists(st.tuples(st.sampled_from(names), NUMBER), max_size=3).map(
        lambda kv: ",".join(f"{k}={v}" for k, v in kv))


STATE_NAMES = ["x", "theta", "x_dot", "theta_dot", "phi", ""]
DESIGN_OPTIONS = {
    "--poles": _poles(), "--omega-z": numbers(st.floats(0.1, 10).map(repr)),
    "--omega-n": numbers(st.floats(0.1, 20).map(repr)), "--z": numbers(st.floats(0.1, 20).map(repr)),
    "--xi": numbers(st.floats(0.05, 2).map(repr)), "--q": _pairs(STATE_NAMES),
    "--r": numbers(st.floats(1e-4, 10).map(repr)), "--theta0-deg": numbers(SMALL),
}
RUN_OPTIONS = {
    "--theta0-deg": numbers(SMALL), "--x0-m": numbers(SMALL), "--setpoint-m": numbers(SMALL),
    "--step-N": numbers(SMALL),
    # run time stays bounded: valid durations are short, long ones are refused by the memory check
    "--duration-s": st.one_of(st.floats(1e-4, 1.5).map(repr), GARBAGE, st.sampled_from(["0", "-1", "1e300"])),
    "--dt-s": st.one_of(st.floats(2e-4, 1e300).map(repr), GARBAGE, st.sampled_from(["0", "-1e-3"])),
    "--control-period-s": NUMBER,
    "--disturbance": st.tuples(st.sampled_from(["impulse", "step", "kick"]), st.sampled_from(["cart", "pendulum", ""]),
                               numbers(SMALL), numbers(st.floats(0, 1).map(repr))).map(":".join),
    "--noise": _pairs(STATE_NAMES), "--seed": st.one_of(st.integers(-2**70, 2**70).map(str), GARBAGE),
}
MODELS = st.sampled_from(["cartpole_katupitiya", "cartpole_hamidi1973", "vectored_nozzle_aircraft"])
APPLIES = {"lqr": ["--q", "--r"], "pole-placement": ["--poles"], "pole-placement-integral": ["--poles"],
           "three-state": ["--z", "--omega-n", "--xi"], "pd-aircraft": ["--omega-z"],
           "root-locus-pd": ["--omega-n"], "root-locus-pid": ["--omega-n"]}
"""Controller -> the design options it takes: drawn mostly, so that most examples reach the design."""


def designs(extra: dict):
    """Draw (controller, options): its own design options, sometimes one that does not apply, and ``extra``'s."""
    def options(controller):
        own = {k: DESIGN_OPTIONS[k] for k in APPLIES[controller]}
        stray = st.sampled_from(sorted(set(DESIGN_OPTIONS) - set(own) - {"--theta0-deg"}))
        return st.tuples(_options(own), st.lists(stray, max_size=1), _options(extra)).flatmap(
            lambda t: st.fixed_dictionaries({k: DESIGN_OPTIONS[k] for k in t[1]}).map(
                lambda s: {**t[0], **s, **t[2]}))
    return st.sampled_from(sorted(APPLIES)).flatmap(lambda c: st.tuples(st.just(c), options(c)))


def _options(table):
    return st.dictionaries(st.sampled_from(sorted(table)), st.just(None), max_size=4).flatmap(
        lambda keys: st.fixed_dictionaries({k: table[k] for k in keys}))


def _call(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main(argv)
    return status, err.getvalue()


def _check(argv: list[str], outputs: list[Path], folder: Path) -> tuple[int, str]:
    sentinel = folder / "user.txt"
    sentinel.write_text("the user's file\n")
    before = tree(folder)
    status, err = _call(argv)
    event(f"{argv[0]} exit {status}")
    assert status in (0, 1, 2), (argv, status, err)
    assert "Traceback" not in err, (argv, err)
    after = tree(folder)
    assert after["user.txt"] == before["user.txt"]
    added = set(after) - set(before)
    named = {p.name for p in outputs}
    assert added <= named, (argv, added)
    if status == 2:  # bad input: refused before anything was written
        assert not added, (argv, status, err, added)
    for name in added:  # whatever was written is whole (a run that stopped on MuJoCo's warning: exit 1)
        path = folder / name
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".mcap":
            assert mcapread.read_log(path).complete
    return status, err


def _flat(options: dict[str, str]) -> list[str]:
    return [f"{k}={v}" for k, v in options.items()]  # "--opt=VALUE": a value may start with "-"


SCALE = float(os.environ.get("INVPEND_CONTRACT_SCALE", "1"))
"""Examples x SCALE (at least one); other than 1 (benchmarks/contract_soak.py: 20, or 0.05 with --quick) the examples
are drawn afresh, not from the fixed seed."""


def _examples(n: int) -> int:
    return max(1, round(n * SCALE))


SETTINGS = settings(max_examples=_examples(80), deadline=None, derandomize=SCALE == 1, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@settings(SETTINGS, max_examples=_examples(250))  # a design is quick: many more examples
@given(model=MODELS, design=designs({"--theta0-deg": DESIGN_OPTIONS["--theta0-deg"]}))
def test_design_with_generated_options_keeps_the_contract(model, design):
    controller, options = design
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        out = folder / "d.json"
        _check(["design", model, "--controller", controller, *_flat(options), "--json", str(out)], [out], folder)


@SETTINGS
@given(model=MODELS, design=designs(RUN_OPTIONS))
def test_run_with_generated_options_keeps_the_contract(model, design):
    controller, options = design
    options.setdefault("--duration-s", "0.5")
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        out, log = folder / "s.json", folder / "r.mcap"
        _check(["run", model, "--controller", controller, "--quiet", *_flat(options), "--json", str(out),
                "--mcap", str(log)], [out, log], folder)


# --- generated MJCF models --------------------------------------------------------------------------

ACTUATORS = {
    "motor": '<motor {name} joint="{slider}" gear="{gear}" ctrlrange="{lo} {hi}"/>',
    "general": '<general {name} joint="{slider}" gainprm="{gear}" ctrlrange="{lo} {hi}"/>',
    "forcerange": '<motor {name} joint="{slider}" gear="{gear}" ctrlrange="{lo} {hi}" forcerange="{lo} {hi}"/>',
    "position": '<position {name} joint="{slider}" kp="{gear}"/>',
    "velocity": '<velocity {name} joint="{slider}" kv="{gear}"/>',
    "damper": '<damper {name} joint="{slider}" kv="1" ctrlrange="0 1"/>',
    "none": "",
}


DEFECTS = ("axis", "ref", "mass", "actuator", "gear", "force range")
"""What a generated model may get wrong, one at a time; half the models get none."""


@st.composite
def cartpoles(draw) -> str:
    defect = draw(st.sampled_from([None] * len(DEFECTS) + list(DEFECTS)))
    degrees, named, first, limited = (draw(st.booleans()) for _ in range(4))
    flip = draw(st.sampled_from([1, -1]))
    slide_axis = draw(st.sampled_from(["1 0 0", "-1 0 0", "0 1 0"]) if defect != "axis" else
                      st.sampled_from(["1 0 1", "0 0 1"]))
    hinge_axis = {"1 0 0": f"0 {flip} 0", "-1 0 0": f"0 {flip} 0", "0 1 0": f"{flip} 0 0"}.get(slide_axis, "0 1 0")
    ref_s, ref_h = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
    if defect == "ref":
        ref_s = draw(st.sampled_from([math.nan, math.inf, 1e12]))
    span = draw(st.floats(0.1, 3))
    lo_r, hi_r = (ref_h - span, ref_h + span) if limited else (0, 0)
    unit = 180 / math.pi if degrees else 1.0
    kind = draw(st.sampled_from(["motor", "general", "forcerange"] if defect != "actuator" else
                                ["position", "velocity", "damper", "none"]))
    gear = draw(st.floats(0.1, 10)) * flip if defect != "gear" else draw(st.sampled_from([0.0, 1e300]))
    lo, hi = (draw(st.floats(-200, -0.5)), draw(st.floats(0.5, 200))) if defect != "force range" else \
        sorted(draw(st.tuples(st.floats(0, 200), st.floats(0, 200))))
    mass = draw(st.floats(0.01, 10)) if defect != "mass" else draw(st.sampled_from([0.0, -1.0]))
    damping, armature = draw(st.floats(0, 2)), draw(st.floats(0, 1))
    hname = 'name="pivot"' if named else ""
    aname = 'name="drive"' if named else ""
    extra = ('<body name="flag" pos="3 0 0"><joint name="flap" type="hinge" axis="0 0 1"/>'
             '<geom size="0.05" pos="0 0.1 0"/></body>') if first else ""
    actuator = ACTUATORS[kind].format(name=aname, slider="track", gear=repr(gear), lo=repr(lo), hi=repr(hi))
    return f"""<mujoco><compiler angle="{'degree' if degrees else 'radian'}"/>
<option timestep="0.002" gravity="0 0 -9.81"/>
<worldbody>{extra}
 <body name="cart" pos="0 0 0.1"><joint name="track" type="slide" axis="{slide_axis}"
   ref="{ref_s!r}" damping="{damping!r}" armature="{armature!r}"/>
  <geom type="box" size="0.1 0.1 0.05" mass="1"/>
  <body name="pole"><joint {hname} type="hinge" axis="{hinge_axis}" ref="{ref_h * unit!r}"
    limited="{'true' if limited else 'false'}" range="{lo_r * unit!r} {hi_r * unit!r}"/>
   <geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.02" mass="{mass!r}"/>
  </body>
 </body>
</worldbody>
<actuator>{actuator}</actuator>
</mujoco>"""


@settings(max_examples=_examples(150), deadline=None, derandomize=SCALE == 1, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(xml=cartpoles())
def test_generated_models_keep_the_contract_and_validate(xml):
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        model = folder / "model.xml"
        model.write_text(xml)
        out = folder / "v.json"
        status, err = _check(["validate", str(model), "--json", str(out)], [out, model], folder)
        if status == 0:  # an accepted model: the analytic model is MuJoCo's
            report = json.loads(out.read_text())
            assert report["max_rel_diff_A"] < 1e-5 and report["max_rel_diff_B"] < 1e-5, (xml, report)
            out.unlink()
        run = folder / "s.json"
        status, err = _check(["run", str(model), "--controller", "lqr", "--theta0-deg", "1", "--duration-s", "0.3",
                              "--quiet", "--json", str(run)], [run, model], folder)
        if status == 0:
            assert os.path.getsize(run) > 0
