"""The MJCF policy's table: every element and attribute of MuJoCo's XML reference with its rule
(invpend_mj.model.mjcf_rules), the defaults' classes, how an element is keyed by its parent, and the table as
docs/models.md shows it (:func:`markdown`).
"""

from __future__ import annotations

from collections.abc import Iterator

from invpend_mj.inputs.table import MIN_TIMESTEP
from invpend_mj.model.mjcf_rules import (
    ACTUATOR_RULES,
    CAMERA,
    COMPILED,
    CONTACT,
    FILES,
    GEOM,
    HONOURED,
    JOINT_RULES,
    LABEL,
    LIGHT,
    LOOK,
    MATERIAL,
    NOT_MODELLED,
    OPTION_FLAGS,
    PLUGIN_ACTUATOR,
    POSE,
    REFUSED,
    SENSOR,
    SITE,
    SOLVER,
    TENDON,
    TENDON_PATH,
    TEXTURE,
    VIEW,
    VISUAL,
    Element,
    Rule,
    attrs,
    harmless,
    honoured,
    refused,
    unless,
)

TABLE: dict[str, Element] = {
    "mujoco": Element(harmless("the model"), attrs({"model": LABEL})),
    "include": Element(harmless("its file's elements are checked as if written in its place"), attrs({"file": FILES})),
    "replicate": Element(refused("replicated trees: one cart-pendulum is modelled")),
    "compiler": Element(
        harmless("compiler settings"),
        attrs(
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
        attrs(
            {
                "mode useexisting uselimit accel maxforce timeconst timestep inttotal interval tolrange": harmless(
                    "used only by muscles"
                )
            }
        ),
    ),
    "option": Element(
        harmless("simulation options"),
        attrs(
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
    "option/flag": Element(harmless("simulation switches"), OPTION_FLAGS),
    "size": Element(
        harmless("memory sizes"),
        attrs(
            {
                "memory njmax nconmax nstack nuserdata nkey nuser_body nuser_jnt nuser_geom nuser_site nuser_cam "
                "nuser_tendon nuser_actuator nuser_sensor": harmless("memory and user-data sizes")
            }
        ),
    ),
    "statistic": Element(
        harmless("scales"),
        attrs({"meanmass meaninertia meansize extent center": harmless("the viewer's and the solver's scales")}),
    ),
    "visual": Element(LOOK),
    "default": Element(
        harmless("a defaults class: its values are checked as they are written"), attrs({"class": LABEL})
    ),
    "custom": Element(harmless("user data: MuJoCo's physics does not read it")),
    "custom/numeric": Element(harmless("user data"), attrs({"name size data": LABEL})),
    "custom/text": Element(harmless("user data"), attrs({"name data": LABEL})),
    "custom/tuple": Element(harmless("user data"), attrs({"name": LABEL})),
    "tuple/element": Element(harmless("user data"), attrs({"objtype objname prm": LABEL})),
    "extension": Element(harmless("declares plugins: only an element that uses one acts")),
    "extension/plugin": Element(harmless("declares a plugin"), attrs({"plugin": LABEL})),
    "plugin/instance": Element(harmless("a plugin's configuration"), attrs({"name": LABEL})),
    "instance/config": Element(
        honoured("the configuration of the plugin that uses it"),
        attrs({"key value": honoured("the plugin's parameters (the pid's kp, kd, slewmax), run by MuJoCo")}),
    ),
    "asset": Element(harmless("assets: only an element that uses one acts")),
    "asset/mesh": Element(
        COMPILED,
        attrs(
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
    "asset/hfield": Element(CONTACT, attrs({"name content_type file nrow ncol elevation size": CONTACT})),
    "asset/skin": Element(LOOK, attrs({"name file vertex texcoord face inflate material rgba group": LOOK})),
    "asset/texture": Element(LOOK, attrs({TEXTURE: LOOK})),
    "asset/material": Element(LOOK, attrs({MATERIAL: LOOK})),
    "material/layer": Element(LOOK, attrs({"texture role": LOOK})),
    "asset/model": Element(refused("a model to attach: one cart-pendulum is modelled")),
    "body": Element(
        COMPILED,
        attrs(
            {
                "name childclass user": LABEL,
                POSE: COMPILED,
                "mocap": harmless("a mocap body is fixed, or moved by mocap_pos, which no run sets"),
                "gravcomp": unless("zero", "none", "gravity compensation: the analytic model has full gravity"),
                "sleep simple fuse": harmless("hints to the engine: sleeping is refused (flag sleep)"),
            }
        ),
    ),
    "body/inertial": Element(COMPILED, attrs({f"{POSE} mass diaginertia fullinertia": COMPILED})),
    "body/joint": Element(COMPILED, JOINT_RULES),
    "body/freejoint": Element(
        harmless("a free body beside the cart-pendulum (one on its path is refused by invpend_mj.model.extract)"),
        attrs({"name group": LABEL, "align": harmless("the free joint's frame")}),
    ),
    "body/geom": Element(COMPILED, GEOM),
    "geom/plugin": Element(refused("a geom plugin: its geometry or forces are unknown to the analytic model")),
    "body/site": Element(harmless("a frame"), SITE),
    "body/camera": Element(VIEW, attrs({CAMERA: VIEW})),
    "body/light": Element(VIEW, attrs({LIGHT: VIEW})),
    "body/flexcomp": Element(refused("deformable bodies: " + NOT_MODELLED)),
    "body/plugin": Element(refused("a body plugin (passive forces): " + NOT_MODELLED)),
    "body/attach": Element(refused("an attached model: one cart-pendulum is modelled")),
    "body/frame": Element(
        COMPILED,
        attrs(
            {
                "name childclass": LABEL,
                POSE: COMPILED,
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
        attrs({"name class geom1 geom2 condim friction solref solimp solreffriction margin gap adhesion": CONTACT}),
    ),
    "contact/exclude": Element(harmless("removes contacts"), attrs({"name body1 body2": harmless("removes contacts")})),
    **{
        key: Element(refused("deformable bodies: " + NOT_MODELLED))
        for key in (
            "deformable deformable/flex deformable/skin flex/contact flex/edge flex/elasticity skin/bone "
            "flexcomp/contact flexcomp/edge flexcomp/elasticity flexcomp/pin flexcomp/plugin"
        ).split()
    },
    "equality": Element(harmless("a section: its constraints are refused")),
    **{
        f"equality/{kind}": Element(refused("an equality constraint: " + NOT_MODELLED))
        for kind in ("connect", "weld", "joint", "tendon", "flex", "flexstrain")
    },
    "tendon": Element(harmless("a section")),
    "tendon/spatial": Element(TENDON_PATH, TENDON),
    "tendon/fixed": Element(TENDON_PATH, TENDON),
    "spatial/site": Element(
        TENDON_PATH,
        attrs(
            {
                "site": TENDON_PATH,
                "capstan": unless("zero", "none", "capstan friction on a tendon: the analytic model has none"),
            }
        ),
    ),
    "spatial/geom": Element(
        TENDON_PATH,
        attrs(
            {
                "wrapchain geom sidesite turns": TENDON_PATH,
                "capstan": unless("zero", "none", "capstan friction on a tendon: the analytic model has none"),
            }
        ),
    ),
    "spatial/pulley": Element(TENDON_PATH, attrs({"divisor": TENDON_PATH})),
    "fixed/joint": Element(TENDON_PATH, attrs({"joint coef": TENDON_PATH})),
    "actuator": Element(harmless("a section")),
    **{
        f"actuator/{kind}": ACTUATOR_RULES
        for kind in ("general", "motor", "position", "velocity", "intvelocity", "damper", "pid")
    },
    "actuator/plugin": PLUGIN_ACTUATOR,
    **{
        f"actuator/{kind}": Element(refused(f"a {kind} actuator: its dynamics are unknown to the analytic model"))
        for kind in ("orientation", "cylinder", "muscle", "adhesion", "dcmotor")
    },
    "sensor": Element(SENSOR),
    "sensor/plugin": Element(refused("a sensor plugin: what it computes is unknown")),
    "keyframe": Element(harmless("stored states")),
    "keyframe/key": Element(
        honoured("a stored state: runs start at the equilibrium; the key 'hover' is the aircraft's operating point"),
        attrs(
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

SENSOR_ATTRIBUTES = (
    "name noise cutoff nsample interp interval delay user site joint tendon actuator body camera data objtype objname "
    "reftype refname enclosed geom1 geom2 body1 body2 site1 site2 subtree1 subtree2 num reduce geom mesh datatype "
    "needstage dim"
)
TABLE.update({f"sensor/{kind}": Element(SENSOR, attrs({SENSOR_ATTRIBUTES: SENSOR})) for kind in SENSORS.split()})
TABLE.update({f"visual/{part}": Element(LOOK, attrs({names: LOOK})) for part, names in VISUAL.items()})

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
