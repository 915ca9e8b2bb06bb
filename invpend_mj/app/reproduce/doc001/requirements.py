"""Document 001's chapter VII requirements read again: M_p <= 0.2 rad, T_s < 1 s and "the minimum gains".

The thesis picks omega_n = 10, xi = 0.6, z = 5 from Figure 6's charts as the design that meets M_p <= 0.2 (rad)
and T_s < 1 (sec) "with the minimum gains setting needed for the three state variables". Here the closed loop
s / ((s + z)(s^2 + 2 xi omega_n s + omega_n^2)) (eq (32)) is searched over a grid of (z, omega_n, xi): each
point's unit-step response (the impulse response of 1 / den, from its three simple poles' residues) against
both requirements, and its gains H1, H2, H3 from the closed-loop polynomial (eq (36), C = -m1 l). A design
"uses less gain" than the thesis's when every |H_i| is smaller; the search's figure of merit is the largest
ratio |H_i| / |H_i(thesis)|, below 1 for such a design.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from invpend_mj.controllers.three_state import gains_for, target_polynomial, to_thesis_units
from invpend_mj.documents.doc001 import DOC, QUOTES, SOURCE, SPEC

MP_RAD = 0.2
"""Chapter VII: M_p <= .2 (rad)."""
TS_S = 1.0
"""Chapter VII: T_s < 1 (sec), the 2 % settling time (last |theta| > 0.02 x its peak)."""
Z_GRID = np.arange(0.5, 8.01, 0.5)
OMEGA_GRID = np.arange(2.0, 12.01, 0.5)
XI_GRID = np.arange(0.3, 0.951, 0.05)
"""The search's grid: Figure 6's middle charts (z = 0.5 to 8), omega_n 2 to 12 rad/s, xi 0.3 to 0.95 (below 1,
so that the three poles stay simple)."""
T_STEP = 4e-3
T_END = 3.0
"""The responses are sampled every T_STEP s to T_END s; past T_END the sum of the modes' magnitudes bounds them
(a design is kept only if that bound is inside the band too: the search can only be conservative)."""


@dataclass(frozen=True)
class Design:
    """One point of the search: its (z, omega_n, xi), unit-step peak (rad), 2 % settling time (s, to T_STEP) and
    gains in the thesis's units (H1 1/s^2, H2 1/s, H3 1/(ft s))."""

    z: float
    omega_n: float
    xi: float
    peak: float
    settling: float
    gains: dict[str, float]


