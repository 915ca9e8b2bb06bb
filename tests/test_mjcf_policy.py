"""Default-deny for MJCF (invpend_mj.model.mjcf_policy): the table covers MuJoCo's whole XML reference, every honoured
entry is honoured (the analytic model within 1e-6 of MuJoCo's with it), and what the analytic model lacks is
refused in one line naming it, before anything runs or is written.

The XML reference is the one that ships in the installed wheel (mujoco/doc/XMLreference.rst), so a MuJoCo that
adds an attribute fails the coverage test until someone decides it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import KATUPITIYA_XML, in_process, tree

from invpend_mj.errors import ModelError
from invpend_mj.linear import analytic, linearize, validate
from invpend_mj.linear.crosscheck import max_rel_diff
from invpend_mj.model import bundled, extract, mjcf_policy, mjcf_table
from invpend_mj.model.mjcf_rules import HARMLESS, HONOURED, REFUSED
from invpend_mj.model.mjcf_table import TABLE
from invpend_mj.model.plant import load_plant

REFERENCE = Path(mujoco.__file__).parent / "doc" / "XMLreference.rst"
TESTS = Path(__file__).parent
UNLABELLED = {"include": {"file"}}
"""Attributes the reference documents without a label of their own."""
ALIASES = {"frame": "body/frame", "plugin/config": "instance/config"}
"""Reference sections whose labels differ from the element's place in a file (the meta-element ``frame`` is
documented as body/frame's attributes; ``config`` sits under ``instance``)."""


def reference() -> dict[str, set[str]]:
    """Return {element: its attributes} from the XML reference's labels (``.. _body-joint-damping:``): an element is a
    label followed by its heading (``**joint**``), an attribute a label that extends an element's."""
    lines = REFERENCE.read_text().splitlines()
    labels, elements, pending = [], set(), []
    for line in lines:
        m = re.match(r"^\.\. _([\w-]+):\s*$", line)
        if m:
            pending.append(m.group(1))
            labels.append(m.group(1))
            continue
        if not line.strip():
            continue
        heading = re.search(r"\*\*(?:\(world\))?([\w-]+)\*\*", line)
        if heading and "|" in line:
            elements.update(p for p in pending if p.split("-")[-1] == heading.group(1))
        pending = []
    out: dict[str, set[str]] = {e: set() for e in elements}
    for label in labels:
        owners = [e for e in elements if label.startswith(e + "-")]
        if label not in elements and owners:
            out[max(owners, key=len)].add(label[len(max(owners, key=len)) + 1 :])
    found: dict[str, set[str]] = {}
    for k, v in out.items():
        key = ALIASES.get(k.replace("-", "/"), k.replace("-", "/"))
        found[key] = found.get(key, set()) | v | UNLABELLED.get(key, set())
    return found


def documented_values() -> dict[tuple[str, str], str]:
    """Return {(element, attribute): its ``:at-val:`` text} (``real(3), "0 0 -9.81"``, ``[disable, enable],
    "enable"``) for the attributes the reference documents with a value line."""
    out, pending = {}, []
    for line in REFERENCE.read_text().splitlines():
        m = re.match(r"^\.\. _([\w-]+):\s*$", line)
        if m:
            pending.append(m.group(1))
            continue
        if line.startswith(":at:"):
            head, _, value = line.partition(":at-val:`")
            for attribute in re.findall(r":at:`([^`]+)`", head):
                for label in pending:
                    if label.endswith("-" + attribute):
                        element = label[: -len(attribute) - 1].replace("-", "/")
                        out[ALIASES.get(element, element), attribute] = value.rstrip("`")
        if line.strip():
            pending = []
    return out


