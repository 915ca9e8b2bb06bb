"""Default-deny for MJCF: every element and attribute a model may hold is honoured, harmless or refused, here.

One table (:data:`TABLE`) names every element of MuJoCo's XML reference and, for the elements a cart-pendulum may
contain, every attribute, each on exactly one list:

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
equalities, tendons). docs/models.md shows the table (:func:`markdown`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from invpend_mj.errors import ModelError
from invpend_mj.inputs.table import MIN_TIMESTEP
from invpend_mj.model.names import ACTUATOR, JOINT, quoted
from invpend_mj.model.upright import KEY

HONOURED, HARMLESS, REFUSED = "honoured", "harmless", "refused"


@dataclass(frozen=True)
class Rule:
    """How one attribute (or element) is taken.

    ``verdict`` and ``reason`` hold for the accepted values: every value when ``accept`` is None, else those it
    names ("zero", "one": every number 0, 1; "step": one finite number >= MIN_TIMESTEP; a tuple: those words). Any other
    value is
    refused for ``otherwise``.
    """

    verdict: str
    reason: str
    accept: str | tuple[str, ...] | None = None
    otherwise: str = ""

    def refusal(self, value: str) -> str | None:
        """Return why ``value`` is refused, or None if it is accepted."""
        if self.verdict == REFUSED:
            return self.reason
        return None if self.accepts(value) else self.otherwise

    def accepts(self, value: str) -> bool:
        """Return whether ``value`` is one the rule's verdict holds for."""
        if self.accept is None:
            return True
        if isinstance(self.accept, tuple):
            return value.strip() in self.accept
        numbers = _numbers(value)
        if numbers is None:
            return False
        if self.accept in ("zero", "one"):
            return all(v == (self.accept == "one") for v in numbers)
        return len(numbers) == 1 and math.isfinite(numbers[0]) and numbers[0] >= MIN_TIMESTEP  # "step"

    def verdict_text(self) -> str:
        """Return the verdict as the table shows it ("harmless", or 'harmless if "enable", else refused')."""
        if self.accept is None or self.verdict == REFUSED:
            return self.verdict
        if isinstance(self.accept, tuple):
            shown = " or ".join(f'"{v}"' for v in self.accept)
        else:
            shown = {"zero": "0", "one": "1", "step": f"finite >= {MIN_TIMESTEP:g} s"}[self.accept]
        return f"{self.verdict} if {shown}, else refused"


@dataclass(frozen=True)
class Element:
    """An element's verdict and, unless it is refused as a whole, its attributes' rules."""

    rule: Rule
    attributes: Mapping[str, Rule] = field(default_factory=dict)


def _numbers(value: str) -> list[float] | None:
    try:
        return [float(t) for t in value.split()]
    except ValueError:
        return None


def _attrs(groups: Mapping[str, Rule]) -> dict[str, Rule]:
    """Expand {"a b c": rule} into {"a": rule, "b": rule, "c": rule}."""
    return {name: rule for names, rule in groups.items() for name in names.split()}


def honoured(reason: str) -> Rule:
    return Rule(HONOURED, reason)


def harmless(reason: str) -> Rule:
    return Rule(HARMLESS, reason)


def refused(reason: str) -> Rule:
    return Rule(REFUSED, reason)


def unless(accept: str | tuple[str, ...], reason: str, otherwise: str, verdict: str = HARMLESS) -> Rule:
    """A rule that holds ``verdict`` for the values ``accept`` names and refuses any other for ``otherwise``."""
    return Rule(verdict, reason, accept, otherwise)


# --- the reasons, once each -----------------------------------------------------------------------------------

