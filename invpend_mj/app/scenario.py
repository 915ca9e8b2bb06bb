"""A scenario: model + design + run configuration, executed with its log, linear twin and summary.

This is what ``invpend run`` and ``invpend reproduce`` execute: design the law on the
document's analytic model (or the MJCF's linearisation for a user's file), run it on the
MuJoCo plant, optionally write the MCAP log as it runs, run the linear twin, summarise.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from invpend_mj.analysis import convergence
from invpend_mj.controllers import StateFeedback
from invpend_mj.design import laws, options
from invpend_mj.documents import plant_of
from invpend_mj.errors import InputError
from invpend_mj.io import files, mcaplog
from invpend_mj.linear import analytic, lagrangian, linearize
from invpend_mj.model import upright
from invpend_mj.model.plant import Plant, load_plant
from invpend_mj.sim import metrics, observer, record, simulate, steps
from invpend_mj.sim.signals import Reference
from invpend_mj.sim.simulate import RunConfig, RunResult
from invpend_mj.sim.twin import Twin


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run to execute.

    Attributes
    ----------
    model : str
        Bundled model name or MJCF path.
    controller : str
        Design name (``controllers.DESIGNS``).
    options : dict
        Keyword options of the design (poles, omega_z, setpoint_state, ...).
    nozzle, limits, rate_limiter : str
        Aircraft switches (``bundled.load``).
    timestep : float or None
        Physics timestep, s (None: the model's).
    config : RunConfig
        Duration, initial state, reference, pushes, noise, control period.
    law : StateFeedback or None
        A law to run instead of designing one (e.g. a document's printed gains).
    slider, hinge : str or None
        The joints of the plant in the model (``--slider``, ``--hinge``; None: the only ones).
    """

    model: str
    controller: str
    options: dict = field(default_factory=dict)
    nozzle: str = "servo"
    limits: str = "position_rate"
    rate_limiter: str = "native"
    timestep: float | None = None
    config: RunConfig = field(default_factory=RunConfig)
    law: StateFeedback | None = None
    slider: str | None = None
    hinge: str | None = None


@dataclass
class Outcome:
    """What executing a scenario gives: the plant, law, record, the twin's response (or None) and summary."""

    plant: Plant
    law: StateFeedback
    result: RunResult
    twin: dict[str, np.ndarray] | None
    summary: metrics.RunSummary


def check_reference(law: StateFeedback, *, setpoint_m: float | None, step: float | None) -> str | None:
    """Refuse a reference for a law that has no reference input, a cart set point for a law whose reference is
    not a position, and a step (``--step-N``) for one whose reference is; return what a step of another unit than
    N means (doc 001's r in 1/s^2), or None."""
    if setpoint_m is not None and step is not None:
        raise InputError("--setpoint-m and --step-N: give one reference, not both")
    given = "--setpoint-m" if setpoint_m is not None else "--step-N" if step is not None else None
    if given is not None and law.k_r == 0 and law.k_i == 0:
        raise InputError(
            f"{given}: {law.name} has no reference input (k_r = 0): it regulates its states to 0; for a cart set "
            f"point use --controller pole-placement or pole-placement-integral with --setpoint-m, or start the cart "
            f"away from 0 with --x0-m"
        )
    if setpoint_m is not None and law.reference_unit != "m":
        raise InputError(
            f"--setpoint-m: {law.name} takes its reference in {law.reference_unit}, not a cart "
            f"position; give a step of it with --step-N"
        )
    if step is not None and law.reference_unit == "m":
        raise InputError(f"--step-N: {law.name} takes a cart set point in m; use --setpoint-m")
    if step is not None and law.reference_unit != "N":
        return (
            f"{law.name}'s reference r is in {law.reference_unit}: --step-N {step:g} steps r by {step:g} "
            f"{law.reference_unit}"
        )
    return None


