"""Designs on a model, set beside its document's printed gains: what ``invpend design`` reports.

The design runs on the analytic model by default (``plant="analytic"``: the document's for a
bundled document model, for a user's MJCF the one its extracted parameters give, as ``invpend
validate`` shows it) or on the MJCF's linearisation (``plant="mujoco"``); either way the
closed-loop poles are reported on both models.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import control
import numpy as np

from invpend_mj.controllers import CHAIN_DESIGNS, DESIGNS, StateFeedback
from invpend_mj.controllers.checks import DesignError
from invpend_mj.controllers.three_state import STATES as THREE_STATES
from invpend_mj.controllers.three_state import from_thesis_units, law_from_gains
from invpend_mj.conventions import reorder
from invpend_mj.documents import DESIGNED_ON, PLANTS, doc000, doc001, doc002
from invpend_mj.errors import InputError
from invpend_mj.linear import analytic, lagrangian, linearize
from invpend_mj.model import bundled, upright
from invpend_mj.model.chain import Chain
from invpend_mj.model.extract import find_chain, free_airframe
from invpend_mj.model.plant import nozzle_actuator, plant_from_model, same_model
from invpend_mj.model.upright import equilibrium_line


def relative_difference(printed, computed):
    """Return (printed - computed) / |computed| (floats or arrays); nan where computed is 0."""
    printed, computed = np.asarray(printed, dtype=float), np.asarray(computed, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(computed != 0, (printed - computed) / np.abs(computed), np.nan)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class PrintedGain:
    """A gain the document prints (a number, or a vector in the document's ``order`` of states) beside the computed
    one, in ``unit``, and their relative difference (printed - computed) / |computed|."""

    printed: float | list[float]
    computed: float | list[float]
    unit: str
    rel_diff: float | list[float]
    order: tuple[str, ...] = ()

    def to_json(self) -> dict:
        out = {"printed": self.printed, "computed": self.computed, "unit": self.unit, "rel_diff": self.rel_diff}
        return {**out, "order": list(self.order)} if self.order else out


@dataclass(frozen=True)
class Printed:
    """The document's printed gains beside the computed ones, and what the printed ones give: the poles doc 002's
    printed K places, the closed loop doc 001's printed gains give and which of them disagree (past 1e-3)."""

    gains: dict[str, PrintedGain] = field(default_factory=dict)
    K_poles: list[complex] | None = None
    closed_loop_polynomial: list[float] | None = None
    closed_loop_poles: list[complex] | None = None
    inconsistent: list[str] | None = None

    def to_json(self) -> dict:
        out: dict[str, object] = {name: g.to_json() for name, g in self.gains.items()}
        for key, value in (
            ("printed_K_poles", self.K_poles),
            ("printed_closed_loop_polynomial", self.closed_loop_polynomial),
            ("printed_closed_loop_poles", self.closed_loop_poles),
            ("inconsistent", self.inconsistent),
        ):
            if value is not None:
                out[key] = value
        return out


def printed_comparison(controller: str, law: StateFeedback, plant: analytic.LinearModel) -> Printed:
    """Return the document's printed gains beside the computed ones, and what the printed ones give."""
    if controller == "pd-aircraft":
        g = law.gains
        return Printed(
            {
                name: PrintedGain(
                    doc000.PRINTED[name], g[key], unit, float(relative_difference(doc000.PRINTED[name], g[key]))
                )
                for name, key, unit in (("P", "P_N_per_rad", "N/rad"), ("D", "D_Ns_per_rad", "N s/rad"))
            }
        )
    if controller == "three-state":
        mine = law.gains["thesis_units"]
        units = {"H1": "1/s^2", "H2": "1/s", "H3": "1/(ft s)", "C": "lbf s^2"}
        gains = {
            k: PrintedGain(v, mine[k], units[k], float(relative_difference(v, mine[k])))
            for k, v in doc001.PRINTED_GAINS.items()
        }
        H, C = from_thesis_units(doc001.PRINTED_GAINS)
        printed_law = law_from_gains(plant, H, C)
        sub = plant.subset(THREE_STATES)
        Kp = np.array([printed_law.K[plant.states.index(s)] for s in THREE_STATES])
        closed = sub.A - sub.B[:, [0]] @ Kp[None, :]
        return Printed(
            gains,
            closed_loop_polynomial=np.poly(closed).tolist(),
            closed_loop_poles=np.sort_complex(np.linalg.eigvals(closed)).tolist(),
            inconsistent=[k for k, g in gains.items() if np.max(np.abs(g.rel_diff)) > 1e-3],
        )
    if controller == "pole-placement":
        mine = reorder(law.K, law.states, doc002.ORDER)
        printed = np.array(doc002.PRINTED_K)
        A, B = reorder(plant.A, plant.states, doc002.ORDER), reorder(plant.B, plant.states, doc002.ORDER)
        K = PrintedGain(
            printed.tolist(),
            mine.tolist(),
            "N per SI state unit",
            relative_difference(printed, mine).tolist(),
            tuple(doc002.ORDER),
        )
        return Printed(
            {"K_doc_order": K}, K_poles=np.sort_complex(np.linalg.eigvals(A - B @ printed[None, :])).tolist()
        )
    return Printed()


def force_limit(model: str, mj, cart: Chain) -> float | None:
    """Return the largest |force| the model's actuator can put on the cart both ways, N (None if unlimited
    or there is no actuator): the plant's tightest limit (``plant.Plant.force_range``)."""
    if cart.force_range is None and nozzle_actuator(mj) is None:
        return None
    limit = plant_from_model(mj, model, "", chain=cart).force_limit
    return limit if math.isfinite(limit) else None


def chain_models(mj, links: Chain, controller: str, options: dict):
    """Return (analytic, MuJoCo) linear models and the force limit (N, or None) of a chain of links on a cart,
    or raise InputError for a law that exists only for a single pendulum (or a default it cannot take)."""
    if controller not in CHAIN_DESIGNS:
        raise InputError(
            f"--controller {controller}: a law for a single pendulum; a chain of {len(links.links)} links "
            f"takes {', '.join(CHAIN_DESIGNS)}"
        )
    if controller.startswith("pole-placement") and "poles" not in options:
        extra = 1 if controller == "pole-placement-integral" else 0
        raise InputError(
            f"--controller {controller} on a chain of {len(links.links)} links: give its "
            f"{len(links.states) + extra} closed-loop poles with --poles (the documents' poles are for one pendulum)"
        )
    lo, hi = links.force_range or (-math.inf, math.inf)
    limit = min(-lo, hi)
    return lagrangian.state_space(links), lagrangian.linearised(mj, links), limit if math.isfinite(limit) else None


def peak_force(law: StateFeedback, plant: analytic.LinearModel, *, theta0: float, duration: float = 10.0) -> float:
    """Return max |u| of the linear closed loop from theta(0) = theta0 (rad), r = 0, over ``duration`` s."""
    sys = law.closed_loop(plant)
    x0 = np.zeros(sys.nstates)
    x0[1] = theta0  # the pendulum's theta, a chain's first link's (invpend_mj.conventions)
    t = np.linspace(0.0, duration, 2001)
    with np.errstate(over="ignore", invalid="ignore"):  # a loop that diverges asks for an infinite force
        resp = control.initial_response(sys, T=t, X0=x0)
    return float(np.abs(resp.outputs[-1]).max())


@dataclass(frozen=True)
class Design:
    """A design on a model (``invpend design``): the law, the model it was designed on, its closed-loop
    poles on the analytic and MuJoCo models, the document's printed gains beside the computed ones, and
    the peak force of the linear loop from ``theta0_rad`` against the actuator's limit."""

    model: str
    controller: str
    plant: str
    """"analytic" or "mujoco": the model the design ran on."""
    law: StateFeedback
    design_model: analytic.LinearModel
    poles_analytic: list[complex]
    """Closed-loop poles on the analytic model: the document's, or for a user's MJCF the one its
    extracted parameters give (``invpend validate``)."""
    poles_mujoco: list[complex]
    printed: Printed
    """The document's printed gains beside the computed ones, and what the printed ones give."""
    peak_force_N: float
    theta0_rad: float
    force_limit_N: float | None
    equilibrium_offset_deg: float | list[float]
    """The upright equilibrium's hinge angle less the hinge's qpos0 (``chain.Chain.equilibrium_offsets``); per hinge
    for a chain."""
    integrator: str
    timestep_s: float
    """The model's integrator and physics step, as its runs use them."""

    def to_json(self) -> dict:
        """Return the design as ``--json`` writes it: the law flattened to its fields."""
        law = self.law
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("law", "design_model")}
        out["printed"] = self.printed.to_json()
        out.update(
            {
                "law": law.law,
                "states": list(law.states),
                "K": law.K,
                "k_r": law.k_r,
                "k_i": law.k_i,
                "integral_of": law.integral_of,
                "reference_unit": law.reference_unit,
                "gains": law.gains,
                "poles_design": list(law.poles),
            }
        )
        return out