def step_figures(z: np.ndarray, omega_n: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return each design's unit-step peak |theta| (rad), its 2 % settling time (s; inf where it does not settle
    inside T_END, or its tail's bound leaves the band) and whether it is feasible by both requirements."""
    wd = omega_n * np.sqrt(1 - xi**2)
    p = -xi * omega_n + 1j * wd  # the complex pair's upper pole
    r_z = 1.0 / ((z + p) * (z + np.conj(p))).real  # residue of 1/den at -z: 1 / ((-z - p)(-z - p*))
    r_p = 1.0 / ((p + z) * (p - np.conj(p)))  # residue at p
    t = np.arange(0.0, T_END + T_STEP / 2, T_STEP)
    y = r_z[:, None] * np.exp(-z[:, None] * t) + 2 * (r_p[:, None] * np.exp(p[:, None] * t)).real
    peak = np.abs(y).max(axis=1)
    outside = np.abs(y) > 0.02 * peak[:, None]
    last = len(t) - 1 - np.argmax(outside[:, ::-1], axis=1)
    tail = np.abs(r_z) * np.exp(-z * T_END) + 2 * np.abs(r_p) * np.exp(-xi * omega_n * T_END)
    settled = (~outside[:, -1]) & (tail <= 0.02 * peak)
    settling = np.where(settled, t[np.minimum(last + 1, len(t) - 1)], np.inf)
    return peak, settling, settled & (peak <= MP_RAD) & (settling < TS_S)


def search(lin) -> tuple[Design, Design, float]:
    """Return the thesis's design, the grid's design of least gain (the smallest largest ratio |H_i| /
    |H_i(thesis)|) that meets both requirements, and the largest unit-step peak on the grid (rad)."""
    zz, ww, xx = (a.ravel() for a in np.meshgrid(Z_GRID, OMEGA_GRID, XI_GRID, indexing="ij"))
    peak, settling, ok = step_figures(zz, ww, xx)
    targets = np.array([target_polynomial(*v) for v in zip(zz, ww, xx)])
    H, C = gains_for(lin, targets)
    thesis_H, _ = gains_for(lin, target_polynomial(SPEC["z"], SPEC["omega_n"], SPEC["xi"]))
    ratio = np.max(np.abs(H) / np.abs(thesis_H), axis=1)
    best = int(np.argmin(np.where(ok, ratio, np.inf)))
    point = (round(float(zz[best]), 6), round(float(ww[best]), 6), round(float(xx[best]), 6))
    found = Design(*point, peak=float(peak[best]), settling=float(settling[best]), gains=_thesis(H[best], C))
    return at(lin, SPEC["z"], SPEC["omega_n"], SPEC["xi"]), found, float(peak.max())


def at(lin, z: float, omega_n: float, xi: float) -> Design:
    """Return one design of the search's kind."""
    peak, settling, _ = step_figures(np.array([z]), np.array([omega_n]), np.array([xi]))
    H, C = gains_for(lin, target_polynomial(z, omega_n, xi))
    return Design(z, omega_n, xi, float(peak[0]), float(settling[0]), _thesis(H, C))


def _thesis(H: np.ndarray, C: float) -> dict[str, float]:
    g = to_thesis_units(H, C)
    return {k: g[k] for k in ("H1", "H2", "H3")}


def ratio(d: Design, thesis: Design) -> float:
    """Return a design's largest gain ratio to the thesis's, max |H_i| / |H_i(thesis)|."""
    return max(abs(d.gains[k]) / abs(thesis.gains[k]) for k in ("H1", "H2", "H3"))


def _words(d: Design) -> str:
    g = d.gains
    return (
        f"z = {d.z:g}, omega_n = {d.omega_n:g}, xi = {d.xi:g} (T_s = {d.settling:.3f} s, M_p = {d.peak:.3g} rad; "
        f"H1 = {g['H1']:.4g}, H2 = {g['H2']:.4g}, H3 = {g['H3']:.4g})"
    )


def isv(z: float, omega_n: float, xi: float) -> float:
    """Return the integral of the squared impulse response of s / den (eq (32)), from the closed loop's
    controllability Gramian (a Lyapunov equation), not from eq (34)."""
    import control

    sys = control.tf2ss(control.tf([1.0, 0.0], target_polynomial(z, omega_n, xi)))
    gram = control.lyap(sys.A, sys.B @ sys.B.T)
    return float((sys.C @ gram @ sys.C.T)[0, 0])


def reproduce(ctx, lin) -> None:
    """Add the claims on chapter VI's integral square value and chapter VII's requirements and 'minimum gains'
    (module docstring)."""
    c = ctx.claimer(DOC, SOURCE, QUOTES)
    z, w, xi = SPEC["z"], SPEC["omega_n"], SPEC["xi"]
    c(
        id="doc001.eq34.isv",
        label="Eq (34): the integral square value",
        quantity="ISV = 1/(4 xi omega_n (z^2 + 2 xi omega_n z + omega_n^2)) of eq (34) at the chosen design (z = 5, "
        "omega_n = 10, xi = 0.6), against the integral of the squared impulse response of eq (32) (a Lyapunov "
        "equation)",
        unit="s",
        where="eqs (31), (34)",
        analytic=1 / (4 * xi * w * (z * z + 2 * xi * w * z + w * w)),
        mujoco=None,
        note=f"the integral itself: {isv(z, w, xi):.10g}; eq (31)'s 1/(2(ab - c)) is the same expression, and it "
        "falls in each of xi, omega_n and z, as chapter VI says (so it has no optimum to seek)",
    )
    thesis, best, largest_peak = search(lin)
    nearby = at(lin, SPEC["z"], 8.0, SPEC["xi"])
    c(
        id="doc001.fig6.least_gain_ratio",
        label="Figure 6: do the chosen z, ω_n, ξ use the least gains?",
        figure="001_fig6_design_charts_settling",
        quantity="over a grid of z (0.5 to 8), omega_n (2 to 12 rad/s) and xi (0.3 to 0.95), the designs whose "
        "unit-step response meets M_p <= 0.2 rad and T_s < 1 s: the least of max |H_i| / |H_i(thesis)| (below 1: "
        "every gain lower than the thesis's)",
        unit="1",
        where="chapter VII (minimum gains)",
        analytic=ratio(best, thesis),
        note=f"the least-gain design found: {_words(best)}; the thesis's: {_words(thesis)}; on the same charts "
        f"{_words(nearby)} also meets both: the chosen design does not use the minimum gains. Grid steps 0.5, "
        f"0.5 rad/s, 0.05; responses sampled every {T_STEP * 1e3:g} ms",
    )
    c(
        id="doc001.fig6.mp_margin",
        label="Chapter VII: what M_p ≤ 0.2 rad bounds",
        figure="001_fig6_design_charts_peak",
        quantity="M_p <= 0.2 rad over the chosen design's unit-step peak of theta (the unit step of r, C r = "
        "-m1 l: 0.184 N): how many times the unit step the bound allows",
        unit="1",
        where="chapter VII (requirements)",
        analytic=MP_RAD / thesis.peak,
        note=f"the unit step's peak is {thesis.peak:.3g} rad, so the bound does not bind the chosen design; on "
        f"Figure 6's normalised charts it binds only the slowest designs (the grid's largest unit-step peak is "
        f"{largest_peak:.3g} rad, at omega_n = 2 rad/s). Read as radians of theta it fits a step of r "
        f"{MP_RAD / thesis.peak:.3g} times the unit, or the 0.2 rad initial angle of Figure 9",
    )
