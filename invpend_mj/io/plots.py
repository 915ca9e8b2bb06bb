"""PNG figures of runs and sweeps (matplotlib, Agg): labelled axes with units, legends in words, document values marked.

Each function builds a ``matplotlib.figure.Figure`` (no pyplot state, nothing to close) and :func:`save` writes
it. Sizes are chosen for the report's column (at most 1100 px wide, shown at about 770-1070 px), so that ticks
and legends stay readable where the figure is displayed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

MAX_WIDTH_PX = 1100
"""The widest figure: the report's column, so that no figure is scaled down much where it is shown."""


def save(fig: Figure, path: str | Path) -> None:
    """Write ``fig`` as a PNG (white background: it reads the same on a dark page)."""
    fig.savefig(path, format="png", facecolor="white")


def svg(fig: Figure) -> bytes:
    """Return ``fig`` as SVG (report.html's figures: sharp at any zoom and on paper): text as paths, so no font
    is needed to show it; no date and fixed ids, so the same figure gives the same bytes."""
    import io

    import matplotlib

    out = io.BytesIO()
    with matplotlib.rc_context({"svg.fonttype": "path", "svg.hashsalt": "invpend-mj"}):
        fig.savefig(out, format="svg", facecolor="white", metadata={"Date": None})
    return out.getvalue()


def roa_figure(report: dict, labels: dict[str, str] | None = None) -> Figure:
    """Plot a region-of-attraction report (``invpend sweep roa``): bars along theta0, and its map if any.

    ``labels``: the cases' names in words (default the case keys). An optional ``bounds_deg`` (case -> deg) is
    drawn as markers on the bars (doc 000's static bounds); an optional ``certificate`` (case -> its JSON,
    ``roa.certificate_json``) as a darker inner bar, the certified reach, and the map's
    ``certified_boundary_deg`` as the certified region's outline.
    """
    labels = labels or {}
    has_map = "map" in report
    fig = Figure(figsize=(10 if has_map else 7.5, 4.8), dpi=105)
    axes = fig.subplots(1, 2 if has_map else 1, squeeze=False)[0]
    ax = axes[0]
    cases = list(report["roa_deg"])
    values = [report["roa_deg"][c] for c in cases]
    bars = ax.barh([labels.get(c, c) for c in cases], values, color="tab:blue", label="sampled (MuJoCo runs)")
    certified = {c: j["theta0_deg"] for c, j in report.get("certificate", {}).items() if "theta0_deg" in j}
    if certified:
        ax.barh(
            [labels.get(c, c) for c in cases],
            [certified.get(c, 0.0) for c in cases],
            height=0.4,
            color="navy",
            label="certified (Lyapunov, limits included)",
        )
    bounds = report.get("bounds_deg", {})  # optional: an analytic upper bound per case
    label_bound: str | None = "static bound atan(Z_max/(m g))"
    for i, (c, bar, v) in enumerate(zip(cases, bars, values)):
        if c in bounds:
            ax.plot([bounds[c]], [i], "kD", ms=6, label=label_bound)
            label_bound = None  # one legend entry
        label = f"  {v:.2f}°" + (f" (bound {bounds[c]:.2f}°)" if c in bounds else "")
        label += f", certified {certified[c]:.2f}°" if c in certified else ""
        ax.text(max(v, bounds.get(c, v)), bar.get_y() + bar.get_height() / 2, label, va="center", fontsize=9)
    if bounds or certified:
        ax.legend(loc="lower right", fontsize=9)
    ax.set_xlabel(
        "largest initial angle θ0 brought back (deg), θ̇0 = 0"
        if report.get("links", 1) == 1
        else "largest initial angle of link 1, θ1(0), brought back (deg); the other links straight, at rest"
    )
    ax.set_title(
        f"{report['controller']} on {report['model']}: region of attraction\n"
        f"(|θ| ≤ 1° over the last second of {report['duration_s']:g} s; resolution "
        f"{report['resolution_deg']:g}°)",
        fontsize=10,
    )
    ax.set_xlim(0, max(values + list(bounds.values())) * (1.6 if bounds else 1.25) * (1.3 if certified else 1.0))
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
        if "certified_boundary_deg" in m:
            edge = np.asarray(m["certified_boundary_deg"])
            ax.plot(edge[:, 0], edge[:, 1], color="navy", lw=2, label="certified region (edge)")
        roa = report["roa_deg"].get(m["case"])
        if roa is not None:
            ax.plot([-roa, roa], [0, 0], "k|", ms=14, mew=2, label=f"±{roa:.2f}° along θ0")
        chain = report.get("links", 1) > 1
        ax.set_xlabel("initial angle of link 1, θ1(0) (deg)" if chain else "initial angle θ0 (deg)")
        ax.set_ylabel("initial angle of link 2 relative to link 1, θ2(0) (deg)" if chain else "initial rate θ̇0 (deg/s)")
        ax.set_title(f"{labels.get(m['case'], m['case'])}: {len(th)} × {len(w)} grid", fontsize=10)
        ax.legend(loc="upper right", fontsize=9)
    fig.tight_layout()
    return fig


