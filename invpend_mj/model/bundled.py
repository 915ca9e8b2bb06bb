"""The bundled MJCF models: their names, files, and loading by name or path.

``load_spec`` and ``load_model`` take a bundled model's name (``invpend models`` lists
them) or a path to any MJCF file, and turn every way loading can fail into a
:class:`~invpend_mj.errors.ModelError` that names the file. The two aircraft switches
(``nozzle``, an MjSpec edit, and ``rate_limiter``, an MJCF edit) change the nozzle actuator.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import mujoco

from invpend_mj.documents import MODELS
from invpend_mj.errors import InputError, ModelError
from invpend_mj.inputs.table import MIN_TIMESTEP
from invpend_mj.model import mjcf_policy

NOZZLE_MODES = ("servo", "ideal")
IDEAL_BETA = 1e3
"""Ideal nozzle: implicit damping per step, kv h / J (see :func:`load_spec`)."""
NOZZLE_LIMITS = ("position_rate", "position", "none", "force")
RATE_LIMITERS = ("native", "plugin")
PLUGIN_START_S = 5e-324
"""The plugin form's keyframe time, s: the smallest positive double (the plugin slews only while time > 0)."""


def model_path(model: str) -> Path:
    """Return the MJCF file of a bundled model's name, or ``model`` itself as a path.

    Raises
    ------
    ModelError
        If ``model`` is neither a bundled name nor an existing file.
    """
    if model in MODELS:
        return Path(str(resources.files("invpend_mj.models").joinpath(f"{model}.xml")))
    path = Path(model)
    if not path.is_file():
        raise ModelError(f"{model}: no such file, and not a bundled model (bundled: {', '.join(MODELS)})")
    return path


