"""The CLI's contract, property-based (Hypothesis): generated options and generated MJCF models.

Whatever the input, every command ends with exit status 0, 1 or 2 and never a traceback; a
failed command leaves no output file; nothing but the named outputs appears or changes in the
folder. Generated MJCF models carry the verdict they must get: accepted (and then the analytic
linear model agrees with MuJoCo's to 1e-6), or refused in one line naming the feature; so a build
that refuses every model fails, and so does one that accepts every model. A fixed seed and bounded
example counts keep it near 50 s on 2 cores; ``benchmarks/contract_soak.py`` runs 20 times as many
(INVPEND_CONTRACT_SCALE).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import tempfile
import warnings
from pathlib import Path

import mujoco
from conftest import tree
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_mjcf_policy import documented_values

from invpend_mj.app.cli import main
from invpend_mj.io import mcapread
from invpend_mj.model import mjcf_table
from invpend_mj.model.mjcf_rules import HARMLESS, REFUSED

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


# --- generated MJCF models, each with the verdict it must get --------------------------------------------------
#
# A model is a cart-pendulum drawn over axes, angle units, names, refs, ranges, gears, masses, damping and
# armature, with at most one thing that decides its verdict: a defect of the cart-pendulum itself, or an entry of
# the MJCF policy's table (invpend_mj.model.mjcf_policy) at a value it refuses (the verdict: refused, naming the
# attribute and value) or one it takes as harmless (accepted, the analytic model within 1e-6 of MuJoCo's). The
# values come from the XML reference's documented types and defaults, kept where MuJoCo itself compiles them.

TEMPLATE = """<mujoco><compiler angle="{unit}" {compiler}/>
<option gravity="0 0 -9.81" {option}><flag {flag}/></option>
<size {size}/><statistic {statistic}/><visual><global {visual_global}/></visual>
<worldbody>{extra}
 <body name="cart" pos="0 0 0.1"><joint name="track" type="slide" axis="{slide_axis}"
   ref="{ref_s!r}" damping="{damping!r}" armature="{armature!r}"/>
  <geom type="box" size="0.1 0.1 0.05" mass="1" contype="0" conaffinity="0"/>
  <body name="pole" {pole}><joint {hname} type="hinge" axis="{hinge_axis}" ref="{ref_h!r}" {limits} {hinge}/>
   <geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.02" mass="{mass!r}" contype="0" conaffinity="0" {pole_geom}/>
   <site name="tip" pos="0 0 0.6" {site}/>
  </body>
 </body>