LABEL = harmless("a name, class, group or user data: labels, not physics")
LOOK = harmless("appearance: drawn, never simulated")
FILES = harmless("where files are looked for or written")
COMPILED = honoured("read from the compiled model (masses, inertias, frames) by the extraction and run by MuJoCo")
CONTACT = harmless(
    "contact parameters: a contact on the cart-pendulum at its equilibrium is refused on the compiled model"
)
SOLVER = harmless("the constraint solver's or collision settings: no constraint acts on the linear model's plant")
LIMIT_SOFT = harmless(
    "how a joint limit yields once it acts: one acting at the operating point is refused on the compiled model, and "
    "a run stops before a hinge's limit acts and where a slide's acts (its end stop)"
)
NO_SPRING = harmless("acts only through a stiffness, which is refused")
SENSOR = harmless(
    "a sensor only names what the rig measures: invpend_mj.sim.observer takes the state itself (its own noise, counts, "
    "delay); MuJoCo's sensordata is not read"
)
ACTUATED = honoured(
    "the actuator as compiled, read by model.actuators: a force actuator driving the slide is the law's input; "
    "any other kind reaching the cart-pendulum is refused there; beside it (the aircraft's nozzle) MuJoCo runs it"
)
DELAY = unless("zero", "no delay", "an actuator delay: the laws and the analytic model apply the force at once")
ZERO_DAMPING = "an actuator's own damping or armature: the analytic model has the joints' alone"
TENDON_PATH = harmless(
    "a tendon's path: it exerts force only through stiffness, damping, limits or friction, each refused"
)

FLAG_BOTH = harmless("either value: it switches forces or computations the linear model does not have")
FLAG_ENABLED = {
    "damper": "joint damping is in the analytic model; disabled, MuJoCo would not apply it",
    "gravity": "gravity is in the analytic model; disabled, MuJoCo would not apply it",
    "clampctrl": "the force limit from ctrlrange would be reported but not applied",
    "actuation": "no actuator force would reach the cart: the law's force would not act",
}

_OPTION_FLAGS = _attrs(
    {
        "constraint equality frictionloss limit contact spring warmstart filterparent refsafe sensor midphase "
        "nativeccd island autoreset override energy fwdinv invdiscrete multiccd diagexact ipc speculative "
        "primalnoslip": FLAG_BOTH,
        "eulerdamp": honoured("the Euler integrator's treatment of damping: a choice of integrator, run by MuJoCo"),
        "sleep": unless(("disable",), "bodies never sleep", "a sleeping body stops moving, which the dynamics do not"),
    }
)
_OPTION_FLAGS.update({name: unless(("enable",), "the default", reason) for name, reason in FLAG_ENABLED.items()})

