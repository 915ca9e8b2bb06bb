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
    """Plot a region-of-attraction report (``invpend sweep roa``): bars along theta0, and its map if any."""
    plt = _pyplot()
    has_map = "map" in report
    fig, axes = plt.subplots(1, 2 if has_map else 1, figsize=(12 if has_map else 7, 4.8), dpi=120)
    axes = np.atleast_1d(axes)
    ax = axes[0]
    cases = list(report["roa_deg"])
    values = [report["roa_deg"][c] for c in cases]
    bars = ax.barh(cases, values, color="tab:blue")
    for bar, v in zip(bars, values):
        ax.text(v, bar.get_y() + bar.get_height() / 2, f" {v:.2f}°", va="center")
    ax.set_xlabel("largest initial angle θ0 brought back (deg), θ̇0 = 0")
    ax.set_title(f"{report['controller']} on {report['model']}: region of attraction\n"
                 f"(|θ| ≤ 1° over the last second of {report['duration_s']:g} s; resolution "
                 f"{report['resolution_deg']:g}°)", fontsize=9)
    ax.set_xlim(0, max(values) * 1.25)
    ax.invert_yaxis()
    ax.grid(axis="x", alpha=0.3)
    if has_map:
        m = report["map"]
        ax = axes[1]
        th, w = np.asarray(m["theta0_deg"]), np.asarray(m["theta_dot0_degps"])
        ax.pcolormesh(th, w, np.asarray(m["brought_back"]), cmap="RdYlGn", vmin=0, vmax=1, shading="nearest")
        ax.plot([], [], "s", color="green", label="brought back")
        ax.plot([], [], "s", color="firebrick", label="not brought back")
        roa = report["roa_deg"].get(m["case"])
        if roa is not None:
            ax.plot([-roa, roa], [0, 0], "k|", ms=14, mew=2, label=f"±{roa:.2f}° along θ0")
        ax.set_xlabel("initial angle θ0 (deg)")
        ax.set_ylabel("initial rate θ̇0 (deg/s)")
        ax.set_title(f"case {m['case']}: {len(th)} x {len(w)} grid", fontsize=9)
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)