</worldbody>
<actuator>{actuator}</actuator>{sections}
</mujoco>"""
SLOTS = {"compiler": "compiler", "option": "option", "option/flag": "flag", "size": "size", "statistic": "statistic",
         "visual/global": "visual_global", "body": "pole", "body/joint": "hinge", "body/geom": "pole_geom",
         "body/site": "site", "actuator/motor": "drive", "tendon/fixed": "tendon", "sensor/jointpos": "sensor"}
"""Where an entry of each element goes: a slot of TEMPLATE (or the drive, a tendon, a sensor: SECTIONS)."""
SECTIONS = {"tendon": '<tendon><fixed name="t" {}><joint joint="track" coef="1"/></fixed></tendon>',
            "sensor": '<sensor><jointpos name="s" joint="track" {}/></sensor>'}
TAKEN = {"compiler": {"angle"}, "option": {"gravity"}, "body": {"name"},
         "body/joint": {"name", "type", "axis", "ref", "limited", "range"},
         "body/geom": {"type", "fromto", "size", "mass", "contype", "conaffinity"}, "body/site": {"name", "pos"},
         "actuator/motor": {"name", "joint", "gear", "ctrlrange", "forcerange", "gainprm", "ctrllimited",
                            "forcelimited", "class"},
         "tendon/fixed": {"name"}, "sensor/jointpos": {"name", "joint"}}
"""Attributes the template sets itself (an entry there would repeat one, or take the drive apart)."""
DOCUMENTED = {"actuator/motor": "actuator/general", "tendon/fixed": "tendon/spatial", "sensor/jointpos": "sensor/touch"}
COMPANIONS = {"delay": ' nsample="10"'}
"""What MuJoCo needs beside an attribute to compile it (a delay its history buffer)."""
ELEMENTS = [  # refused whole: (its section, the words that name it)
    ('<equality><weld body1="pole"/></equality>', "<weld>"),
    ('<equality><connect body1="pole" anchor="0 0 0.6"/></equality>', "<connect>"),
    ('<equality><joint joint1="track"/></equality>', "<joint> (in <equality>)"),
    ('<actuator><muscle joint="track"/></actuator>', "<muscle>"),
    ('<actuator><pid joint="track" kp="1"/></actuator>', "has 2 controls"),
    ('<keyframe><key name="hover" ctrl="1"/></keyframe>', "not at rest at its operating point (keyframe 'hover'"),
]


def _typed(doc: str | None) -> tuple[list[str], str | None, int, bool]:
    """Return (enum values, default, arity, integer) of a documented value (``real(3), "0 0 0"``)."""
    if not doc:
        return [], None, 1, False
    enum = re.match(r"\[([^\]]*)\]", doc)
    default = re.search(r'"([^"]*)"', doc)
    arity = re.match(r"(?:real|int)\((\d+)\)", doc)
    return ([v.strip() for v in enum.group(1).split(",")] if enum else [], default.group(1) if default else None,
            int(arity.group(1)) if arity else 1, doc.startswith("int"))


def _harmless_values(doc: str | None) -> list[str]:
    enum, default, arity, integer = _typed(doc)
    if enum:
        return enum
    try:
        numbers = [float(v) for v in (default or "").split()]
    except ValueError:
        return []
    if not numbers or len(numbers) != arity:
        return []
    other = [int(v) + 1 if integer else (v * 1.5 if v else 0.1) for v in numbers]
    return [" ".join(map(str, numbers)), " ".join(map(str, other))]


def _refused_values(rule, doc: str | None) -> list[str]:
    enum, default, arity, _ = _typed(doc)
    if rule.verdict == REFUSED:
        return [default] if default else []
    if isinstance(rule.accept, tuple):
        return [v for v in enum if v not in rule.accept]
    return {"zero": [" ".join(["0.5"] + ["0"] * (arity - 1))], "step": ["0", "-0.001", "1e-300"], "one": ["2"]}.get(
        rule.accept, [])


def _text(attribute: str, value: str) -> str:
    return f'{attribute}="{value}"' + COMPANIONS.get(attribute, "")


def _render(draw_params: dict, slot: str = "", text: str = "", section: str = "") -> str:
    slots = {name: "" for name in set(SLOTS.values()) - {"drive", "tendon", "sensor"}}
    sections = section
    if slot in SECTIONS:
        sections += SECTIONS[slot].format(text)
    elif slot:
        slots[slot] = text
    if "timestep" not in slots["option"]:
        slots["option"] += ' timestep="0.002"'
    actuator = draw_params["actuator"].replace("/>", f" {text}/>") if slot == "drive" else draw_params["actuator"]
    return TEMPLATE.format(**{**draw_params, **slots, "actuator": actuator, "sections": sections})


PLAIN = dict(unit="radian", extra="", slide_axis="1 0 0", ref_s=0.0, damping=0.0, armature=0.0, hname='name="pivot"',
             hinge_axis="0 1 0", ref_h=0.0, limits="", mass=0.5,
             actuator='<motor name="drive" joint="track" gear="1" ctrlrange="-10 10"/>')


def _compiles(xml: str) -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            mujoco.MjModel.from_xml_string(xml)
    except Exception:
        return False
    return True


def _entries() -> tuple[list[tuple[str, str, str]], list[tuple[str, str, str]]]:
    """Return the (slot, attribute, value) the table takes as harmless, and those it refuses, that MuJoCo compiles."""
    values = documented_values()
    harmless, refused = [], []
    for key, attribute, rule in mjcf_table.entries():
        if not attribute or key not in SLOTS or attribute in TAKEN.get(key, ()):
            continue
        doc = values.get((key, attribute)) or values.get((DOCUMENTED.get(key, key), attribute))
        for value in _refused_values(rule, doc):
            refused.append((SLOTS[key], attribute, value))
        if rule.verdict == HARMLESS:
            harmless += [(SLOTS[key], attribute, v) for v in _harmless_values(doc) if rule.accepts(v)]
    keep = [e for e in harmless + refused if _compiles(_render(PLAIN, e[0], _text(e[1], e[2])))]
    return [e for e in harmless if e in keep], [e for e in refused if e in keep]


HARMLESS_ENTRIES, REFUSED_ENTRIES = _entries()

ACTUATORS = {
    "motor": '<motor {name} joint="track" gear="{gear}" ctrlrange="{lo} {hi}"/>',
    "general": '<general {name} joint="track" gainprm="{gear}" ctrlrange="{lo} {hi}"/>',
    "forcerange": '<motor {name} joint="track" gear="{gear}" ctrlrange="{lo} {hi}" forcerange="{lo} {hi}"/>',
    "position": '<position {name} joint="track" kp="{gear}"/>',
    "velocity": '<velocity {name} joint="track" kv="{gear}"/>',
    "damper": '<damper {name} joint="track" kv="1" ctrlrange="0 1"/>',
}
DEFECTS = {  # a defect of the cart-pendulum: what the one line must say
    "axis": "is not horizontal", "ref": "ref", "mass": "mass", "actuator": "actuator", "gear": "gear",
    "force range": "can put only",
}


@st.composite
def cartpoles(draw) -> tuple[str, str | None]:
    """Draw (MJCF text, None for a model validate accepts, else the words its one-line refusal must hold)."""
    kind = draw(st.sampled_from(["plain"] * 4 + ["defect", "harmless", "harmless", "refused", "refused", "element"]))
    defect = draw(st.sampled_from(sorted(DEFECTS))) if kind == "defect" else None
    degrees, named, extra, limited = (draw(st.booleans()) for _ in range(4))
    flip = draw(st.sampled_from([1, -1]))
    slide_axis = draw(st.sampled_from(["1 0 0", "-1 0 0", "0 1 0"]) if defect != "axis" else
                      st.sampled_from(["1 0 1", "0 0 1"]))
    hinge_axis = {"1 0 0": f"0 {flip} 0", "-1 0 0": f"0 {flip} 0", "0 1 0": f"{flip} 0 0"}.get(slide_axis, "0 1 0")
    ref_s, ref_h = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
    if defect == "ref":
        ref_s = draw(st.sampled_from([math.nan, math.inf, 1e12]))
    span = draw(st.floats(0.1, 3))
    unit = 180 / math.pi if degrees else 1.0
    actuator_kind = draw(st.sampled_from(["motor", "general", "forcerange"] if defect != "actuator" else
                                         ["position", "velocity", "damper"]))
    gear = draw(st.floats(0.1, 10)) * flip if defect != "gear" else 0.0
    lo, hi = (draw(st.floats(-200, -0.5)), draw(st.floats(0.5, 200))) if defect != "force range" else \
        sorted(draw(st.tuples(st.floats(0, 200), st.floats(0, 200))))
    mass = draw(st.floats(0.01, 10)) if defect != "mass" else draw(st.sampled_from([0.0, -1.0]))
    params = dict(
        unit="degree" if degrees else "radian", slide_axis=slide_axis, hinge_axis=hinge_axis, ref_s=ref_s,
        ref_h=ref_h * unit, damping=draw(st.floats(0, 2)), armature=draw(st.floats(0, 1)), mass=mass,
        hname='name="pivot"' if named else "",
        limits=f'limited="true" range="{(ref_h - span) * unit!r} {(ref_h + span) * unit!r}"' if limited else "",
        extra=('<body name="flag" pos="3 0 0"><joint name="flap" type="hinge" axis="0 0 1"/>'
               '<geom size="0.05" pos="0 0.1 0"/></body>') if extra else "",
        actuator=ACTUATORS[actuator_kind].format(name='name="drive"' if named else "", gear=repr(gear), lo=repr(lo),
                                                 hi=repr(hi)),
    )
    if kind in ("harmless", "refused"):
        slot, attribute, value = draw(st.sampled_from(HARMLESS_ENTRIES if kind == "harmless" else REFUSED_ENTRIES))
        return _render(params, slot, _text(attribute, value)), None if kind == "harmless" else \
            f'{attribute}="{value}": refused'
    if kind == "element":
        section, words = draw(st.sampled_from(ELEMENTS))
        return _render(params, section=section), words
    return _render(params), None if defect is None else DEFECTS[defect]


@settings(max_examples=_examples(150), deadline=None, derandomize=SCALE == 1, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(model=cartpoles())
def test_generated_models_get_their_verdict_and_keep_the_contract(model):
    xml, refusal = model
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        path = folder / "model.xml"
        path.write_text(xml)
        out = folder / "v.json"
        status, err = _check(["validate", str(path), "--json", str(out)], [out, path], folder)
        event("refused" if refusal else "accepted")
        if refusal is not None:  # refused in one line naming the feature
            lines = err.strip().splitlines()
            assert status == 2 and len(lines) == 1 and refusal in lines[0] and str(path) in lines[0], (xml, err)
            return
        assert status == 0, (xml, err)  # accepted, and the analytic model is MuJoCo's
        report = json.loads(out.read_text())
        assert report["max_rel_diff_A"] < 1e-6 and report["max_rel_diff_B"] < 1e-6, (xml, report)