def design(
    model: str,
    controller: str,
    *,
    plant: str = "analytic",
    slider: str | None = None,
    hinge: str | None = None,
    theta0: float = math.radians(2.0),
    **options,
) -> Design:
    """Design ``controller`` on ``model`` and return the :class:`Design` that ``invpend design`` prints."""
    if controller not in DESIGNS:
        raise InputError(f"--controller {controller}: unknown (known: {', '.join(DESIGNS)})")
    if plant not in ("analytic", "mujoco"):
        raise InputError(f"--plant {plant}: expected analytic or mujoco")
    mj = bundled.load_model(model)
    if slider is None and hinge is None and free_airframe(mj) is not None:
        return design(flown_as(model, mj), controller, plant=plant, theta0=theta0, **options)
    doc = PLANTS.get(model)
    offset: float | list[float]
    cart = find_chain(mj, str(bundled.model_path(model)), slider=slider, hinge=hinge)
    if len(cart.links) > 1:
        analytic_lin, mujoco_lin, limit = chain_models(mj, cart, controller, options)
        offset = [math.degrees(v) for v in cart.equilibrium_offsets]  # zeros: a chain stands upright at qpos0
    else:
        mujoco_lin = linearize.cartpole(mj, cart, key=upright.equilibrium_key(mj))
        analytic_lin = analytic.state_space(doc if doc is not None else cart.params)
        limit, offset = force_limit(model, mj, cart), math.degrees(cart.equilibrium_offset)
    design_model = analytic_lin if plant == "analytic" else mujoco_lin
    try:
        with np.errstate(all="ignore"):  # an overflow shows as a gain that is not finite, below
            law = DESIGNS[controller](design_model, **options)
    except (ArithmeticError, np.linalg.LinAlgError) as exc:
        raise DesignError(f"the design cannot be computed ({type(exc).__name__}: {exc})") from None
    gains = np.concatenate([np.ravel(law.K), [law.k_r, law.k_i]])
    if not np.all(np.isfinite(gains)):
        raise DesignError(
            f"the design's gains are not finite (K = {np.array2string(np.asarray(law.K), precision=4)}, "
            f"k_r = {law.k_r:g}, k_i = {law.k_i:g}); choose moderate design values"
        )
    return Design(
        model=model,
        controller=controller,
        plant=plant,
        law=law,
        design_model=design_model,
        poles_analytic=law.closed_loop_poles(analytic_lin).tolist(),
        poles_mujoco=law.closed_loop_poles(mujoco_lin).tolist(),
        printed=printed_comparison(controller, law, design_model) if doc is not None else Printed(),
        peak_force_N=peak_force(law, design_model, theta0=theta0),
        theta0_rad=theta0,
        force_limit_N=limit,
        equilibrium_offset_deg=offset,
        integrator=linearize.integrator_name(mj),
        timestep_s=float(mj.opt.timestep),
    )