_JOINT = _attrs(
    {
        "name class group user": LABEL,
        "type pos axis range limited ref armature damping actuatorfrcrange actuatorfrclimited": COMPILED,
        "solreflimit solimplimit": LIMIT_SOFT,
        "margin": honoured(
            "a limit acts within margin of its range: a limit acting at the operating point is refused on the "
            "compiled model; a run stops as fallen 1 deg before a hinge's limit acts (range less margin) and at a "
            "slide's end stop (range less margin)"
        ),
        "solreffriction solimpfriction": harmless("dry friction's softness: frictionloss itself is refused"),
        "springref springyield": NO_SPRING,
        "stiffness": unless("zero", "no spring", "a joint spring: the analytic model has none"),
        "springdamper": unless("zero", "no spring", "a joint spring (springdamper): the analytic model has none"),
        "frictionloss": unless("zero", "no dry friction", "dry friction: only viscous damping is modelled"),
        "actuatorgravcomp": unless(("false",), "the default", "gravity compensation through actuators"),
    }
)
_POSE = "pos quat axisangle xyaxes zaxis euler"
_GEOM = _attrs(
    {
        "name class group user": LABEL,
        "material rgba castshadow": LOOK,
        f"type size fromto mass density shellinertia mesh fitscale {_POSE}": COMPILED,
        "hfield contype conaffinity condim priority friction solmix solref solimp margin gap surfacevel "
        "adhesion": CONTACT,
        "fluidshape": unless(("none",), "no fluid forces", "fluid forces: the medium is refused"),
        "fluidcoef": harmless("acts only with fluidshape, which is refused"),
    }
)
_SITE = _attrs(
    {
        "name class group user": LABEL,
        "material rgba": LOOK,
        f"type mesh size fromto {_POSE}": harmless(
            "a frame: it moves nothing; a site actuator's force acts at it (the aircraft's thrust, tested as a whole), "
            "and a site actuator no law drives stays at ctrl 0"
        ),
    }
)
_VIEW = harmless("a camera or a light: rendering only")
_CAMERA = (
    "name class mode target projection fovy resolution output sensorsize focal focalpixel principal principalpixel "
    "distortion ipd pos quat axisangle xyaxes zaxis euler user"
)
_LIGHT = (
    "name class mode target type directional castshadow active pos dir diffuse texture intensity ambient specular "
    "range bulbradius attenuation cutoff softness exponent"
)
_TENDON = _attrs(
    {
        "name class group user": LABEL,
        "width material rgba": LOOK,
        "solreflimit solimplimit margin solreffriction solimpfriction": harmless("acts only with a limit or friction"),
        "springlength springyield": NO_SPRING,
        "actuatorfrclimited actuatorfrcrange": harmless("acts only on an actuator through the tendon, refused"),
        "limited": unless(("false",), "no limit", "a tendon limit: the analytic model has none"),
        "range": unless("zero", "no limit", "a tendon limit: the analytic model has none"),
        "stiffness": unless("zero", "no spring", "a tendon spring: the analytic model has none"),
        "damping": unless("zero", "no damper", "tendon damping: the analytic model has only the joints'"),
        "frictionloss": unless("zero", "no dry friction", "tendon dry friction: the analytic model has none"),
        "armature": unless("zero", "no inertia", "tendon armature: the analytic model has none"),
        "tensionref": unless(("mean",), "the default", "a tension reference other than the default"),
    }
)
_ACTUATOR_COMMON = _attrs(
    {
        "name class group user": LABEL,
        "lengthrange": harmless("used only by muscles, which are refused"),
        "ctrllimited ctrlrange forcelimited forcerange gear joint actlimited actrange actdim dyntype gaintype "
        "biastype dynprm gainprm biasprm velrange ffrange inheritrange input actearly kp kv dampratio timeconst "
        "ki imax slewmax posrange": ACTUATED,
        "site": honoured("a site transmission's moment, as compiled (the aircraft's thrust along its nozzle)"),
        "delay": DELAY,
        "nsample": unless("zero", "no history", "an actuator's history buffer, kept for a delay"),
        "interp": unless(("zoh",), "the default", "an interpolated actuator history, kept for a delay"),
        "damping armature": unless("zero", "none", ZERO_DAMPING),
        "jointinparent refsite body tendon cranksite slidersite cranklength": refused(
            "a transmission other than a joint's or a site's: the cart's drive must name its joint"
        ),
    }
)
_ACTUATOR = Element(ACTUATED, _ACTUATOR_COMMON)
_PLUGIN_ACTUATOR = Element(
    ACTUATED,
    {
        **_ACTUATOR_COMMON,
        "plugin": unless(
            ("mujoco.pid",),
            "MuJoCo's first-party pid plugin (the aircraft's rate limiter), run by MuJoCo",
            "an actuator plugin other than mujoco.pid: its force law is unknown to the analytic model",
            HONOURED,
        ),
        "instance": honoured("names the plugin instance whose configuration it takes"),
    },
)

