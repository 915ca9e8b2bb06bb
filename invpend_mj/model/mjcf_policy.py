"""Default-deny for MJCF: every element and attribute a model may hold is honoured, harmless or refused, here.

One table (invpend_mj.model.mjcf_table, its rules invpend_mj.model.mjcf_rules) names every element of MuJoCo's
XML reference and, for the elements a cart-pendulum may contain, every attribute, each on exactly one list:

* **honoured**: it changes the answer and both the analytic model and the run account for it (the analytic model
  reads it from the compiled model: model.extract, model.chain, model.actuators), with a test
  against MuJoCo (tests/test_mjcf_policy.py);
* **harmless**: it cannot change the answer (the reason says why);
* **refused**: the analytic model lacks it; a model that holds it is refused naming it.

A rule may decide per value (``accept``): ``<flag gravity="enable">`` is harmless, ``"disable"`` refused; a
medium ``density`` of 0 is harmless, any other refused; ``timestep`` is honoured when finite and > 0. An element
refused as a whole refuses all its attributes. Anything not in the table is refused by name, so an attribute a
later MuJoCo adds is refused until someone decides. :func:`check_file` walks the MJCF text (``<include>`` files
followed, ``<default>`` classes checked as they are written, so a value set through a class is caught where the
class sets it); :func:`check_model` checks the compiled model's values again (flags, medium, delays,
equalities, tendons). docs/models.md shows the table (``mjcf_table.markdown``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import mujoco
import numpy as np

from invpend_mj.errors import ModelError
from invpend_mj.inputs.table import MIN_TIMESTEP
from invpend_mj.model.mjcf_rules import FLAG_ENABLED, REFUSED
from invpend_mj.model.mjcf_table import DEFAULTS, TABLE, element_key, rule_of
from invpend_mj.model.names import ACTUATOR, JOINT, quoted
from invpend_mj.model.upright import KEY


def check_file(path: Path) -> None:
    """Refuse, in one line naming the element, attribute and value, an MJCF file that holds anything refused or
    not in :data:`TABLE`.

    Raises
    ------
    ModelError
        ``FILE: <joint name='hinge'> stiffness="2": refused: a joint spring: the analytic model has none``.
    """
    _walk(_parse(path, str(path)), None, str(path), path.parent)


def check_text(text: str, source: str, base: Path) -> None:
    """Check MJCF text as :func:`check_file` does (``base``: the folder its includes are relative to)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(f"{source}: cannot parse MJCF: {exc}") from None
    _walk(root, None, source, base)


def _parse(path: Path, source: str) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ModelError(f"{source}: cannot read MJCF {path}: {' '.join(str(exc).split())}") from None


def _walk(element: ET.Element, parent: str | None, source: str, base: Path) -> None:
    tag = element.tag
    if tag == "default":
        _check_default(element, source, base, "main")
        return
    key = element_key(parent, tag)
    where = _where(element, parent)
    entry = TABLE.get(key)
    if entry is None:
        raise ModelError(f"{source}: {where}: not on the MJCF policy's lists (invpend_mj.model.mjcf_policy): refused")
    if entry.rule.verdict == REFUSED:
        raise ModelError(f"{source}: {where}: refused: {entry.rule.reason}")
    _check_attributes(element, key, source, where)
    if tag == "include":
        _include(element, parent, source, base)
        return
    for child in element:
        if isinstance(child.tag, str):  # not a comment
            _walk(child, "mujoco" if tag == "mujoco" else tag, source, base)


def _include(element: ET.Element, parent: str | None, source: str, base: Path) -> None:
    name = element.get("file", "")
    path = base / name
    if not path.is_file():
        raise ModelError(f"{source}: <include file='{name}'>: no such file ({path})")
    for child in _parse(path, source):
        if isinstance(child.tag, str):
            _walk(child, parent, f"{source} (included {name})", base)


def _check_default(element: ET.Element, source: str, base: Path, cls: str) -> None:
    """Check a ``<default>`` class's children as the elements they set defaults for (a default of an element
    refused where it appears cannot act)."""
    if element.tag == "default":
        name = element.get("class", cls)
        _check_attributes(element, "default", source, f"<default class='{name}'>")
        for child in element:
            if isinstance(child.tag, str):
                _check_default(child, source, base, name)
        return
    key = DEFAULTS.get(element.tag)
    where = f"<default class='{cls}'> <{element.tag}>"
    if key is None:
        raise ModelError(f"{source}: {where}: not on the MJCF policy's lists (invpend_mj.model.mjcf_policy): refused")
    if TABLE[key].rule.verdict != REFUSED:
        _check_attributes(element, key, source, where)


