"""Grey-box identification of a cart-pendulum's physical parameters from a record (``invpend identify``).

The model is MuJoCo itself: each parameter set is the start model with the edits of ``sweep grid --vary``
(invpend_mj.model.variants), simulated with ``mujoco.rollout`` from the recorded force on the cart. An inverted pendulum
driven open loop diverges from any error, so the record is cut into segments of SEGMENT_S, each simulated from its
own initial state (x, theta, x_dot, theta_dot), fitted with the parameters (simulation error per segment, a form of
multiple shooting). scipy's ``least_squares`` minimises the residuals, each output weighted by its noise;
its Jacobian comes from finite differences of the rollouts. Parameter standard deviations and correlations come
from the Jacobian and the residual at the optimum. The record's last quarter is held out: its segments' initial
states are fitted with the parameters fixed, and the rms of what remains is the validation error.

Before the fit, the sensitivity of the outputs to the parameters (with what the initial states can explain removed)
says whether the record can determine them: a direction in which the parameters could move by more than
MAX_RELATIVE_STD with the fit worse by no more than the noise is refused, naming the parameters along it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from scipy.optimize import least_squares

from invpend_mj.analysis.identify_data import Record
from invpend_mj.analysis.identify_sim import Diverged, Simulator, noise_estimate
from invpend_mj.errors import InputError
from invpend_mj.model import variants
from invpend_mj.model.extract import find_cartpole
from invpend_mj.model.plant import Plant

NAMES = variants.CART
"""The parameters identify fits (``--fit``; default all): sweep grid's names of a cart-pendulum."""
UNITS = {"M_kg": "kg", "m_kg": "kg", "l_m": "m", "b_Nspm": "N s/m", "servo_omega_radps": "rad/s"}
MAX_RELATIVE_STD = 0.1
"""A record determines a parameter if the noise leaves it (or any combination of the parameters) less uncertain
than this fraction of its value."""
MAX_RMS_OVER_NOISE = 1.5
"""The fit's acceptance: each output's rms at the optimum over the noise std the record shows (its second
differences) at most this. A model that explains the record leaves its noise, a ratio of 1 within
1/sqrt(2 rows) (1 % for 6000 rows); 1.5 means an error of the model as large as the noise itself
(sqrt(1.5^2 - 1) = 1.1 noise std), which the parameters would absorb and their std would not include."""
VALIDATION = 0.25
"""Fraction of the record held out (its end)."""
HEAD_S = 0.1
"""Validation: each held-out segment's initial state is fitted to its first HEAD_S only; the rest is predicted."""


@dataclass
class Result:
    """What a fit found (``to_json`` is the JSON of ``invpend identify --json``)."""

    names: tuple[str, ...]
    start: np.ndarray
    scale: np.ndarray
    value: np.ndarray
    std: np.ndarray
    correlation: np.ndarray
    outputs: tuple[str, ...]
    noise: np.ndarray
    fit_rms: np.ndarray
    validation_rms: np.ndarray
    start_validation_rms: np.ndarray
    identifiable: dict
    curves: dict
    recorded_on: str = ""
    """The model an MCAP log's run metadata names (text output only; empty for a CSV)."""

    def to_json(self) -> dict:
        per = lambda rms: {o: float(v) for o, v in zip(self.outputs, rms)}  # noqa: E731
        return {
            "parameters": {
                n: {"value": float(v), "std": float(s), "start": float(s0), "unit": UNITS[n]}
                for n, v, s, s0 in zip(self.names, self.value, self.std, self.start)
            },
            "correlation": {
                a: {b: float(c) for b, c in zip(self.names, row)} for a, row in zip(self.names, self.correlation)
            },
            "fit": {"rms": per(self.fit_rms), "noise": per(self.noise)},
            "validation": {"rms": per(self.validation_rms), "start_rms": per(self.start_validation_rms)},
            "identifiable": self.identifiable,
        }


def _fit_states(sim: Simulator, values, guess, weights) -> np.ndarray:
    """The segments' initial states that fit best with the parameters fixed at ``values``."""
    r = least_squares(
        lambda s: sim.residual(values, s.reshape(-1, 4), weights),
        guess.ravel(),
        jac=lambda s: sim.jacobian(values, s.reshape(-1, 4), weights, parameters=False),
        method="lm",
    )
    return r.x.reshape(-1, 4)