_TEXTURE = (
    "name class type colorspace content_type file gridsize gridlayout fileright fileleft fileup filedown filefront "
    "fileback builtin rgb1 rgb2 mark markrgb random width height hflip vflip nchannel embed"
)
_MATERIAL = "name class texture texrepeat texuniform emission specular shininess reflectance metallic roughness rgba"
_VISUAL = {
    "global": "cameraid orthographic fovy ipd azimuth elevation linewidth glow realtime offwidth offheight "
    "ellipsoidinertia bvactive",
    "quality": "shadowsize offsamples numslices numstacks numquads",
    "headlight": "ambient diffuse specular active",
    "map": "stiffness stiffnessrot force torque alpha fogstart fogend znear zfar haze shadowclip shadowscale "
    "actuatortendon",
    "scale": "forcewidth contactwidth contactheight connect com camera light selectpoint jointlength jointwidth "
    "actuatorlength actuatorwidth framelength framewidth constraint slidercrank frustum",
    "rgba": "fog haze force inertia joint actuator actuatornegative actuatorpositive com camera light selectpoint "
    "connect contactpoint contactforce contactfriction contacttorque contactgap rangefinder constraint slidercrank "
    "crankbroken frustum bv bvactive",
}
_NOT_MODELLED = "the analytic model has no such thing"
TABLE: dict[str, Element] = {
    "mujoco": Element(harmless("the model"), _attrs({"model": LABEL})),
    "include": Element(harmless("its file's elements are checked as if written in its place"), _attrs({"file": FILES})),
    "replicate": Element(refused("replicated trees: one cart-pendulum is modelled")),
    "compiler": Element(
        harmless("compiler settings"),
        _attrs(
            {
                "boundmass boundinertia balanceinertia angle fitaabb eulerseq inertiafromgeom "
                "inertiagrouprange": COMPILED,
                "autolimits": harmless("how limits are inferred from ranges: the compiled limits are honoured"),
                "settotalmass": refused("deprecated in MuJoCo 4.2 (to be removed): scale the masses instead"),
                "discardvisual": harmless("discards what has no effect on the physics (MuJoCo's reference)"),
                "strippath meshdir texturedir assetdir saveinertial savecompiled savecanonical": FILES,
                "coordinate usethread conflict passthrough": harmless("how the compiler works, not what it makes"),
                "fusestatic": harmless("merges bodies without joints into their parent: the same masses"),
                "alignfree": harmless("aligns free joints, which a cart-pendulum does not have on its path"),
            }
        ),
    ),
    "compiler/lengthrange": Element(
        harmless("actuator length ranges"),
        _attrs(
            {
                "mode useexisting uselimit accel maxforce timeconst timestep inttotal interval tolrange": harmless(
                    "used only by muscles"
                )
            }
        ),
    ),
    "option": Element(
        harmless("simulation options"),
        _attrs(
            {
                "timestep": unless(
                    "step",
                    "the physics step, run by MuJoCo",
                    f"expected a finite timestep of at least {MIN_TIMESTEP:g} s",
                    HONOURED,
                ),
                "integrator gravity": COMPILED,
                "impratio o_margin o_solref o_solimp o_friction cone jacobian solver iterations tolerance "
                "ls_iterations ls_tolerance noslip_iterations noslip_tolerance ccd_iterations ccd_tolerance "
                "sleep_tolerance sdf_iterations sdf_initpoints fricmix solmix": SOLVER,
                "magnetic": harmless("read only by magnetometers"),
                "density": unless(
                    "zero", "no medium", "a medium's density: fluid forces are not in the analytic model"
                ),
                "viscosity": unless("zero", "no medium", "a medium's viscosity: fluid forces are not modelled"),
                "wind": unless("zero", "no wind", "wind: fluid forces are not in the analytic model"),
                "actuatorgroupdisable": unless(("",), "none", "disabled actuator groups: the drive may not act"),
            }
        ),
    ),
    "option/flag": Element(harmless("simulation switches"), _OPTION_FLAGS),
    "size": Element(
        harmless("memory sizes"),
        _attrs(
            {
                "memory njmax nconmax nstack nuserdata nkey nuser_body nuser_jnt nuser_geom nuser_site nuser_cam "
                "nuser_tendon nuser_actuator nuser_sensor": harmless("memory and user-data sizes")
            }
        ),
    ),
    "statistic": Element(
        harmless("scales"),
        _attrs({"meanmass meaninertia meansize extent center": harmless("the viewer's and the solver's scales")}),
    ),
    "visual": Element(LOOK),
    "default": Element(
        harmless("a defaults class: its values are checked as they are written"), _attrs({"class": LABEL})
    ),
    "custom": Element(harmless("user data: MuJoCo's physics does not read it")),
    "custom/numeric": Element(harmless("user data"), _attrs({"name size data": LABEL})),
    "custom/text": Element(harmless("user data"), _attrs({"name data": LABEL})),
    "custom/tuple": Element(harmless("user data"), _attrs({"name": LABEL})),
    "tuple/element": Element(harmless("user data"), _attrs({"objtype objname prm": LABEL})),
    "extension": Element(harmless("declares plugins: only an element that uses one acts")),
    "extension/plugin": Element(harmless("declares a plugin"), _attrs({"plugin": LABEL})),
    "plugin/instance": Element(harmless("a plugin's configuration"), _attrs({"name": LABEL})),
    "instance/config": Element(
        honoured("the configuration of the plugin that uses it"),
        _attrs({"key value": honoured("the plugin's parameters (the pid's kp, kd, slewmax), run by MuJoCo")}),
    ),
    "asset": Element(harmless("assets: only an element that uses one acts")),
    "asset/mesh": Element(
        COMPILED,
        _attrs(
            {
                "name class content_type": LABEL,
                "material": LOOK,
                "file scale inertia vertex face refpos refquat builtin params": COMPILED,
                "smoothnormal normal texcoord facetexcoord": LOOK,
                "maxhullvert": CONTACT,
            }
        ),
    ),
    "mesh/plugin": Element(refused("a mesh plugin: its geometry is unknown to the analytic model")),
    "asset/hfield": Element(CONTACT, _attrs({"name content_type file nrow ncol elevation size": CONTACT})),
    "asset/skin": Element(LOOK, _attrs({"name file vertex texcoord face inflate material rgba group": LOOK})),
    "asset/texture": Element(LOOK, _attrs({_TEXTURE: LOOK})),
    "asset/material": Element(LOOK, _attrs({_MATERIAL: LOOK})),
    "material/layer": Element(LOOK, _attrs({"texture role": LOOK})),
    "asset/model": Element(refused("a model to attach: one cart-pendulum is modelled")),
    "body": Element(
        COMPILED,
        _attrs(
            {
                "name childclass user": LABEL,
                _POSE: COMPILED,
                "mocap": harmless("a mocap body is fixed, or moved by mocap_pos, which no run sets"),
                "gravcomp": unless("zero", "none", "gravity compensation: the analytic model has full gravity"),
                "sleep simple fuse": harmless("hints to the engine: sleeping is refused (flag sleep)"),
            }
        ),
    ),
    "body/inertial": Element(COMPILED, _attrs({f"{_POSE} mass diaginertia fullinertia": COMPILED})),
    "body/joint": Element(COMPILED, _JOINT),
    "body/freejoint": Element(
        harmless("a free body beside the cart-pendulum (one on its path is refused by invpend_mj.model.extract)"),
        _attrs({"name group": LABEL, "align": harmless("the free joint's frame")}),
    ),
    "body/geom": Element(COMPILED, _GEOM),
    "geom/plugin": Element(refused("a geom plugin: its geometry or forces are unknown to the analytic model")),
    "body/site": Element(harmless("a frame"), _SITE),
    "body/camera": Element(_VIEW, _attrs({_CAMERA: _VIEW})),
    "body/light": Element(_VIEW, _attrs({_LIGHT: _VIEW})),
    "body/flexcomp": Element(refused("deformable bodies: " + _NOT_MODELLED)),
    "body/plugin": Element(refused("a body plugin (passive forces): " + _NOT_MODELLED)),
    "body/attach": Element(refused("an attached model: one cart-pendulum is modelled")),
    "body/frame": Element(
        COMPILED,
        _attrs(
            {
                "name childclass": LABEL,
                _POSE: COMPILED,
                "scale massscale": unless(
                    "one",
                    "unscaled",
                    "a scaled frame: its scaled gravity, forces and gains are not in the analytic model",
                ),
                "scaling": harmless("acts only with scale or massscale, refused"),
            }
        ),
    ),
    "contact": Element(CONTACT),
    "contact/pair": Element(
        CONTACT,
        _attrs({"name class geom1 geom2 condim friction solref solimp solreffriction margin gap adhesion": CONTACT}),
    ),
    "contact/exclude": Element(
        harmless("removes contacts"), _attrs({"name body1 body2": harmless("removes contacts")})
    ),
    **{
        key: Element(refused("deformable bodies: " + _NOT_MODELLED))
        for key in (
            "deformable deformable/flex deformable/skin flex/contact flex/edge flex/elasticity skin/bone "
            "flexcomp/contact flexcomp/edge flexcomp/elasticity flexcomp/pin flexcomp/plugin"
        ).split()
    },
    "equality": Element(harmless("a section: its constraints are refused")),
    **{
        f"equality/{kind}": Element(refused("an equality constraint: " + _NOT_MODELLED))
        for kind in ("connect", "weld", "joint", "tendon", "flex", "flexstrain")
    },
    "tendon": Element(harmless("a section")),
    "tendon/spatial": Element(TENDON_PATH, _TENDON),
    "tendon/fixed": Element(TENDON_PATH, _TENDON),
    "spatial/site": Element(
        TENDON_PATH,
        _attrs(
            {
                "site": TENDON_PATH,
                "capstan": unless("zero", "none", "capstan friction on a tendon: the analytic model has none"),
            }
        ),
    ),
    "spatial/geom": Element(
        TENDON_PATH,
        _attrs(
            {
                "wrapchain geom sidesite turns": TENDON_PATH,
                "capstan": unless("zero", "none", "capstan friction on a tendon: the analytic model has none"),
            }
        ),
    ),
    "spatial/pulley": Element(TENDON_PATH, _attrs({"divisor": TENDON_PATH})),
    "fixed/joint": Element(TENDON_PATH, _attrs({"joint coef": TENDON_PATH})),
    "actuator": Element(harmless("a section")),
    **{
        f"actuator/{kind}": _ACTUATOR
        for kind in ("general", "motor", "position", "velocity", "intvelocity", "damper", "pid")
    },
    "actuator/plugin": _PLUGIN_ACTUATOR,
    **{
        f"actuator/{kind}": Element(refused(f"a {kind} actuator: its dynamics are unknown to the analytic model"))
        for kind in ("orientation", "cylinder", "muscle", "adhesion", "dcmotor")
    },
    "sensor": Element(SENSOR),
    "sensor/plugin": Element(refused("a sensor plugin: what it computes is unknown")),
    "keyframe": Element(harmless("stored states")),
    "keyframe/key": Element(
        honoured("a stored state: runs start at the equilibrium; the key 'hover' is the aircraft's operating point"),
        _attrs(
            {
                "name time qpos qvel act ctrl mpos mquat plastic": honoured(
                    "the key 'hover' is linearised about and run from (its thrust); no other key is read"
                )
            }
        ),
    ),
}
SENSORS = (
    "touch accelerometer velocimeter gyro force torque magnetometer rangefinder camprojection jointpos jointvel "
    "tendonpos tendonvel actuatorpos actuatorvel actuatorfrc jointactuatorfrc tendonactuatorfrc ballquat ballangvel "
    "jointlimitpos jointlimitvel jointlimitfrc tendonlimitpos tendonlimitvel tendonlimitfrc framepos framequat "
    "framexaxis frameyaxis framezaxis framelinvel frameangvel framelinacc frameangacc subtreecom subtreelinvel "
    "subtreeangmom insidesite distance normal fromto contact tactile e_potential e_kinetic clock user"
)
_SENSOR_ATTRIBUTES = (
    "name noise cutoff nsample interp interval delay user site joint tendon actuator body camera data objtype objname "
    "reftype refname enclosed geom1 geom2 body1 body2 site1 site2 subtree1 subtree2 num reduce geom mesh datatype "
    "needstage dim"
)
TABLE.update({f"sensor/{kind}": Element(SENSOR, _attrs({_SENSOR_ATTRIBUTES: SENSOR})) for kind in SENSORS.split()})
TABLE.update({f"visual/{part}": Element(LOOK, _attrs({names: LOOK})) for part, names in _VISUAL.items()})