def test_every_element_and_attribute_of_mujocos_xml_reference_is_on_exactly_one_list():
    ref = reference()
    assert len(ref) > 150 and sum(map(len, ref.values())) > 1500  # the parser read the reference
    missing = []
    for element, attributes in ref.items():
        kind, _, tag = element.partition("/")
        key = mjcf_table.DEFAULTS.get(tag, f"default/{tag}") if kind == "default" and tag else element
        if key not in TABLE:
            missing.append(element)
            continue
        missing += [f"{element} {a}" for a in sorted(attributes) if mjcf_table.rule_of(key, a) is None]
    assert not missing, f"on no list of invpend_mj.model.mjcf_policy: {missing}"
    # and the table holds nothing the reference does not (no misspelt entry stands in for a real one)
    known = set().union(*ref.values())
    invented = [f"{key} {a}" for key, element in TABLE.items() for a in element.attributes if a not in known]
    invented += [key for key in TABLE if key not in ref]
    assert not invented, invented
    for key, attribute, rule in mjcf_table.entries():
        assert rule.verdict in (HONOURED, HARMLESS, REFUSED) and rule.reason, (key, attribute)
        assert (rule.accept is None) == (not rule.otherwise), (key, attribute)


# --- honoured: each entry with a model that uses it, the analytic model against MuJoCo's ------------------------

RICH = (
    KATUPITIYA_XML.read_text()
    .replace('inertiafromgeom="false"', 'inertiafromgeom="auto"')
    .replace(
        '<inertial pos="0 0 0.5" mass="0.1" diaginertia="1e-10 1e-10 1e-10"/>',
        '<inertial pos="0 0 0.5" mass="0.1" diaginertia="1e-4 2e-4 3e-4"/>'
        '<frame name="f"><body name="lump" pos="0 0 0.3">'
        '<geom name="lump" type="mesh" mesh="lump" density="100" group="0"/></body></frame>',
    )
    .replace("<asset>", '<asset><mesh name="lump" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>')
)
"""Doc 002's model with a rigid lump (a mesh geom, in a frame) on the pole whose mass comes from its geometry."""

LUMP_GEOM = '<geom name="lump" type="mesh" mesh="lump" density="100" group="0"/>'
LUMP_BODY = '<body name="lump" pos="0 0 0.3">'
POLE_INERTIAL = '<inertial pos="0 0 0.5" mass="0.1" diaginertia="1e-4 2e-4 3e-4"/>'
MESH = '<mesh name="lump" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>'
HINGE = '<joint name="hinge" type="hinge" axis="0 1 0"'
SLIDER = '<joint name="slider" type="slide" axis="1 0 0"/>'
MOTOR = '<motor name="force" joint="slider" gear="1" ctrlrange="-100 100"/>'
OPTION = '<option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">'
COMPILER = '<compiler angle="radian" inertiafromgeom="auto"/>'
FRAME = '<frame name="f">'
TETRA = "o lump\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


NOT_FORCE = "tests/test_mjcf_features.py::test_actuators_that_are_not_force_actuators_are_refused_by_name"


def _edit(old: str, new: str) -> tuple[tuple[str, str], ...]:
    return ((old, new),)


def _attr(element: str, text: str) -> tuple[tuple[str, str], ...]:
    """Add ``text`` to the first element of RICH that starts as ``element``."""
    end = element.removesuffix("/>").removesuffix(">")
    return ((end, f"{end} {text}"),)