def _poles(poles) -> str:
    return ", ".join(
        f"{complex(p).real:.6g}{complex(p).imag:+.6g}j" if abs(complex(p).imag) > 1e-12 else f"{complex(p).real:.6g}"
        for p in poles
    )


def format_design(report: Design) -> str:
    """Return a design report as text for the terminal."""
    law = report.law
    lines = [
        f"{report.controller} on {report.model} (designed on the {report.plant} model)",
        f"law: {law.law}",
        "gains:",
    ]
    for s, k in zip(law.states, law.K):
        lines.append(f"  K[{s}] = {k:.6g}")
    if law.k_r:
        lines.append(f"  k_r = {law.k_r:.6g} N per {law.reference_unit}")
    if law.k_i:
        lines.append(f"  k_i = {law.k_i:.6g} (integral of {law.integral_of} error)")
    for name, value in law.gains.items():
        if isinstance(value, (int, float, np.floating)):
            lines.append(f"  {name} = {float(value):.7g}")
        elif isinstance(value, dict) and name == "thesis_units":
            lines.append("  thesis units: " + ", ".join(f"{k} = {v:.6g}" for k, v in value.items()))
    lines.append(equilibrium_line(report.equilibrium_offset_deg))
    lines.append(f"closed-loop poles, analytic model: {_poles(report.poles_analytic)}")
    lines.append(f"closed-loop poles, MuJoCo linearisation: {_poles(report.poles_mujoco)}")
    for name, g in report.printed.gains.items():
        if g.order:
            computed = [round(float(v), 4) for v in np.ravel(g.computed)]
            diffs = [f"{d:+.2e}" for d in np.ravel(g.rel_diff)]
            lines.append(f"printed {name} ({', '.join(g.order)}): {g.printed} vs computed {computed}, rel diff {diffs}")
        else:
            lines.append(
                f"printed {name} = {g.printed:g} {g.unit} vs computed {g.computed:.7g}: rel diff {g.rel_diff:+.2e}"
            )
    printed = report.printed
    if printed.K_poles is not None:
        lines.append(f"poles the printed K places: {_poles(printed.K_poles)}")
    if printed.closed_loop_polynomial is not None and printed.closed_loop_poles is not None:
        c = printed.closed_loop_polynomial
        lines.append(
            f"printed gains give s^3 + {c[1]:.6g} s^2 + {c[2]:.6g} s + {c[3]:.6g} "
            f"(poles {_poles(printed.closed_loop_poles)}); "
            f"inconsistent: {', '.join(printed.inconsistent or []) or 'none'}"
        )
    lines.append(
        f"peak |u| of the linear loop from theta0 = {report.theta0_rad:.4g} rad: "
        f"{report.peak_force_N:.4g} N (actuator limit "
        f"{'unknown' if report.force_limit_N is None else format(report.force_limit_N, '.5g') + ' N'})"
    )
    return "\n".join(lines)