DEFAULTS = {
    "joint": "body/joint",
    "geom": "body/geom",
    "site": "body/site",
    "camera": "body/camera",
    "light": "body/light",
    "mesh": "asset/mesh",
    "material": "asset/material",
    "texture": "asset/texture",
    "pair": "contact/pair",
    "tendon": "tendon/spatial",
    "equality": "equality/weld",
    "flex": "deformable",
    **{
        kind: f"actuator/{kind}"
        for kind in (
            "general",
            "motor",
            "position",
            "velocity",
            "intvelocity",
            "damper",
            "pid",
            "orientation",
            "cylinder",
            "muscle",
            "adhesion",
            "dcmotor",
        )
    },
}
"""What a ``<default>`` child sets: the attributes of the element it is the dummy of."""

_TREE = ("worldbody", "body", "frame")


def element_key(parent: str | None, tag: str) -> str:
    """Return the table's key of an element ``tag`` under an element ``parent`` (None: the root)."""
    if parent is None or tag in ("include", "replicate"):
        return tag
    if parent == "mujoco":
        return "body" if tag == "worldbody" else tag
    if parent in _TREE:
        return "body" if tag == "body" else f"body/{tag}"
    return f"{parent}/{tag}"


def rule_of(key: str, attribute: str) -> Rule | None:
    """Return the rule of ``attribute`` on the element ``key``, the element's own rule if it is refused whole,
    or None if the attribute is on no list."""
    element = TABLE.get(key)
    if element is None:
        return None
    if element.rule.verdict == REFUSED:
        return element.rule
    return element.attributes.get(attribute)