CASES: dict[str, tuple[tuple[str, str], ...] | str] = {
    # joints
    "body/joint type": "tests/test_mjcf_policy.py::test_a_joint_that_is_no_pendulums_hinge_is_named",
    "body/joint pos": _attr(HINGE, 'pos="0 0 0.02"'),
    "body/joint axis": _edit(HINGE, '<joint name="hinge" type="hinge" axis="0 -1 0"'),
    "body/joint range": _edit('range="-1.5707963267948966 1.5707963267948966"', 'range="-1 1.2"'),
    "body/joint limited": _attr(HINGE, 'limited="false"'),
    "body/joint ref": _attr(HINGE, 'ref="0.3"'),
    "body/joint margin": "tests/test_mjcf_policy.py::test_a_hinge_falls_before_its_limit_acts_within_its_margin",
    "body/joint armature": _attr(SLIDER, 'armature="0.4"'),
    "body/joint damping": _attr(HINGE, 'damping="0.02"'),
    "body/joint actuatorfrcrange": _attr(SLIDER, 'actuatorfrcrange="-30 30"'),
    "body/joint actuatorfrclimited": _attr(SLIDER, 'actuatorfrcrange="-30 30" actuatorfrclimited="true"'),
    # the lump's geom, body and frame
    "body/geom type": _edit(LUMP_GEOM, '<geom name="lump" type="box" size="0.05 0.02 0.03" density="100"/>'),
    "body/geom size": _edit(LUMP_GEOM, '<geom name="lump" type="sphere" size="0.04" density="100"/>'),
    "body/geom fromto": _edit(LUMP_GEOM, '<geom name="lump" type="capsule" fromto="0 0 0 0.05 0 0.1" size="0.02"/>'),
    "body/geom mass": _attr(LUMP_GEOM, 'mass="0.03"'),
    "body/geom density": _edit('density="100"', 'density="250"'),
    "body/geom shellinertia": _edit(
        LUMP_GEOM, '<geom name="lump" type="box" size="0.05 0.02 0.03" shellinertia="true"/>'
    ),
    "body/geom mesh": _edit(MESH, MESH + '<mesh name="big" vertex="0 0 0  0.2 0 0  0 0.2 0  0 0 0.2"/>')
    + _edit('mesh="lump"', 'mesh="big"'),
    "body/geom fitscale": ((LUMP_GEOM, LUMP_GEOM.replace('type="mesh"', 'type="box"')),)
    + _attr(LUMP_GEOM.replace('type="mesh"', 'type="box"'), 'fitscale="1.5"'),
    **{
        f"body/geom {a}": _attr(LUMP_GEOM, v)
        for a, v in (
            ("pos", 'pos="0.02 0 0.01"'),
            ("quat", 'quat="0.9 0.1 0.3 0"'),
            ("axisangle", 'axisangle="0 1 0 0.5"'),
            ("xyaxes", 'xyaxes="0 1 0 -1 0 0"'),
            ("zaxis", 'zaxis="1 0 1"'),
            ("euler", 'euler="0.3 0.2 0.1"'),
        )
    },
    **{
        f"body {a}": _attr(LUMP_BODY, v)
        for a, v in (
            ("quat", 'quat="0.9 0.1 0.3 0"'),
            ("axisangle", 'axisangle="0 1 0 0.5"'),
            ("xyaxes", 'xyaxes="0 1 0 -1 0 0"'),
            ("zaxis", 'zaxis="1 0 1"'),
            ("euler", 'euler="0.3 0.2 0.1"'),
        )
    },
    **{
        f"body/frame {a}": _attr(FRAME, v)
        for a, v in (
            ("pos", 'pos="0 0 0.1"'),
            ("quat", 'quat="0.9 0.1 0.3 0"'),
            ("axisangle", 'axisangle="0 1 0 0.5"'),
            ("xyaxes", 'xyaxes="0 1 0 -1 0 0"'),
            ("zaxis", 'zaxis="1 0 1"'),
            ("euler", 'euler="0.3 0.2 0.1"'),
        )
    },
    "body pos": _edit(LUMP_BODY, '<body name="lump" pos="0.01 0 0.2">'),
    # the pole's inertial
    **{
        f"body/inertial {a}": _attr(POLE_INERTIAL, v)
        for a, v in (
            ("quat", 'quat="0.9 0.1 0.3 0"'),
            ("axisangle", 'axisangle="1 0 0 0.5"'),
            ("xyaxes", 'xyaxes="0 1 0 -1 0 0"'),
            ("zaxis", 'zaxis="1 0 1"'),
            ("euler", 'euler="0.3 0.2 0.1"'),
        )
    },
    "body/inertial pos": _edit(POLE_INERTIAL, POLE_INERTIAL.replace('pos="0 0 0.5"', 'pos="0 0 0.45"')),
    "body/inertial mass": _edit(POLE_INERTIAL, POLE_INERTIAL.replace('mass="0.1"', 'mass="0.15"')),
    "body/inertial diaginertia": _edit(POLE_INERTIAL, POLE_INERTIAL.replace("1e-4 2e-4 3e-4", "2e-3 3e-3 4e-3")),
    "body/inertial fullinertia": _edit(
        POLE_INERTIAL, '<inertial pos="0 0 0.5" mass="0.1" fullinertia="3e-3 2e-3 2e-3 1e-4 2e-4 3e-4"/>'
    ),
    # the compiler
    "compiler boundmass": _attr(COMPILER, 'boundmass="0.05"'),
    "compiler boundinertia": _attr(COMPILER, 'boundinertia="1e-3"'),
    "compiler balanceinertia": _attr(COMPILER, 'balanceinertia="true"') + _edit("1e-4 2e-4 3e-4", "1e-4 2e-4 5e-4"),
    "compiler angle": _edit('angle="radian"', 'angle="degree"')
    + _edit('range="-1.5707963267948966 1.5707963267948966"', 'range="-90 90"')
    + _attr(LUMP_BODY, 'euler="20 10 0"'),
    "compiler fitaabb": _attr(COMPILER, 'fitaabb="true"')
    + ((LUMP_GEOM, LUMP_GEOM.replace('type="mesh"', 'type="box"')),),
    "compiler eulerseq": _attr(COMPILER, 'eulerseq="XYZ"') + _attr(LUMP_BODY, 'euler="0.3 0.2 0.1"'),
    "compiler inertiafromgeom": _edit('inertiafromgeom="auto"', 'inertiafromgeom="true"'),
    "compiler inertiagrouprange": _attr(COMPILER, 'inertiagrouprange="0 2"') + _edit('group="0"', 'group="3"'),
    # options
    "option timestep": _edit('timestep="0.001"', 'timestep="0.004"'),
    "option integrator": _edit('integrator="RK4"', 'integrator="implicitfast"'),
    "option gravity": _edit('gravity="0 0 -9.81"', 'gravity="0 0 -3.7"'),
    "option/flag eulerdamp": _edit('integrator="RK4"', 'integrator="Euler"')
    + _attr(SLIDER, 'damping="2"')
    + _edit('<flag contact="disable"/>', '<flag contact="disable" eulerdamp="disable"/>'),
    # the lump's mesh
    "asset/mesh file": "mesh file",
    "asset/mesh scale": _attr(MESH, 'scale="2 1 1.5"'),
    "asset/mesh inertia": _attr(MESH, 'inertia="shell"'),
    "asset/mesh vertex": _edit('0 0 0.1"', '0 0 0.25"'),
    "asset/mesh face": _attr(MESH, 'face="0 2 1  0 1 3  0 3 2  1 2 3"') + _edit('0 0 0.1"', '0.05 0.05 0.2"'),
    "asset/mesh refpos": _attr(MESH, 'refpos="0.01 0.02 -0.03"'),
    "asset/mesh refquat": _attr(MESH, 'refquat="0.9 0.1 0.3 0"'),
    "asset/mesh builtin": _edit(MESH, '<mesh name="lump" builtin="sphere" params="1" scale="0.05 0.05 0.05"/>'),
    "asset/mesh params": _edit(MESH, '<mesh name="lump" builtin="sphere" params="2" scale="0.05 0.05 0.05"/>'),
    # the cart's drive: B is probed through its ctrl
    "actuator/* gear": _edit(MOTOR, MOTOR.replace('gear="1"', 'gear="2.5"')),
    "actuator/* gainprm": _edit(MOTOR, '<general name="force" joint="slider" gainprm="4" ctrlrange="-25 25"/>'),
    "actuator/* ctrlrange": _edit(MOTOR, MOTOR.replace('ctrlrange="-100 100"', 'ctrlrange="-0.4 0.3"')),
    "actuator/* ctrllimited": _edit(
        MOTOR, MOTOR.replace('ctrlrange="-100 100"', 'ctrlrange="-0.4 0.3" ctrllimited="true"')
    ),
    "actuator/* forcerange": _edit(MOTOR, MOTOR.replace("/>", ' forcerange="-0.5 0.2"/>')),
    "actuator/* forcelimited": _edit(MOTOR, MOTOR.replace("/>", ' forcerange="-0.5 0.2" forcelimited="true"/>')),
    "actuator/* joint": "tests/test_mjcf_features.py::test_the_force_limit_is_the_tightest_of_the_models_limits",
    **{
        f"actuator/* {a}": NOT_FORCE
        for a in "actlimited actrange actdim dyntype gaintype biastype dynprm biasprm velrange ffrange inheritrange "
        "input actearly kp kv dampratio timeconst ki imax slewmax posrange".split()
    },
    "actuator/* site": "tests/test_linear_models.py::test_bundled_analytic_matches_mujoco",
    "actuator/* plugin": "tests/test_nozzle.py::test_plugin_rate_limiter_gives_the_same_nozzle_trajectory",
    "actuator/* instance": "tests/test_nozzle.py::test_plugin_rate_limiter_gives_the_same_nozzle_trajectory",
    "instance/config key": "tests/test_nozzle.py::test_plugin_rate_limiter_gives_the_same_nozzle_trajectory",
    "instance/config value": "tests/test_nozzle.py::test_plugin_rate_limiter_gives_the_same_nozzle_trajectory",
    **{
        f"keyframe/key {a}": "tests/test_linear_models.py::test_bundled_analytic_matches_mujoco"
        for a in "name time qpos qvel act ctrl mpos mquat plastic".split()
    },
}
"""Each honoured (element, attribute): RICH's edits that use it, or the test elsewhere that holds it."""