def _check_attributes(element: ET.Element, key: str, source: str, where: str) -> None:
    for attribute, value in element.attrib.items():
        rule = rule_of(key, attribute)
        if rule is None:
            raise ModelError(
                f'{source}: {where} {attribute}="{value}": not on the MJCF policy\'s lists '
                f"(invpend_mj.model.mjcf_policy): refused"
            )
        reason = rule.refusal(value)
        if reason is not None:
            raise ModelError(f'{source}: {where} {attribute}="{value}": refused: {reason}')


def _where(element: ET.Element, parent: str | None) -> str:
    name = element.get("name")
    shown = f"<{element.tag} name='{name}'>" if name else f"<{element.tag}>"
    return shown if parent in (None, "mujoco") else f"{shown} (in <{parent}>)"


def _compiled(model: mujoco.MjModel) -> Iterator[tuple[bool, str, str, str]]:
    """Yield (found, element, attribute, value) for each refused value, read from the compiled model."""
    opt = model.opt
    D = mujoco.mjtDisableBit
    for name in FLAG_ENABLED:
        yield bool(opt.disableflags & getattr(D, f"mjDSBL_{name.upper()}")), "option/flag", name, "disable"
    yield bool(opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP), "option/flag", "sleep", "enable"
    yield not (math.isfinite(opt.timestep) and opt.timestep >= MIN_TIMESTEP), "option", "timestep", f"{opt.timestep:g}"
    for name in ("density", "viscosity"):
        yield getattr(opt, name) != 0, "option", name, f"{getattr(opt, name):g}"
    yield bool(np.any(opt.wind != 0)), "option", "wind", " ".join(f"{v:g}" for v in opt.wind)
    yield (
        bool(np.any(model.actuator_delay != 0)),
        "actuator/general",
        "delay",
        f"{np.abs(model.actuator_delay).max(initial=0):g}",
    )
    yield bool(np.any(model.actuator_damping != 0)), "actuator/general", "damping", "nonzero"
    yield bool(np.any(model.actuator_armature != 0)), "actuator/general", "armature", "nonzero"
    for name in ("stiffness", "damping", "frictionloss", "armature"):
        values = getattr(model, f"tendon_{name}")
        yield bool(np.any(values != 0)), "tendon/spatial", name, "nonzero"
    yield bool(np.any(model.tendon_limited != 0)), "tendon/spatial", "limited", "true"
    yield bool(np.any(model.body_gravcomp != 0)), "body", "gravcomp", "nonzero"


def check_model(model: mujoco.MjModel, source: str) -> None:
    """Refuse a compiled model with a value :data:`TABLE` refuses (the second net under :func:`check_file`: a value
    reached by any route, such as an MjSpec edit)."""
    if model.neq:
        raise ModelError(f"{source}: {model.neq} equality constraint(s): refused: {TABLE['equality/weld'].rule.reason}")
    for i in range(model.nactuator):
        if model.actuator_ctrlnum[i] != 1 or model.actuator_outnum[i] != 1:
            raise ModelError(
                f"{source}: compiled model: {quoted(model, ACTUATOR, i)} has "
                f"{model.actuator_ctrlnum[i]} controls and {model.actuator_outnum[i]} force outputs: refused: "
                f'the runs set one control per actuator (a <pid> takes input="pos" for one)'
            )
    _check_limits(model, source)
    for found, key, attribute, value in _compiled(model):
        if found:
            reason = TABLE[key].attributes[attribute].refusal(value) or "refused"
            raise ModelError(
                f'{source}: compiled model: <{key.split("/")[-1]}> {attribute}="{value}": refused: {reason}'
            )


def _check_limits(model: mujoco.MjModel, source: str) -> None:
    """Refuse a joint whose limit acts at the operating point (the keyframe 'hover', else qpos0): a margin as wide as
    the distance to the range makes MuJoCo push the joint there, a force the analytic model lacks."""
    data = mujoco.MjData(model)
    key = next((i for i in range(model.nkey) if model.key(i).name == KEY), None)
    if key is None:
        mujoco.mj_resetData(model, data)
    else:
        mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    for i in range(data.nefc):
        if data.efc_type[i] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT:
            j = int(data.efc_id[i])
            lo, hi = model.jnt_range[j]
            q = data.qpos[model.jnt_qposadr[j]]
            raise ModelError(
                f'{source}: compiled model: {quoted(model, JOINT, j)} margin="{model.jnt_margin[j]:g}" with range '
                f"[{lo:g}, {hi:g}]: refused: its limit acts at the operating point (qpos {q:g}), "
                f"a force the analytic model lacks: expected a margin below the distance to the range"
            )