# --- the walker -----------------------------------------------------------------------------------------------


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


# --- the compiled model ---------------------------------------------------------------------------------------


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


def entries() -> Iterator[tuple[str, str, Rule]]:
    """Yield (element, attribute or "", rule) for every entry of the table, in order."""
    for key, element in TABLE.items():
        yield key, "", element.rule
        for attribute, rule in element.attributes.items():
            yield key, attribute, rule


def markdown() -> str:
    """Return the table as docs/models.md shows it: a row per element (those with the same entry together) and per
    group of its attributes that share a rule."""
    rows = ["| element | attributes | verdict | why |", "|---|---|---|---|"]
    keys = list(TABLE)
    while keys:
        element = TABLE[keys[0]]
        same = [k for k in keys if TABLE[k] == element]
        keys = [k for k in keys if k not in same]
        rows.append(f"| {', '.join(f'`{k}`' for k in same)} | (the element) | {_row(element.rule)} |")
        groups: dict[Rule, list[str]] = {}
        for attribute, rule in element.attributes.items():
            groups.setdefault(rule, []).append(attribute)
        rows += [f"| | {' '.join(names)} | {_row(rule)} |" for rule, names in groups.items()]
    return "\n".join(rows)


def _row(rule: Rule) -> str:
    why = (
        rule.reason if rule.accept is None or rule.verdict == REFUSED else f"{rule.reason}; otherwise {rule.otherwise}"
    )
    return f"{rule.verdict_text()} | {why}"