STYLE = {
    "mujoco": dict(color="tab:blue", lw=1.8),
    "linear": dict(color="tab:orange", lw=1.4, ls="--"),
    "other": dict(color="tab:green", lw=1.6),
    "other2": dict(color="tab:purple", lw=1.4),
    "other3": dict(color="tab:brown", lw=1.2, ls="-."),
}
"""Line styles by role: MuJoCo (nonlinear) solid blue, analytic (linear) dashed orange, comparisons others."""
MARKERS = ("D", "s", "^", "v", "o", "P")
"""A document's printed points, one marker shape each in the order given (black, open)."""


def time_panels(title: str, panels: list[dict], *, xlabel: str = "time (s)") -> Figure:
    """Plot stacked panels sharing the time axis.

    Each panel: ``ylabel``; ``lines``: (t, y, label, role) with role a key of STYLE;
    optional ``hlines``: (value, label) drawn dashed grey (limits, a document's value);
    optional ``marks``: (t, y, label) a document's printed points, each its own black marker (MARKERS);
    optional ``inset``: ((t0, t1), (y0, y1)) a magnified view of that box, where curves overlap;
    optional ``right``: (label, forward, inverse) a second y axis in another unit (forward maps the left's).
    """
    fig = Figure(figsize=(9, 2.7 * len(panels) + 0.7), dpi=110)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        targets = [ax]
        if "inset" in panel:
            (t0, t1), (y0, y1) = panel["inset"]
            inset = ax.inset_axes((0.3, 0.22, 0.32, 0.7))
            inset.set_xlim(t0, t1)
            inset.set_ylim(y0, y1)
            inset.tick_params(labelsize=8)
            inset.grid(alpha=0.3)
            ax.indicate_inset_zoom(inset, edgecolor="0.3")
            targets.append(inset)
        for target in targets:
            for t, y, label, role in panel["lines"]:
                target.plot(t, y, label=label if target is ax else None, **STYLE[role])
            for k, (t, y, label) in enumerate(panel.get("marks", [])):
                marker = MARKERS[k % len(MARKERS)]
                shown = label if target is ax else None
                target.plot([t], [y], marker, color="k", mfc="none", mew=1.6, ms=8, label=shown)
        for value, label in panel.get("hlines", []):
            ax.axhline(value, color="0.35", ls=(0, (4, 3)), lw=1.0, label=label if label else None)
        if "right" in panel:
            label, forward, inverse = panel["right"]
            ax.secondary_yaxis("right", functions=(forward, inverse)).set_ylabel(label)
        ax.set_ylabel(panel["ylabel"])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=9, loc=panel.get("legend", "best"))
    axes[-1, 0].set_xlabel(xlabel)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