def for_run(
    model: str,
    controller: str,
    given: dict[str, object],
    config: RunConfig,
    *,
    setpoint_m: float | None,
    step_N: float | None,
    timestep: float | None,
    slider: str | None = None,
    hinge: str | None = None,
    **switches: str,
) -> tuple[Scenario, str | None]:
    """Return what ``invpend run`` executes, and a note on what its reference means (or None).

    ``given`` are the design options the user gave (``options.design_options``); a cart set point
    asks pole-placement for eq (2.26)'s reference scaling; the law is designed here, and the
    reference (``setpoint_m`` or ``step_N``, into ``config``) checked against the law's unit.
    """
    opts = options.design_options(controller, given)
    if setpoint_m is not None and controller == "pole-placement":
        opts["setpoint_state"] = "x"
    with options.naming(given):
        law = laws.design_law(model, controller, opts, slider=slider, hinge=hinge)
    note = check_reference(law, setpoint_m=setpoint_m, step=step_N)
    value = next((v for v in (setpoint_m, step_N) if v is not None), 0.0)
    config = replace(config, reference=Reference(value))
    scenario = Scenario(
        model, controller, opts, **switches, timestep=timestep, config=config, law=law, slider=slider, hinge=hinge
    )
    return scenario, note


def linear_plant(plant: Plant) -> tuple[analytic.LinearModel, dict[str, np.ndarray]] | None:
    """Return the MuJoCo linearisation of a cart-pendulum (or chain) plant and its push columns (None if
    free-flying)."""
    found = plant.chain  # the cart and its links as the plant found them (None: a free airframe)
    if found is None:
        return None
    mj, key = plant.model, upright.equilibrium_key(plant.model)
    joints, signs = found.joints, [1.0, *found.signs]
    cart = found if len(found.links) == 1 else None
    lin = linearize.cartpole(mj, found, key=key) if cart is not None else lagrangian.linearised(mj, found)
    pushes = {
        target: linearize.push_column(mj, joints, signs, body, key=key, cart=cart)
        for target, body in (("cart", plant.cart_body), ("pendulum", plant.pendulum_body))
    }
    return lin, pushes


def effects(scenario: Scenario, plant: Plant) -> str:
    """Return what a scenario's MuJoCo run includes beyond the linear model, in words: the rigid body's
    nonlinearity, and the actuator's limits and dynamics as the plant has them."""
    parts = ["rigid-body nonlinearity"]
    if plant.drive == "force":
        limit = plant.force_limit
        parts.append(f"the +-{limit:g} N force limit" if math.isfinite(limit) else "no force limit")
    else:
        parts.append(
            {
                "position_rate": "the +-20 deg nozzle limit and its 60 deg/s rate limit",
                "position": "the +-20 deg nozzle limit",
                "none": "|Z| <= T (the nozzle angle unbounded)",
            }[scenario.limits]
        )
        parts.append("the 400/(s^2+40s+400) nozzle servo" if scenario.nozzle == "servo" else "an ideal nozzle")
    return "; ".join(parts)


def run_metadata(scenario: Scenario, plant: Plant, law: StateFeedback) -> dict[str, str]:
    """Return the ``run`` metadata record of a scenario's log."""
    cfg = scenario.config
    doc = plant_of(scenario.model)
    return mcaplog.string_map(
        model=str(scenario.model),
        controller=law.name,
        law=law.law,
        gains={
            "states": list(law.states),
            "K": law.K,
            "K_unit": "N per SI unit of each state",
            "k_r": law.k_r,
            "k_r_unit": f"N per {law.reference_unit}",
            "k_i": law.k_i,
            "integral_of": law.integral_of,
            "document_gains": law.gains,
        },
        parameters=doc.as_dict() if doc is not None else {},
        initial_state=dict(cfg.initial),
        reference={
            "kind": cfg.reference.kind,
            "value": cfg.reference.value,
            "t0_s": cfg.reference.t0,
            "unit": law.reference_unit,
        },
        timestep_s=plant.model.opt.timestep,
        control_period_s=cfg.control_period,
        duration_s=cfg.duration,
        disturbances=[asdict(d) for d in cfg.disturbances],
        noise_std=dict(cfg.noise.std) if cfg.noise else {},
        estimator=_estimator_json(cfg),
        actuation_delay_s=cfg.actuation_delay,
        seed=cfg.seed,
        nozzle=scenario.nozzle,
        limits=scenario.limits,
        rate_limiter=scenario.rate_limiter,
        record_schema=record.SCHEMA,
        versions=files.versions(),
        **{k: v for k, v in (("slider", scenario.slider), ("hinge", scenario.hinge)) if v is not None},
    )


