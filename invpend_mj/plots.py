"""PNG figures of runs and sweeps (matplotlib, Agg): labelled axes with units, legends, document values marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_roa(report: dict, path: str | Path) -> None:
    """Plot a region-of-attraction report (``invpend sweep roa``): bars along theta0, and its map if any.

    An optional ``bounds_deg`` (case -> deg) is drawn as markers on the bars (doc 000's static bounds).
    """
    plt = _pyplot()
    has_map = "map" in report
    fig, axes = plt.subplots(1, 2 if has_map else 1, figsize=(12 if has_map else 7, 4.8), dpi=120)
    axes = np.atleast_1d(axes)
    ax = axes[0]
    cases = list(report["roa_deg"])
    values = [report["roa_deg"][c] for c in cases]
    bars = ax.barh(cases, values, color="tab:blue")
    bounds = report.get("bounds_deg", {})  # optional: an analytic upper bound per case
    label_bound: str | None = "static bound atan(Z_max/(m g))"
    for i, (c, bar, v) in enumerate(zip(cases, bars, values)):
        if c in bounds:
            ax.plot([bounds[c]], [i], "kD", ms=6, label=label_bound)
            label_bound = None  # one legend entry
        label = f"  {v:.2f}°" + (f" (bound {bounds[c]:.2f}°)" if c in bounds else "")
        ax.text(max(v, bounds.get(c, v)), bar.get_y() + bar.get_height() / 2, label, va="center")
    if bounds:
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlabel(
        "largest initial angle θ0 brought back (deg), θ̇0 = 0"
        if report.get("links", 1) == 1
        else "largest initial angle of link 1, θ1(0), brought back (deg); the other links straight, at rest"
    )
    ax.set_title(
        f"{report['controller']} on {report['model']}: region of attraction\n"
        f"(|θ| ≤ 1° over the last second of {report['duration_s']:g} s; resolution "
        f"{report['resolution_deg']:g}°)",
        fontsize=9,
    )
    ax.set_xlim(0, max(values + list(bounds.values())) * 1.6 if bounds else max(values) * 1.25)
    ax.invert_yaxis()
    ax.grid(axis="x", alpha=0.3)
    if has_map:
        m = report["map"]
        ax = axes[1]
        ka, kb = m["axes"]
        th, w = np.asarray(m[ka]), np.asarray(m[kb])
        ax.pcolormesh(th, w, np.asarray(m["brought_back"]), cmap="RdYlGn", vmin=0, vmax=1, shading="nearest")
        ax.plot([], [], "s", color="green", label="brought back")
        ax.plot([], [], "s", color="firebrick", label="not brought back")
        roa = report["roa_deg"].get(m["case"])
        if roa is not None:
            ax.plot([-roa, roa], [0, 0], "k|", ms=14, mew=2, label=f"±{roa:.2f}° along θ0")
        chain = report.get("links", 1) > 1
        ax.set_xlabel("initial angle of link 1, θ1(0) (deg)" if chain else "initial angle θ0 (deg)")
        ax.set_ylabel("initial angle of link 2 relative to link 1, θ2(0) (deg)" if chain else "initial rate θ̇0 (deg/s)")
        ax.set_title(f"case {m['case']}: {len(th)} x {len(w)} grid", fontsize=9)
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


STYLE = {
    "mujoco": dict(color="tab:blue", lw=1.8),
    "linear": dict(color="tab:orange", lw=1.4, ls="--"),
    "other": dict(color="tab:green", lw=1.6),
    "other2": dict(color="tab:purple", lw=1.4),
    "other3": dict(color="tab:brown", lw=1.2, ls="-."),
}
"""Line styles by role: MuJoCo (nonlinear) solid blue, analytic (linear) dashed orange, comparisons others."""


def time_panels(path: str | Path, title: str, panels: list[dict], *, xlabel: str = "time (s)") -> None:
    """Plot stacked panels sharing the time axis.

    Each panel: ``ylabel``; ``lines``: (t, y, label, role) with role a key of STYLE;
    optional ``hlines``: (value, label) drawn dashed grey (limits, a document's value);
    optional ``marks``: (t, y, label) drawn as black markers (a document's printed point).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.6 * len(panels) + 0.6), dpi=110, sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        for t, y, label, role in panel["lines"]:
            ax.plot(t, y, label=label, **STYLE[role])
        for value, label in panel.get("hlines", []):
            ax.axhline(value, color="0.35", ls=(0, (4, 3)), lw=1.0, label=label if label else None)
        for t, y, label in panel.get("marks", []):
            ax.plot([t], [y], "kD", ms=6, label=label)
        ax.set_ylabel(panel["ylabel"])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc=panel.get("legend", "best"))
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def design_charts(path: str | Path, charts: dict, chosen: dict, title: str) -> None:
    """Plot doc 001 Figure 6: peak and 2 % settling time vs omega_n, one curve per xi, one column per z.

    ``charts[z][xi]`` = (omega_n array, peak array, settling array); ``chosen`` = dict(z, omega_n,
    xi, peak, settling) is marked.
    """
    plt = _pyplot()
    zs = list(charts)
    fig, axes = plt.subplots(2, len(zs), figsize=(2.6 * len(zs), 5.6), dpi=110, sharex=True)
    for j, z in enumerate(zs):
        for xi, (w, peak, settle) in charts[z].items():
            axes[0, j].plot(w, peak, lw=1.2, label=f"ξ = {xi:g}")
            axes[1, j].plot(w, settle, lw=1.2, label=f"ξ = {xi:g}")
        axes[0, j].set_title(f"z = {z:g}", fontsize=9)
        if z == chosen["z"]:
            axes[0, j].plot([chosen["omega_n"]], [chosen["peak"]], "kD", ms=7, label="chosen (ω_n 10, ξ 0.6)")
            axes[1, j].plot([chosen["omega_n"]], [chosen["settling"]], "kD", ms=7, label="chosen")
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
        axes[1, j].set_xlabel("ω_n (rad/s)")
        axes[1, j].set_yscale("log")
        axes[0, j].set_yscale("log")
    axes[0, 0].set_ylabel("peak of θ for a unit step (rad)")
    axes[1, 0].set_ylabel("2 % settling time (s)")
    axes[0, 0].legend(fontsize=6)
    axes[0, zs.index(chosen["z"])].legend(fontsize=6)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)
