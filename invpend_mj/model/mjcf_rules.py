"""The verdicts of the MJCF policy (invpend_mj.model.mjcf_policy): a rule per attribute value (honoured, harmless
with its reason, refused), the element's rules, and the reasons shared by many attributes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from invpend_mj.inputs.table import MIN_TIMESTEP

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
        numbers = parse_numbers(value)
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


def parse_numbers(value: str) -> list[float] | None:
    try:
        return [float(t) for t in value.split()]
    except ValueError:
        return None


def attrs(groups: Mapping[str, Rule]) -> dict[str, Rule]:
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

OPTION_FLAGS = attrs(
    {
        "constraint equality frictionloss limit contact spring warmstart filterparent refsafe sensor midphase "
        "nativeccd island autoreset override energy fwdinv invdiscrete multiccd diagexact ipc speculative "
        "primalnoslip": FLAG_BOTH,
        "eulerdamp": honoured("the Euler integrator's treatment of damping: a choice of integrator, run by MuJoCo"),
        "sleep": unless(("disable",), "bodies never sleep", "a sleeping body stops moving, which the dynamics do not"),
    }
)

OPTION_FLAGS.update({name: unless(("enable",), "the default", reason) for name, reason in FLAG_ENABLED.items()})

JOINT_RULES = attrs(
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

POSE = "pos quat axisangle xyaxes zaxis euler"


GEOM = attrs(
    {
        "name class group user": LABEL,
        "material rgba castshadow": LOOK,
        f"type size fromto mass density shellinertia mesh fitscale {POSE}": COMPILED,
        "hfield contype conaffinity condim priority friction solmix solref solimp margin gap surfacevel "
        "adhesion": CONTACT,
        "fluidshape": unless(("none",), "no fluid forces", "fluid forces: the medium is refused"),
        "fluidcoef": harmless("acts only with fluidshape, which is refused"),
    }
)

SITE = attrs(
    {
        "name class group user": LABEL,
        "material rgba": LOOK,
        f"type mesh size fromto {POSE}": harmless(
            "a frame: it moves nothing; a site actuator's force acts at it (the aircraft's thrust, tested as a whole), "
            "and a site actuator no law drives stays at ctrl 0"
        ),
    }
)

VIEW = harmless("a camera or a light: rendering only")


CAMERA = (
    "name class mode target projection fovy resolution output sensorsize focal focalpixel principal principalpixel "
    "distortion ipd pos quat axisangle xyaxes zaxis euler user"
)

LIGHT = (
    "name class mode target type directional castshadow active pos dir diffuse texture intensity ambient specular "
    "range bulbradius attenuation cutoff softness exponent"
)

TENDON = attrs(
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

ACTUATOR_COMMON = attrs(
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

ACTUATOR_RULES = Element(ACTUATED, ACTUATOR_COMMON)


PLUGIN_ACTUATOR = Element(
    ACTUATED,
    {
        **ACTUATOR_COMMON,
        "plugin": unless(
            ("mujoco.pid",),
            "MuJoCo's first-party pid plugin (the aircraft's rate limiter), run by MuJoCo",
            "an actuator plugin other than mujoco.pid: its force law is unknown to the analytic model",
            HONOURED,
        ),
        "instance": honoured("names the plugin instance whose configuration it takes"),
    },
)

TEXTURE = (
    "name class type colorspace content_type file gridsize gridlayout fileright fileleft fileup filedown filefront "
    "fileback builtin rgb1 rgb2 mark markrgb random width height hflip vflip nchannel embed"
)

MATERIAL = "name class texture texrepeat texuniform emission specular shininess reflectance metallic roughness rgba"


VISUAL = {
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

NOT_MODELLED = "the analytic model has no such thing"