def design_charts(charts: dict, chosen: dict, title: str, quantity: str) -> Figure:
    """Plot one of doc 001's Figure 6 charts against omega_n, one curve per xi, one panel per z (3 x 2 grid).

    ``charts[z][xi]`` = (omega_n array, peak array, settling array); ``quantity`` "peak" or "settling";
    ``chosen`` = dict(z, omega_n, xi, peak, settling) is marked.
    """
    column = {"peak": 1, "settling": 2}[quantity]
    ylabel = {"peak": "peak of θ for a unit step (rad)", "settling": "2 % settling time (s)"}[quantity]
    zs = list(charts)
    fig = Figure(figsize=(10, 6.4), dpi=110)
    axes = fig.subplots(2, (len(zs) + 1) // 2, sharex=True, squeeze=False).ravel()
    for ax, z in zip(axes, zs):
        for xi, curves in charts[z].items():
            ax.plot(curves[0], curves[column], lw=1.4, label=f"ξ = {xi:g}")
        if z == chosen["z"]:
            label = f"chosen: ω_n = {chosen['omega_n']:g} rad/s, ξ = {chosen['xi']:g}"
            ax.plot([chosen["omega_n"]], [chosen[quantity]], "kD", ms=8, label=label)
            ax.legend(fontsize=9)
        ax.set_title(f"z = {z:g} (1/s)", fontsize=10)
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    for ax in axes[len(zs) - (len(zs) + 1) // 2 :]:
        ax.set_xlabel("ω_n (rad/s)")
    for ax in axes[:: (len(zs) + 1) // 2]:
        ax.set_ylabel(ylabel)
    axes[0].legend(fontsize=9)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return fig


GRID_LABELS = {
    "theta0_deg": "initial angle theta0 (deg)",
    "theta_dot0_degps": "initial rate theta_dot0 (deg/s)",
    "x0_m": "initial cart position x0 (m)",
    "M_kg": "cart mass M (kg)",
    "m_kg": "pendulum mass m (kg)",
    "l_m": "pivot to centre of mass l (m)",
    "b_Nspm": "cart friction b (N s/m)",
    "thrust_N": "thrust T (N)",
    "nozzle_limit_deg": "nozzle limit (deg)",
    "nozzle_rate_degps": "nozzle rate limit (deg/s)",
    "servo_omega_radps": "nozzle servo frequency (rad/s)",
    "omega_z": "design frequency omega_z (rad/s)",
    "seed": "noise seed",
}
"""A grid's varied names in words, with units (others are shown by name)."""


def grid_figure(columns: dict[str, list], varied: list[str], title: str) -> Figure:
    """Plot a grid sweep's table (``grid.Grid.columns``) over one varied name (settling time and peak |theta| as
    lines, the runs that fell or reached the slide's end marked) or two (a heatmap of the settling time, those and
    invalid points marked)."""
    settling = np.array([np.nan if v is None else v for v in columns["settling_time_s"]], dtype=float)
    stop = np.array(columns["stop"], dtype=object)
    fell = (stop == "fell") | (stop == "end-stop")
    failed = stop != "finished"
    label = lambda name: str(GRID_LABELS.get(name, name))
    if len(varied) == 1:
        fig = Figure(figsize=(7.5, 5.2), dpi=105)
        top, bottom = fig.subplots(2, 1, sharex=True)
        x = np.array(columns[varied[0]], dtype=float)
        peak = np.array([np.nan if v is None else abs(v) for v in columns["peak_rad"]], dtype=float)
        ok = ~failed
        top.plot(x[ok], settling[ok], "o-", color="tab:blue", label="settling time (2 % of the peak)")
        bottom.plot(x[ok], np.degrees(peak[ok]), "o-", color="tab:green", label="peak |theta|")
        for ax in (top, bottom):
            if fell.any():
                ax.axvline(x[fell][0], color="tab:red", lw=0.8, ls="--")
            ax.grid(alpha=0.3)
        if fell.any():
            top.plot(
                x[fell],
                np.zeros(fell.sum()),
                "x",
                color="tab:red",
                label="fell or reached the slide's end (no settling time)",
            )
        top.set_ylabel("settling time (s)")
        bottom.set_ylabel("peak |theta| (deg)")
        bottom.set_xlabel(label(varied[0]))
        top.legend(loc="best", fontsize=8)
        bottom.legend(loc="best", fontsize=8)
        top.set_title(title, fontsize=10)
        fig.tight_layout()
        return fig
    fig = Figure(figsize=(7.5, 5.6), dpi=105)
    ax = fig.subplots()
    a = sorted(set(columns[varied[0]]), key=float)
    b = sorted(set(columns[varied[1]]), key=float)
    grid = np.full((len(a), len(b)), np.nan)
    lost = np.zeros((len(a), len(b)), dtype=bool)
    for i, (u, v) in enumerate(zip(columns[varied[0]], columns[varied[1]])):
        grid[a.index(u), b.index(v)] = settling[i]
        lost[a.index(u), b.index(v)] = failed[i]
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", interpolation="nearest")
    fig.colorbar(image, ax=ax, label="settling time (s), 2 % of the peak")
    for axis, values in ((ax.xaxis, b), (ax.yaxis, a)):  # a cell per value, labelled with it
        shown = range(0, len(values), max(1, len(values) // 8))
        axis.set_ticks(list(shown), [f"{float(values[k]):.4g}" for k in shown])
    jj, ii = np.meshgrid(np.arange(len(b)), np.arange(len(a)))
    if lost.any():
        ax.plot(jj[lost], ii[lost], "x", color="tab:red", ms=6, label="fell, reached the slide's end or did not finish")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel(label(varied[1]))
    ax.set_ylabel(label(varied[0]))
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