def _honoured() -> set[str]:
    return {
        f"{'actuator/*' if key.startswith('actuator/') else key} {attribute}"
        for key, attribute, rule in mjcf_table.entries()
        if attribute and rule.verdict == HONOURED
    }


def test_every_honoured_entry_has_its_test():
    assert set(CASES) == _honoured()
    for case in CASES.values():
        if isinstance(case, str) and "::" in case:
            file, name = case.split("::")
            assert f"def {name}(" in (TESTS.parent / file).read_text(), case


def _fingerprint(m: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {
        a: np.array(getattr(m, a)) for a in dir(m) if not a.startswith("_") and isinstance(getattr(m, a), np.ndarray)
    }
    out.update({f"opt.{a}": np.array(getattr(m.opt, a)) for a in ("timestep", "integrator", "gravity", "disableflags")})
    return out


def _differs(a: dict, b: dict) -> bool:
    return any(k not in b or a[k].shape != b[k].shape or not np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("case", sorted(k for k, v in CASES.items() if not isinstance(v, str) or v == "mesh file"))
def test_an_honoured_entry_is_in_the_analytic_model_as_mujoco_runs_it(case, tmp_path):
    (tmp_path / "lump.obj").write_text(TETRA)
    text = RICH
    edits = _edit(MESH, '<mesh name="lump" file="lump.obj"/>') if CASES[case] == "mesh file" else CASES[case]
    for old, new in edits:
        assert old in text, (case, old)
        text = text.replace(old, new, 1)
    base, path = tmp_path / "base.xml", tmp_path / "model.xml"
    base.write_text(RICH)
    path.write_text(text)
    mjcf_policy.check_file(path)  # accepted
    assert _differs(_fingerprint(bundled.load_model(str(path))), _fingerprint(bundled.load_model(str(base)))), case
    report = validate.report(str(path))
    assert report.max_rel_diff_A < 1e-6 and report.max_rel_diff_B < 1e-6, (
        case,
        report.max_rel_diff_A,
        report.max_rel_diff_B,
    )


# --- refused: the issue's examples, each in one line naming its cause, before anything runs or is written ---------

FLAG = '<flag contact="disable"/>'
REFUSED_EXAMPLES = {
    "actuation": ((FLAG, '<flag contact="disable" actuation="disable"/>'), 'actuation="disable"'),
    "clampctrl": ((FLAG, '<flag contact="disable" clampctrl="disable"/>'), 'clampctrl="disable"'),
    "gravity": ((FLAG, '<flag contact="disable" gravity="disable"/>'), 'gravity="disable"'),
    "damper": ((FLAG, '<flag contact="disable" damper="disable"/>'), 'damper="disable"'),
    "weld": (("</worldbody>", '</worldbody><equality><weld body1="pole"/></equality>'), "<weld>"),
    "tendon stiffness": (
        ("</worldbody>", '</worldbody><tendon><fixed stiffness="3"><joint joint="hinge" coef="1"/></fixed></tendon>'),
        'stiffness="3"',
    ),
    "tendon damping": (
        ("</worldbody>", '</worldbody><tendon><fixed damping="0.5"><joint joint="slider" coef="1"/></fixed></tendon>'),
        'damping="0.5"',
    ),
    "viscosity": (('gravity="0 0 -9.81"', 'gravity="0 0 -9.81" viscosity="0.1"'), 'viscosity="0.1"'),
    "wind": (('gravity="0 0 -9.81"', 'gravity="0 0 -9.81" wind="2 0 0" density="1.2"'), 'wind="2 0 0"'),
    "delay": ((MOTOR, MOTOR.replace("/>", ' delay="0.01" nsample="20"/>')), 'delay="0.01"'),
    "timestep 0": (('timestep="0.001"', 'timestep="0"'), 'timestep="0"'),
    "timestep negative": (('timestep="0.001"', 'timestep="-0.001"'), 'timestep="-0.001"'),
    # found by trying odd files: a plugin or a two-control pid as the drive, a keyframe 'hover' (the operating point)
    # that is not at rest, a step so small no run ends
    "pid plugin drive": (
        (
            (MOTOR, '<plugin name="force" joint="slider" plugin="mujoco.pid" instance="p"/>'),
            ("<worldbody>", '<extension><plugin plugin="mujoco.pid"><instance name="p"><config key="kp" value="10"/>'
             "</instance></plugin></extension><worldbody>"),
        ),
        "actuator 'force' on the slide is a plugin actuator",
    ),
    "two-control pid drive": ((MOTOR, '<pid name="force" joint="slider" kp="10"/>'), "actuator 'force' has 2 controls"),
    "keyframe hover pushing": (("</sensor>", '</sensor><keyframe><key name="hover" ctrl="3"/></keyframe>'),
                               "not at rest at its operating point (keyframe 'hover'"),
    "keyframe hover moving": (("</sensor>", '</sensor><keyframe><key name="hover" qvel="0 0.5"/></keyframe>'),
                              "keyframe 'hover' has qvel [0.0, 0.5]"),
    "keyframe hover off x = 0": (("</sensor>", '</sensor><keyframe><key name="hover" qpos="0.5 0"/></keyframe>'),
                                 "keyframe 'hover' puts the slide joint 'slider' at qpos 0.5"),
    # a margin wider than the distance to the range: MuJoCo's limit pushes at the equilibrium
    "hinge margin": ((HINGE, HINGE + ' margin="2" limited="true"'), "joint 'hinge' margin=\"2\""),
    "timestep 1e-300": (('timestep="0.001"', 'timestep="1e-300"'), 'timestep="1e-300"'),
    "through a default class": (
        ('<geom contype="0" conaffinity="0"/>', '<geom contype="0" conaffinity="0"/><joint frictionloss="0.2"/>'),
        "<default class='main'> <joint> frictionloss=\"0.2\"",
    ),
}
COMMANDS = {  # (the words before MODEL, those after): each writes into OUT if it writes at all
    "validate": (["validate"], ["--json", "OUT/v.json"]),
    "design": (["design"], ["--controller", "lqr", "--json", "OUT/d.json"]),
    "run": (["run"], ["--controller", "lqr", "--duration-s", "0.5", "--quiet", "--json", "OUT/s.json"]),
    "sweep grid": (
        ["sweep", "grid"],
        ["--controller", "lqr", "--vary", "m_kg=0.1,0.2", "--duration-s", "0.5", "--quiet", "--out", "OUT/g.parquet"],
    ),
    "sweep roa": (
        ["sweep", "roa"],
        ["--controller", "lqr", "--duration-s", "2", "--quiet", "--json", "OUT/r.json", "--png", "OUT/r.png"],
    ),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("example", sorted(REFUSED_EXAMPLES))
def test_each_example_of_the_issue_is_refused_in_one_line_naming_its_cause(example, command, katupitiya, tmp_path):
    edit, cause = REFUSED_EXAMPLES[example]
    path = katupitiya(*edit if isinstance(edit[0], tuple) else (edit,))
    out = tmp_path / "out"
    out.mkdir()
    before, after = COMMANDS[command]
    r = in_process(*before, str(path), *[a.replace("OUT", str(out)) for a in after])
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and str(path) in err[0] and cause in err[0], (example, r.stderr)
    assert "Traceback" not in r.stderr
    assert tree(out) == {}, (example, command)  # no output, no checkpoint


def test_a_hinge_falls_before_its_limit_acts_within_its_margin(katupitiya):
    # MuJoCo's joint limit acts once the distance to the range is below the margin (XMLreference: joint margin):
    # a run's fall angle (range less margin, less 1 deg) must lie where no limit force acts yet.
    margin = 0.5
    plant = load_plant(str(katupitiya((HINGE, HINGE + f' margin="{margin}"'))))
    assert plant.theta_limit == pytest.approx(math.pi / 2 - margin, abs=1e-12)
    data = mujoco.MjData(plant.model)
    for theta, acts in ((plant.fall_limit, False), (plant.theta_limit + 1e-6, True)):
        mujoco.mj_resetData(plant.model, data)
        data.qpos[plant.qpos_thetas[0]] = theta
        mujoco.mj_forward(plant.model, data)
        assert (mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT in data.efc_type[: data.nefc]) is acts, theta


def test_a_refused_value_in_an_included_file_names_the_file_and_the_value(katupitiya, tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "medium.xml").write_text('<mujoco><option density="1.2"/></mujoco>')
    path = katupitiya(("<worldbody>", '<include file="parts/medium.xml"/><worldbody>'))
    with pytest.raises(ModelError, match=r"included parts/medium.xml.*density=\"1.2\": refused"):
        bundled.load_model(str(path))


def test_what_is_on_no_list_is_refused_by_name(tmp_path):
    # a future MuJoCo's attribute or element: MuJoCo 4.2 does not know these, so the walker is called directly
    for text, named in (
        ('<mujoco><option fluidmodel="2"/></mujoco>', 'fluidmodel="2": not on'),
        ("<mujoco><worldbody><body><spring/></body></worldbody></mujoco>", "<spring> (in <body>): not on"),
    ):
        with pytest.raises(ModelError, match=re.escape(named)):
            mjcf_policy.check_text(text, "future.xml", tmp_path)


def test_the_compiled_model_is_checked_again(katupitiya):
    # values reached without the file's text (an MjSpec edit): the second net under the walker
    spec = mujoco.MjSpec.from_file(str(katupitiya()))
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY
    with pytest.raises(ModelError, match='gravity="disable": refused'):
        bundled.compile_spec(spec, "edited")
    spec = mujoco.MjSpec.from_file(str(katupitiya()))
    spec.actuators[0].delay = 0.02
    spec.actuators[0].nsample = 30
    with pytest.raises(ModelError, match="delay"):
        bundled.compile_spec(spec, "edited")


@pytest.mark.parametrize("example", ["tendon damping", "tendon stiffness", "viscosity", "actuation", "gravity"])
def test_what_the_policy_would_miss_validate_refuses_by_its_numbers(example, katupitiya, monkeypatch):
    # a deliberately broken build whose policy accepts everything: the analytic model then differs from MuJoCo's,
    # and validate refuses rather than report the difference with exit 0
    monkeypatch.setattr(mjcf_policy, "check_file", lambda *args: None)
    monkeypatch.setattr(mjcf_policy, "check_model", lambda *args: None)
    edit, _ = REFUSED_EXAMPLES[example]
    path = katupitiya(edit)
    r = in_process("validate", str(path))
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1, (example, r.stderr)
    assert f"{path}: the analytic model differs from MuJoCo's linearisation" in err[0], err[0]
    assert "expected at most 1e-06" in err[0]


SWITCHES = [{}, {"nozzle": "ideal"}, *({"limits": v} for v in bundled.NOZZLE_LIMITS), {"rate_limiter": "plugin"}]


@pytest.mark.parametrize("switches", SWITCHES, ids=str)
def test_the_bundled_models_and_the_ecosystems_files_are_accepted_in_every_switch(switches):
    for name in ("cartpole_katupitiya", "cartpole_hamidi1973", "vectored_nozzle_aircraft_free"):
        if not switches:
            bundled.load(name)
    model, xml = bundled.load("vectored_nozzle_aircraft", **switches)
    mjcf_policy.check_text(xml, "the aircraft's MJCF", bundled.model_path("vectored_nozzle_aircraft").parent)
    mjcf_policy.check_model(model, "the aircraft")
    for path in sorted((TESTS / "data").glob("*.xml")):
        mjcf_policy.check_file(path)


def test_the_policy_table_in_models_md_is_the_modules():
    text = (TESTS.parent / "docs" / "models.md").read_text()
    assert mjcf_table.markdown() in text


# --- the input column is probed through the actuator the law drives --------------------------------------------


def test_b_is_probed_through_the_drive_so_a_drive_that_does_not_deliver_fails_validation(katupitiya):
    path = katupitiya()
    model = mujoco.MjModel.from_xml_path(str(path))
    cart = extract.find_cartpole(model, str(path))
    B = analytic.state_space(cart.params).B
    assert max_rel_diff(B, linearize.cartpole(model, cart).B) < 1e-12
    # the gain the extraction found is what the probe divides by: a misread gain shows in B
    misread = dataclasses.replace(cart, force_per_ctrl=2 * cart.force_per_ctrl)
    assert max_rel_diff(B, linearize.cartpole(model, misread).B) == pytest.approx(0.5)
    # the actuation switched off after loading (the walker refuses the file's flag): no force reaches the cart
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
    assert max_rel_diff(B, linearize.cartpole(model, cart).B) == pytest.approx(1.0)


def test_the_probe_keeps_inside_a_narrow_force_range(katupitiya):
    path = katupitiya((MOTOR, MOTOR.replace("/>", ' forcerange="-0.01 0.3"/>')))
    report = validate.report(str(path))
    assert report.force_range_N == (-0.01, 0.3) and report.max_rel_diff_B < 1e-12


# --- the messages ------------------------------------------------------------------------------------------------

BASE = """<mujoco><option timestep="0.002"/><worldbody>{outside}
 <body name="cart" pos="0 0 1"><joint name="track" type="slide" axis="1 0 0"/>{on_cart}
  <geom type="box" size="0.1 0.1 0.05" mass="1"/>
  <body name="pole">{pivot}<geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.02" mass="0.1"/>
  </body></body></worldbody>
 <actuator><motor joint="track" gear="1" ctrlrange="-10 10"/></actuator></mujoco>"""
POST = '<body name="post" pos="3 0 1"><joint name="far" type="hinge" axis="0 1 0"/><geom size="0.05"/></body>'
SPIN = '<joint name="spin" type="hinge" axis="0 1 0"/>'


@pytest.mark.parametrize("outside, on_cart, pivot, expected", [
    ("", "", '<joint name="pivot" type="ball"/>',
     "joint 'pivot' under the slide is a ball joint: the pendulum must turn on a hinge"),
    ("", "", '<joint name="pivot" type="hinge" axis="0 0 1"/>',
     "joint 'pivot' axis [0.0, 0.0, 1.0] runs through its load's centre of mass"),
    (POST, "", "", "joint 'far' is not under the slide joint 'track'"),
    ("", SPIN, "", "joint 'spin' is on the cart's own body"),
])
def test_a_joint_that_is_no_pendulums_hinge_is_named(outside, on_cart, pivot, expected, write_xml):
    path = write_xml(BASE.format(outside=outside, on_cart=on_cart, pivot=pivot))
    r = in_process("validate", str(path))
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and expected in err[0], r.stderr


def test_a_chains_joint_that_is_no_link_is_named(write_xml):
    chain = BASE.format(outside="", on_cart="", pivot='<joint name="pivot" type="hinge" axis="0 1 0"/>').replace(
        "</body></body></worldbody>",
        '<body name="top" pos="0 0 0.6"><joint name="wrist" type="ball"/><geom size="0.03" mass="0.05"/></body>'
        '<body name="link2" pos="0 0 0.6"><joint name="elbow" type="hinge" axis="0 1 0"/>'
        '<geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="0.1"/></body></body></body></worldbody>',
    )
    r = in_process("validate", str(write_xml(chain)))
    assert r.returncode == 2 and "joint 'wrist' is a ball joint: a chain's links turn on hinges" in r.stderr, r.stderr


def test_finite_difference_noise_on_a_zero_entry_is_small_against_the_matrix():
    # analytic 0 where MuJoCo's finite differences give 2e-10 beside entries of 21: a 1e-11 difference, not 9.4
    analytic_A = np.array([[0.0, 1.0], [21.0, 0.0]])
    mujoco_A = np.array([[0.0, 1.0], [21.0, 2e-10]])
    assert max_rel_diff(analytic_A, mujoco_A) == pytest.approx(2e-10 / 21)
    assert max_rel_diff(analytic_A, analytic_A * (1 + 1e-3)) == pytest.approx(1e-3)