def load_spec(
    model: str, *, nozzle: str = "servo", limits: str = "position_rate", timestep: float | None = None
) -> mujoco.MjSpec:
    """Parse a bundled model or an MJCF file into an MjSpec, with the nozzle switch applied.

    Parameters
    ----------
    model
        Bundled model name or path to an MJCF file.
    nozzle
        "servo": the nozzle servo 400/(s^2 + 40 s + 400) of doc 000 section 1 (the file as
        written). "ideal": the paper's simulation assumption ("nozzle dynamic replaced by
        step function"): the nozzle angle follows the rate-limited setpoint within one time
        step. Done by making the same pid element deadbeat for the model's timestep h
        under the implicitfast integrator: kv = beta J / h, kp = kv / h, actearly, beta =
        min(IDEAL_BETA, 1e9 h^2 / s^2); the nozzle then lags its setpoint by about 1/beta of
        one step's motion, and a jump of the whole +-90 deg range in one step keeps qacc =
        beta/h^2 * pi below MuJoCo's 1e10 instability threshold.
    limits
        The nozzle's limits (the region-of-attraction cases of doc 000's conclusion):
        "position_rate" (the file as written: +-20 deg and 60 deg/s), "position" (+-20 deg;
        slewmax raised to the whole setpoint range per step, so the rate limit cannot bind
        while the activation state stays), "none" (also the setpoint range and joint range
        widened to +-90 deg; the lateral force is then bounded only by the thrust), "force" (the
        nozzle and thrust actuators replaced by an unbounded motor on the carriage's slide,
        "lateral_force": the lateral force Z is the input, as doc 000's pendulum model, eqs
        (5)-(6), takes it; the slide carries the weight, as it does the thrust's vertical part).
    timestep
        Physics timestep, s, in place of the file's (None: keep it); the ideal nozzle and
        the "position"/"none" slew are set for it.
    """
    path = model_path(model)
    _check_finite(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # MuJoCo raises ValueError with its parser's message
        raise ModelError(f"{path}: cannot parse MJCF: {_one_line(exc)}") from None
    mjcf_policy.check_file(path)
    if nozzle not in NOZZLE_MODES:
        raise ModelError(f"nozzle = {nozzle!r}: expected one of {', '.join(NOZZLE_MODES)}")
    if timestep is not None:
        if not (math.isfinite(timestep) and MIN_TIMESTEP <= timestep):
            raise InputError(f"--dt-s {timestep:g}: expected a finite timestep of at least {MIN_TIMESTEP:g} s")
        spec.option.timestep = timestep
    if limits not in NOZZLE_LIMITS:
        raise ModelError(f"limits = {limits!r}: expected one of {', '.join(NOZZLE_LIMITS)}")
    if limits == "force":
        _lateral_force(spec, path)
        return spec
    if limits != "position_rate":
        actuator = _nozzle_actuator(spec, path, f"--limits {limits}")
        if limits == "none":
            half = math.pi / 2
            actuator.ctrlrange = [-half, half]
            spec.joint(actuator.target).range = [-half, half]
        lo, hi = actuator.ctrlrange
        actuator.dynprm[1] = (hi - lo) / spec.option.timestep
    if nozzle == "ideal":
        actuator = _nozzle_actuator(spec, path, "--nozzle ideal")
        h = spec.option.timestep
        beta = min(IDEAL_BETA, 1e9 * h * h)
        kv = beta * spec.joint(actuator.target).armature / h
        actuator.biasprm[1], actuator.biasprm[2] = -kv / h, -kv
        actuator.actearly = True
    return spec


def _lateral_force(spec: mujoco.MjSpec, path: Path) -> None:
    """Replace the aircraft's nozzle and thrust by an unbounded motor on its carriage's slide (``limits="force"``)."""
    _nozzle_actuator(spec, path, "--limits force")  # refuses a model without the nozzle
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    slide = next(j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_SLIDE)
    spec.add_actuator(name="lateral_force", target=slide.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    for key in spec.keys:
        key.ctrl = [0.0]


def _check_finite(path: Path) -> None:
    """Raise ModelError naming the element and attribute of a number that is not finite (nan, inf).

    MuJoCo only warns of a NaN and compiles it in, and takes inf as a number: either gives a
    model whose answers are not numbers.
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return  # MuJoCo's parser says what is wrong, in its words
    for element in root.iter():
        for attribute, value in element.attrib.items():
            for token in value.split():
                try:
                    number = float(token)
                except ValueError:
                    continue
                if not math.isfinite(number):
                    name = f" name='{element.get('name')}'" if element.get("name") else ""
                    raise ModelError(f'{path}: <{element.tag}{name}> {attribute}="{value}": expected finite numbers')


def compile_spec(spec: mujoco.MjSpec, source: str | Path) -> mujoco.MjModel:
    """Compile an MjSpec, turning MuJoCo's compiler errors into a ModelError naming ``source``."""
    try:
        model = spec.compile()
    except Exception as exc:
        raise ModelError(f"{source}: MuJoCo cannot compile it: {_one_line(exc)}") from None
    mjcf_policy.check_model(model, str(source))
    return model


def load(
    model: str,
    *,
    nozzle: str = "servo",
    limits: str = "position_rate",
    timestep: float | None = None,
    rate_limiter: str = "native",
) -> tuple[mujoco.MjModel, str]:
    """Load and compile a bundled model or an MJCF file; return the model and its MJCF text.

    Parameters
    ----------
    model, nozzle, limits, timestep
        As for :func:`load_spec`.
    rate_limiter
        "native": MuJoCo 4's pid element with slewmax (the file as written). "plugin": the
        first-party ``mujoco.pid`` plugin with the same kp, kd (= kv) and slewmax, compiled
        from MJCF text (a plugin added through MjSpec compiles with its config dropped in
        mujoco 4.0.1). It clamps and slews the setpoint as the native element does once
        time > 0 (it does not slew while time <= 0: its keyframes start at PLUGIN_START_S, so a
        run from a keyframe slews from its first step), and its kd is explicit (docs/models.md).
    """
    if rate_limiter not in RATE_LIMITERS:
        raise ModelError(f"--rate-limiter {rate_limiter}: expected one of {', '.join(RATE_LIMITERS)}")
    if rate_limiter == "plugin" and nozzle == "ideal":
        raise ModelError(
            "--rate-limiter plugin needs the nozzle servo (--nozzle servo): the plugin's kd is not "
            "in the implicit integrators' derivatives, so a deadbeat (ideal) nozzle diverges"
        )
    if rate_limiter == "plugin" and limits != "position_rate":
        raise ModelError(
            f"--rate-limiter plugin needs --limits position_rate, not {limits} (the plugin form "
            f"keeps the file's limits)"
        )
    path = model_path(model)
    spec = load_spec(model, nozzle=nozzle, limits=limits, timestep=timestep)
    native = compile_spec(spec, path)
    if rate_limiter == "native":
        return native, spec.to_xml()
    _nozzle_actuator(spec, path, "--rate-limiter plugin")
    i = native.actuator("nozzle").id  # pid: dynprm = (imax, slewmax, 0)
    xml = _plugin_xml(
        path,
        kp=-native.actuator_biasprm[i, 1],
        kv=-native.actuator_biasprm[i, 2],
        slewmax=native.actuator_dynprm[i, 1],
        actearly=bool(native.actuator_actearly[i]),
        timestep=native.opt.timestep,
    )
    try:
        return mujoco.MjModel.from_xml_string(xml), xml
    except Exception as exc:
        raise ModelError(f"{path}: MuJoCo cannot compile its plugin form: {_one_line(exc)}") from None


def load_model(model: str, **switches) -> mujoco.MjModel:
    """Load and compile a bundled model or an MJCF file (switches as for :func:`load`)."""
    return load(model, **switches)[0]


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _nozzle_actuator(spec: mujoco.MjSpec, path: Path, option: str) -> mujoco.MjsActuator:
    """The nozzle's pid actuator, or refuse ``option`` (the switch that needs it) on a model without one."""
    actuator = next((a for a in spec.actuators if a.name == "nozzle"), None)
    if actuator is None or actuator.gaintype != mujoco.mjtGain.mjGAIN_PID:
        raise ModelError(
            f"{path}: {option}: this model has no nozzle (a pid actuator named 'nozzle', as the vectored-nozzle "
            f"aircraft has); leave {option.split()[0]} at its default"
        )
    return actuator


def pid_parameters(model: mujoco.MjModel, actuator: int, xml: str) -> tuple[float, float, float]:
    """Return (kp, kv, slewmax) of a pid actuator, N m/rad, N m s/rad, rad/s: the native element's (biasprm,
    dynprm), or the ``mujoco.pid`` plugin's kp, kd and slewmax from its instance's config in the MJCF text
    ``xml`` (0 where the config leaves one out, as the plugin takes it)."""
    if model.actuator_plugin[actuator] < 0:
        bias, dyn = model.actuator_biasprm[actuator], model.actuator_dynprm[actuator]
        return -float(bias[1]), -float(bias[2]), float(dyn[1])
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_PLUGIN, int(model.actuator_plugin[actuator]))
    instance = ET.fromstring(xml).find(f".//extension/plugin/instance[@name='{name}']")
    config = {c.get("key"): float(c.get("value", "0")) for c in ([] if instance is None else instance)}
    return config.get("kp", 0.0), config.get("kd", 0.0), config.get("slewmax", 0.0)


def _plugin_xml(path: Path, *, kp: float, kv: float, slewmax: float, actearly: bool, timestep: float) -> str:
    """Return the file's MJCF text with the native pid "nozzle" replaced by a ``mujoco.pid`` plugin
    and the physics timestep set (every number else as the file writes it).

    The plugin actuator takes the pid element's place, so ctrl keeps its layout. The plugin slews its
    setpoint only while time > 0, so every keyframe starts at PLUGIN_START_S: a run from a keyframe is
    rate-limited from its first step, as the native element is, and its times are the native form's
    (h + PLUGIN_START_S == h).
    """
    root = ET.parse(path).getroot()
    option = root.find("option")
    if option is None:
        option = ET.SubElement(root, "option")
    option.set("timestep", repr(float(timestep)))
    for frame in root.iter("key"):
        frame.set("time", repr(PLUGIN_START_S))
    actuators = root.find("actuator")
    pid = None if actuators is None else actuators.find("pid[@name='nozzle']")
    if actuators is None or pid is None:
        raise ModelError(f'{path}: the plugin form needs a <pid name="nozzle"> actuator in the file')
    index = list(actuators).index(pid)
    actuators.remove(pid)
    plugin = ET.Element(
        "plugin",
        name="nozzle",
        joint=pid.get("joint", ""),
        plugin="mujoco.pid",
        instance="nozzle_pid",
        actdim="1",
        ctrllimited="true",
        ctrlrange=pid.get("ctrlrange", ""),
        actearly=str(actearly).lower(),
    )
    actuators.insert(index, plugin)
    extension = ET.Element("extension")
    declaration = ET.SubElement(extension, "plugin", plugin="mujoco.pid")
    instance = ET.SubElement(declaration, "instance", name="nozzle_pid")
    for key, value in (("kp", kp), ("kd", kv), ("slewmax", slewmax)):
        ET.SubElement(instance, "config", key=key, value=repr(float(value)))
    root.insert(0, extension)
    return ET.tostring(root, encoding="unicode")