def scales(names: tuple[str, ...], start: np.ndarray, cart) -> np.ndarray:
    """Each parameter's scale, what "relative" means for it: its start, and for a cart friction that starts at
    0 (or below it) 0.1 (M + m) N s/m (the friction that slows the whole plant by 10 % of its speed per second)."""
    floor = {"b_Nspm": 0.1 * (cart.M + cart.m)}
    return np.array([max(abs(v), floor.get(n, 0.0)) for n, v in zip(names, start)])


def _determinable(sim: Simulator, start, scale, states, weights, names) -> dict:
    """The sensitivity check: the rank and condition of the parameters' sensitivity (per relative change, in
    units of the noise, what the initial states explain removed); raise InputError naming what cannot be told."""
    jac = sim.jacobian(start, states, weights)
    p = len(names)
    jp, js = jac[:, :p] * scale, jac[:, p:]
    q, _ = np.linalg.qr(js)
    jp = jp - q @ (q.T @ jp)
    _, sv, vt = np.linalg.svd(jp, full_matrices=False)
    weak = sv * MAX_RELATIVE_STD < 1.0  # a relative change of MAX_RELATIVE_STD along it moves the fit < 1 noise
    info = {
        "rank": int(np.sum(~weak)),
        "of": p,
        "condition": float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf"),
        "singular_values": [float(v) for v in sv],
        "max_relative_std": MAX_RELATIVE_STD,
    }
    if weak.any():
        alone = [n for i, n in enumerate(names) if np.linalg.norm(jp[:, i]) * MAX_RELATIVE_STD < 1.0]
        together = [names[i] for i in range(p) if np.any(np.abs(vt[weak, i]) > 0.3)]
        if alone:
            named, why = alone, ("changes" if len(alone) == 1 else "change") + " the outputs by less than their noise"
        elif len(together) > 1:
            named, why = together, "move the outputs only together"
        else:
            named, why = together, "moves the outputs only as the other parameters and initial states can"
        raise InputError(
            f"the record: cannot determine {', '.join(named)} to {100 * MAX_RELATIVE_STD:g} % ({', '.join(named)} "
            f"{why}: too little excitation, or fit fewer with --fit)"
        )
    return info


def identify(record: Record, model: str, plant: Plant, names: tuple[str, ...] = NAMES) -> Result:
    """Fit ``names`` of ``plant`` (loaded from ``model``: its values are the start) to ``record``."""
    if len(plant.hinges) > 1 or plant.drive != "force":
        raise InputError(f"--model {model}: identify fits a single pendulum on a cart driven by a force")
    cart = find_cartpole(plant.model, plant.source, slider=plant.slider, hinge=plant.hinges[0]).params
    start = np.array([cart.as_dict()[n] for n in names])
    variants.check(plant, dict(zip(names, start)))
    split = int(len(record.t) * (1 - VALIDATION))
    scale = scales(names, start, cart)
    sim = Simulator(model, plant, record, names, scale, slice(0, split))
    held = Simulator(model, plant, record, names, scale, slice(split, len(record.t)))
    weights = 1.0 / noise_estimate(sim.y)
    start_states = _fit_states(sim, start, sim.initial_guess(record), weights)
    try:
        identifiable = _determinable(sim, start, scale, start_states, weights, names)
    except InputError as exc:
        raise InputError(f"{record.source}: {str(exc).removeprefix('the record: ')}") from None
    p = len(names)
    lower = np.array([0.0 if n == "b_Nspm" else 1e-6 for n in names])
    per = np.concatenate([scale, np.ones(start_states.size)])
    fit = least_squares(
        lambda z: sim.residual(z[:p] * scale, z[p:].reshape(-1, 4), weights),
        np.concatenate([start / scale, start_states.ravel()]),
        jac=lambda z: sim.jacobian(z[:p] * scale, z[p:].reshape(-1, 4), weights) * per,
        bounds=(np.concatenate([lower / scale, np.full(start_states.size, -np.inf)]), np.inf),
        method="trf",
        x_scale="jac",
    )
    values, states = fit.x[:p] * scale, fit.x[p:].reshape(-1, 4)
    identifiable = identifiable | {"converged": bool(fit.success), "iterations": int(fit.njev or 0)}
    if not fit.success:
        raise InputError(
            f"{record.source}: the fit did not converge ({fit.message}); the record may not fit this model's structure"
        )
    jac = sim.jacobian(values, states, weights)
    resid = sim.residual(values, states, weights)
    cov = np.linalg.pinv(jac.T @ jac)[:p, :p] * float(resid @ resid) / max(1, resid.size - jac.shape[1])
    std = np.sqrt(np.diag(cov))
    head = max(3, round(HEAD_S / record.h))
    held_weights = weights * (np.arange(held.n) < head)[None, :, None]
    predicted = {}
    for label, v, fitted_states in (("fitted", values, states), ("start", start, start_states)):
        on_held = held.simulate(v, _fit_states(held, v, held.initial_guess(record), held_weights))
        predicted[label] = (sim.simulate(v, fitted_states), on_held)
    rms = lambda r: np.sqrt(np.mean(r**2, axis=(0, 1)))  # noqa: E731
    flat = lambda a, b: np.concatenate([a.reshape(-1, a.shape[-1]), b.reshape(-1, b.shape[-1])])  # noqa: E731
    return Result(
        names=tuple(names),
        start=start,
        scale=scale,
        value=values,
        std=std,
        correlation=cov / np.outer(std, std),
        outputs=sim.outputs,
        noise=1.0 / weights,
        fit_rms=rms(predicted["fitted"][0] - sim.y),
        validation_rms=rms((predicted["fitted"][1] - held.y)[:, head:]),
        start_validation_rms=rms((predicted["start"][1] - held.y)[:, head:]),
        identifiable=identifiable,
        curves={
            "t": flat(sim.t[..., None], held.t[..., None])[:, 0],
            "recorded": flat(sim.y, held.y),
            **{label: flat(*pair) for label, pair in predicted.items()},
            "split_s": float(record.t[split]),
        },
    )