def _estimator_json(cfg: RunConfig) -> dict:
    """The run's sensors and observer for its metadata ({} when the law reads the state)."""
    est = cfg.estimator
    if est is None:
        return {}
    sensors = est.sensors
    return {
        **observer.to_json(est.observer),
        "counts": dict(sensors.counts),
        "measure_delay_s": sensors.delay,
        "start": est.start,
    }


def open_log(path: str | Path, scenario: Scenario, plant: Plant, law: StateFeedback) -> mcaplog.McapWriter:
    """Return the MCAP writer of a scenario's log: the record's topics, the ``run`` metadata, the MJCF attached."""
    estimator = scenario.config.estimator
    return mcaplog.McapWriter(
        path,
        columns=simulate.columns(plant, law, estimator),
        topics=record.topics(
            plant.model,
            nozzle=plant.drive == "nozzle",
            reference_unit=law.reference_unit,
            pushed=bool(scenario.config.disturbances),
            states=plant.state_names,
            measured=estimator.sensors.measured if estimator is not None else None,
        ),
        metadata={"run": run_metadata(scenario, plant, law)},
        attachments=[(f"{Path(plant.source).stem}.xml", "application/xml", plant.xml.encode())],
    )


def execute(
    scenario: Scenario,
    *,
    mcap_path: str | Path | None = None,
    progress: Callable[[float], None] | None = None,
    with_twin: bool = True,
    keep: bool = True,
    error_estimate: bool = False,
) -> Outcome:
    """Design, run, log (if ``mcap_path``), run the linear twin, summarise; streamed, and kept if ``keep``
    (else the outcome's record and twin hold no samples, and memory does not grow with the duration).
    ``error_estimate``: first run the scenario at h / 4 (its law held over the same control period) and give
    theta's discretisation error estimate (invpend_mj.analysis.convergence) in the summary."""
    pick: dict = dict(slider=scenario.slider, hinge=scenario.hinge)
    law = scenario.law or laws.design_law(scenario.model, scenario.controller, scenario.options, **pick)
    switches: dict = dict(nozzle=scenario.nozzle, limits=scenario.limits, rate_limiter=scenario.rate_limiter, **pick)
    plant = load_plant(scenario.model, timestep=scenario.timestep, **switches)
    config = scenario.config
    estimate = None
    if error_estimate:
        h = plant.model.opt.timestep
        finer = load_plant(scenario.model, timestep=h / convergence.FINER, **switches)
        trace = convergence.Trace(2, convergence.FINER)  # theta: after t_s and x_m (invpend_mj.sim.record)
        held = replace(config, control_period=config.control_period or h)  # the law as the run holds it
        simulate.run(finer, law, held, sinks=[trace], keep=False)
        estimate = convergence.Difference(2, trace.array())
    if config.reference.value != 0 and law.k_r == 0 and law.k_i == 0:
        raise InputError(
            f"{law.name}: this law has no reference input (k_r = 0); for a cart set "
            f"point use pole-placement (reference scaling) or pole-placement-integral"
        )
    names, h = simulate.columns(plant, law, config.estimator), plant.model.opt.timestep
    linear = linear_plant(plant) if with_twin else None
    twin = None
    if linear is not None:
        nc = steps.control_steps(config.control_period, h)
        twin = Twin(linear[0], law, config, names, h, nc, linear[1], keep=keep)
    with metrics.Summary(
        names,
        h,
        reference_unit=law.reference_unit,
        force_limit=plant.force_limit,
        offset_deg=plant.equilibrium_offset_deg,
        integrator=linearize.integrator_name(plant.model),
    ) as summary:
        sinks: list[record.Sink] = [summary] + ([twin] if twin is not None else []) + ([estimate] if estimate else [])
        if mcap_path is None:
            result = simulate.run(plant, law, config, sinks=sinks, keep=keep, progress=progress)
        else:
            with open_log(mcap_path, scenario, plant, law) as writer:
                result = simulate.run(plant, law, config, sinks=[writer, *sinks], keep=keep, progress=progress)
        if twin is not None:
            twin.finish()
        error_est = None
        if estimate is not None:
            error_est = convergence.run_estimate(estimate.max, convergence.order(plant.model))
        figures = summary.finish(result, twin.max_abs_diff if twin is not None else None, error_est)
    return Outcome(plant, law, result, twin.response() if twin is not None and keep else None, figures)