def warnings(report: Design) -> list[str]:
    """Return what a user should hear of a design report: an unstable closed loop (its right-half-plane
    poles), a peak force from theta0 beyond the actuator's limit."""
    out = []
    poles = np.asarray(report.law.poles, dtype=complex)
    unstable = poles[poles.real > 1e-9 * max(1.0, np.abs(poles).max())]
    if unstable.size:
        out.append(
            f"the closed loop is unstable: poles {np.array2string(unstable, precision=4)} in the right half-plane"
        )
    limit = report.force_limit_N
    if limit is not None and report.peak_force_N > limit:
        out.append(
            f"from theta0 = {math.degrees(report.theta0_rad):g} deg the linear design asks for "
            f"{report.peak_force_N:.4g} N, more than the actuator's {limit:.4g} N"
        )
    return out


def draw_root_locus(report: Design, path) -> None:
    """Write the root locus PNG of a root-locus design's model, with doc 002 Task 1's PD and PID poles marked."""
    from invpend_mj.controllers import root_locus_pd, root_locus_pid
    from invpend_mj.controllers.root_locus import root_locus_figure
    from invpend_mj.io.files import write_atomic
    from invpend_mj.io.plots import save

    lin = report.design_model
    laws = [root_locus_pd(lin), root_locus_pid(lin)]
    write_atomic(path, lambda tmp: save(root_locus_figure(lin, laws), tmp))


def flown_as(model: str, mj) -> str:
    """Return the pendulum model a free airframe's law is designed on (``documents.DESIGNED_ON``: doc 000's airframe
    flies its pendulum's design), the airframe recognised by its compiled model, whether named or given by its
    file; refuse another free airframe, which has no pendulum model to design on."""
    for free, pendulum in DESIGNED_ON.items():
        if same_model(mj, bundled.load_model(free)):
            return pendulum
    raise InputError(
        f"{bundled.model_path(model)}: a free airframe; its law is designed on the pendulum it flies as, which only "
        f"doc 000's airframe ({', '.join(DESIGNED_ON)}) has: design on a cart-pendulum model"
    )


def design_law(
    model: str, controller: str, options: dict, *, slider: str | None = None, hinge: str | None = None
) -> StateFeedback:
    """Design ``controller`` for ``model`` on its analytic model: its document's, or the one a user's
    MJCF's extracted parameters give (the plant ``slider`` and ``hinge`` pick in it)."""
    return design(model, controller, slider=slider, hinge=hinge, **options).law


def design_model(
    model: str, controller: str, options: dict, *, slider: str | None = None, hinge: str | None = None
) -> analytic.LinearModel:
    """Return the linear model :func:`design_law` designs on (an estimator is designed on it too)."""
    return design(model, controller, slider=slider, hinge=hinge, **options).design_model