def accept(result: Result, source: str) -> Result:
    """Return ``result`` if the fit explains the record (each output's rms within MAX_RMS_OVER_NOISE of its noise)
    and determines each parameter (its std at most MAX_RELATIVE_STD of its scale), else refuse it naming them."""
    for name, rms, noise in zip(result.outputs, result.fit_rms, result.noise):
        if not rms <= MAX_RMS_OVER_NOISE * noise:
            raise InputError(
                f"{source}: the fit leaves {name} an rms {rms / noise:.3g} times the noise the record shows ({rms:.3g} "
                f"over {noise:.3g}; accepted: at most {MAX_RMS_OVER_NOISE:g}): the model does not explain the record "
                "(another model's record, a time column not the rows' times, a force the record does not hold)"
            )
    relative = result.std / result.scale
    loose = [f"{n} (std {100 * r:.3g} %)" for n, r in zip(result.names, relative) if not r <= MAX_RELATIVE_STD]
    if loose:
        raise InputError(
            f"{source}: cannot determine {', '.join(loose)} to {100 * MAX_RELATIVE_STD:g} % (the fit leaves "
            f"{'them' if len(loose) > 1 else 'it'} that uncertain: more excitation or outputs, or fit fewer with --fit)"
        )
    return result


def from_options(log: str, model: str, plant: Plant, fit: str | None) -> Result:
    """``invpend identify``: read ``log`` and fit ``fit`` (comma-separated names; None: the model's default) of
    ``plant`` (loaded from ``model``): a cart-pendulum's (this module) or the aircraft's nozzle servo
    (invpend_mj.analysis.identify_servo)."""
    from invpend_mj.analysis import identify_data, identify_servo

    nozzle = plant.drive == "nozzle"
    if nozzle and plant.chain is None:
        raise InputError(
            f"--model {model}: a free airframe; identify takes a single pendulum on a cart driven by a force, or an "
            "aircraft with doc 000's nozzle on the slide and hinge of vectored_nozzle_aircraft"
        )
    names = tuple(n.strip() for n in fit.split(",")) if fit else ((identify_servo.NAME,) if nozzle else NAMES)
    takes = (identify_servo.NAME,) if nozzle else NAMES
    if not set(names) <= set(takes):
        wrong = next(n for n in names if n not in takes)
        raise InputError(
            f"--fit {fit}: {wrong} is not a parameter identify fits on {model} (it fits {', '.join(takes)})"
        )
    record = identify_servo.read(log) if nozzle else identify_data.read(log)
    if not math.isclose(record.t[1] - record.t[0], plant.model.opt.timestep, rel_tol=1e-6):
        raise InputError(
            f"{log}: its rows are {record.t[1] - record.t[0]:g} s apart, {model}'s timestep is "
            f"{plant.model.opt.timestep:g} s; expected a record of one row per model step"
        )
    joints = {mujoco.mj_id2name(plant.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(plant.model.njnt)}
    if record.joints and set(record.joints) != joints:
        raise InputError(
            f"{log}: recorded on {record.model} (joints {', '.join(record.joints)}), not a model of --model {model}'s "
            f"structure (joints {', '.join(sorted(joints))})"
        )
    try:
        if isinstance(record, identify_servo.NozzleRecord):
            result = identify_servo.identify_servo(record, model, plant)
        else:
            result = identify(record, model, plant, names)
    except Diverged as exc:
        raise InputError(
            f"{log}: a simulation of the fit diverged ({exc}): the record does not fit {model}'s structure"
        ) from None
    return replace(accept(result, log), recorded_on=record.model)


def format_result(result: Result) -> str:
    """The fit as text: each parameter's value, std and start; the rms of the fit and of the validation."""
    lines = [
        f"{n}: {v:.6g} +- {s:.2g} {UNITS[n]} (start {s0:.6g}" + (f", {100 * (v / s0 - 1):+.2f} %)" if s0 else ")")
        for n, v, s, s0 in zip(result.names, result.value, result.std, result.start)
    ]
    if result.recorded_on:
        lines.insert(0, f"record: a run on {result.recorded_on}")
    ident = result.identifiable
    lines.append(f"sensitivity rank {ident['rank']} of {ident['of']}, condition {ident['condition']:.3g}")
    for label, rms in (("fit", result.fit_rms), ("validation (last quarter)", result.validation_rms)):
        lines.append(f"{label} rms: " + ", ".join(f"{o} {v:.3g}" for o, v in zip(result.outputs, rms)))
    lines.append(
        "starting model's validation rms: "
        + ", ".join(f"{o} {v:.3g}" for o, v in zip(result.outputs, result.start_validation_rms))
    )
    return "\n".join(lines)


def figure(result: Result, title: str):
    """The figure of a fit: each output recorded, fitted and as the starting model gives it over time (the held-out
    quarter marked), the fit's residuals, and each parameter's change from its start with its 3 sigma band."""
    from matplotlib.figure import Figure

    from invpend_mj.io.plots import STYLE

    c, n = result.curves, len(result.outputs)
    fig = Figure(figsize=(9, 2.3 * (2 * n + 1) + 0.7), dpi=110)
    axes = fig.subplots(2 * n + 1, 1, squeeze=False)[:, 0]
    shown = {"x_m": ("x", "mm", 1e3), "theta_rad": ("theta", "mrad", 1e3), "nozzle_angle_rad": ("nozzle", "mrad", 1e3)}
    for j, name in enumerate(result.outputs):
        label, unit, k = shown[name]
        ax, res = axes[j], axes[n + j]
        ax.plot(c["t"], k * c["recorded"][:, j], ".", color="0.55", ms=1.5, label="recorded")
        ax.plot(c["t"], k * c["start"][:, j], label="starting model", **STYLE["linear"])
        ax.plot(c["t"], k * c["fitted"][:, j], label="fitted model", **STYLE["mujoco"])
        res.plot(
            c["t"],
            k * (c["fitted"][:, j] - c["recorded"][:, j]),
            ".",
            ms=1.5,
            color="tab:blue",
            label="fitted model less recorded",
        )
        for a, ylabel in ((ax, f"{label} ({unit})"), (res, f"{label} residual ({unit})")):
            a.axvline(c["split_s"], color="0.35", ls=(0, (4, 3)), lw=1.0, label="validation starts (held out)")
            a.set_ylabel(ylabel)
            a.set_xlabel("time (s)")
            a.grid(alpha=0.3)
            a.legend(fontsize=8, loc="upper right")
    ax = axes[-1]
    change = 100 * (result.value - result.start) / result.scale
    band = 300 * result.std / result.scale
    ax.errorbar(
        range(len(result.names)),
        change,
        yerr=band,
        fmt="o",
        capsize=6,
        color="tab:blue",
        label="fitted value, with its 3 sigma band",
    )
    ax.axhline(0, color="tab:orange", ls="--", label="starting model")
    ax.set_xticks(range(len(result.names)), [f"{nm} ({UNITS[nm]})" for nm in result.names])
    zero = [n for n, s0 in zip(result.names, result.start) if s0 == 0]
    ax.set_ylabel("change from start (%)" + (f"\n({', '.join(zero)} from 0: % of 0.1 (M + m))" if zero else ""))
    ax.set_xlabel("parameter")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig
