"""Task 1 of doc 002 (002_48d7415e9a048277.txt): PD and PID on theta alone, from the root locus.

Plant (eq (2.12)): theta/u = -b / (s^2 - a), with b = 1/(M l) and a = (M + m) g / (M l).
Law on the error e = r - theta (r = 0 here, "a desired value of 0 degrees"):
u = -(Kp e + Kd de/dt + Ki int e) = Kp theta + Kd theta_dot + Ki int theta  for r = 0.
Closed loop: PD s^2 + b Kd s + (b Kp - a); PID s^3 + b Kd s^2 + (b Kp - a) s + b Ki.

Why a pure PI cannot stabilise theta: with Kd = 0 the closed loop is s^3 + (b Kp - a) s + b Ki,
whose s^2 coefficient is 0; a cubic with a zero coefficient always has a root with
non-negative real part (Routh: the first column holds 0), whatever Kp and Ki. The root
locus shows it: the PI's zero at -Ki/Kp and its pole at 0 leave the centroid of the
asymptotes at +Ki/(2 Kp) >= 0, so two branches stay in the right half plane.
The x states are not fed back: the cart drifts (Task 1 (d) asks to plot it).
"""

from __future__ import annotations

import numpy as np

from invpend_mj.linear.analytic import LinearModel

from .checks import DesignError
from .law import StateFeedback

PD_SPEC = {"zeta": 0.7, "omega_n": 8.0}
"""Chosen PD closed-loop poles: damping ratio 0.7 at 8 rad/s (-5.6 +- 5.71j), ~0.7 s to settle."""
PID_EXTRA_POLE = -8.0
"""Chosen third closed-loop pole of the PID, 1/s, beside the PD's pair."""


def _plant(plant: LinearModel) -> tuple[float, float]:
    i, j = plant.states.index("theta_dot"), plant.states.index("theta")
    a, b = float(plant.A[i, j]), float(-plant.B[i, 0])
    if b == 0:
        raise DesignError("the force does not reach theta (B[theta_dot] = 0)")
    return a, b


def root_locus_pd(
    plant: LinearModel, *, zeta: float = PD_SPEC["zeta"], omega_n: float = PD_SPEC["omega_n"]
) -> StateFeedback:
    """Return the PD u = Kp theta + Kd theta_dot placing s^2 + 2 zeta omega_n s + omega_n^2.

    On the root locus of L(s) = b Kd (s + Kp/Kd) / (s^2 - a) at gain Kd, the zero at
    -Kp/Kd. Kp in N/rad, Kd in N s/rad. Reads a and b off the model's theta_dot row.
    """
    a, b = _plant(plant)
    Kd, Kp = 2 * zeta * omega_n / b, (omega_n**2 + a) / b
    K = np.array([-Kp if s == "theta" else -Kd if s == "theta_dot" else 0.0 for s in plant.states])
    law = StateFeedback(
        "root-locus-pd",
        plant.states,
        K,
        law="u = -(Kp e + Kd de/dt), e = r - theta, r = 0 (Task 1 (c))",
        reference_unit="rad",
        gains={"Kp_N_per_rad": Kp, "Kd_Ns_per_rad": Kd, "zero": -Kp / Kd},
    )
    return law.with_poles(plant)


def root_locus_pid(
    plant: LinearModel,
    *,
    zeta: float = PD_SPEC["zeta"],
    omega_n: float = PD_SPEC["omega_n"],
    extra_pole: float = PID_EXTRA_POLE,
) -> StateFeedback:
    """Return the PID placing (s - extra_pole)(s^2 + 2 zeta omega_n s + omega_n^2) (Task 1 (e)).

    The integral is of theta (r = 0): xi' = 0 - theta, so u = Kp theta + Kd theta_dot - Ki xi
    with the law's k_i = -Ki and ``integral_of`` theta. Ki in N/(rad s).
    """
    a, b = _plant(plant)
    if extra_pole >= 0:
        raise DesignError(f"extra_pole = {extra_pole}: expected a stable pole < 0")
    c2, c1, c0 = np.poly([extra_pole, *np.roots([1, 2 * zeta * omega_n, omega_n**2])]).real[1:]
    Kd, Kp, Ki = c2 / b, (c1 + a) / b, c0 / b
    K = np.array([-Kp if s == "theta" else -Kd if s == "theta_dot" else 0.0 for s in plant.states])
    law = StateFeedback(
        "root-locus-pid",
        plant.states,
        K,
        k_i=-Ki,
        integral_of="theta",
        law="u = -(Kp e + Kd de/dt + Ki int e), e = r - theta, r = 0 (Task 1 (e))",
        reference_unit="rad",
        gains={"Kp_N_per_rad": Kp, "Kd_Ns_per_rad": Kd, "Ki_N_per_rads": Ki},
    )
    return law.with_poles(plant)


def pi_closed_loop_polynomial(plant: LinearModel, Kp: float, Ki: float) -> np.ndarray:
    """Return the PI loop's s^3 + 0 s^2 + (b Kp - a) s + b Ki (see the module docstring)."""
    a, b = _plant(plant)
    return np.array([1.0, 0.0, b * Kp - a, b * Ki])


NAMES = {"root-locus-pd": "PD", "root-locus-pid": "PID"}
"""The laws' names in words, for legends."""
VIEW = (25.0, 15.0)
"""The root locus figure's frame: |real part| and |imaginary part| up to these, 1/s."""


def _branches(
    denominator: np.ndarray, numerator: np.ndarray, gains: np.ndarray, view: tuple[float, float], step: float = 0.05
) -> np.ndarray:
    """Return the roots of denominator + k numerator for each gain k as continuous branches: column j is one root
    followed from gain to gain (each gain's roots matched to the previous gain's by the ordering that moves them
    least), with gains added between any two whose roots move more than ``step`` (1/s) inside the ``view``
    (|real| and |imaginary| part bounds, 1/s), where a branch speeds up (leaving the real axis, near a zero)."""
    ks = np.asarray(gains, dtype=float)
    for _ in range(20):  # each pass halves the steps that are still too wide
        ordered = _ordered(np.array([np.roots(denominator + k * numerator) for k in ks]))
        seen = (np.abs(ordered.real) <= view[0]) & (np.abs(ordered.imag) <= view[1])
        moves = np.abs(np.diff(ordered, axis=0)) * (seen[1:] | seen[:-1])
        wide = moves.max(axis=1) > step
        if not wide.any():
            break
        ks = np.sort(np.concatenate([ks, (ks[:-1][wide] + ks[1:][wide]) / 2]))
    return ordered


def _ordered(roots: np.ndarray) -> np.ndarray:
    """Return ``roots`` (one row of n roots per gain) with each row reordered to follow the row before it."""
    from itertools import permutations

    perms = np.array(list(permutations(range(roots.shape[1]))))
    # cost[i, p]: how far the roots of row i + 1 in order p are from those of row i (as it came)
    cost = np.abs(roots[1:][:, perms] - roots[:-1][:, None, :]).sum(axis=2)
    best = perms[np.argmin(cost, axis=1)]
    order, out = np.arange(roots.shape[1]), [roots[0]]
    for i, rel in enumerate(best):  # row i is shown in ``order``; row i + 1 follows it in rel[order]
        order = rel[order]
        out.append(roots[i + 1][order])
    return np.array(out)


def root_locus_figure(plant: LinearModel, laws: list[StateFeedback]):
    """Return a Figure of the root loci of the PD and PID loops: continuous branches as the loop gain k grows
    from 0 (the chosen gains at k = 1), open-loop poles ×, zeros ○, the chosen closed-loop poles ■."""
    from matplotlib.figure import Figure

    a, b = _plant(plant)
    fig = Figure(figsize=(8, 5.6), dpi=110)
    ax = fig.subplots()
    gains = np.concatenate([[0.0], np.logspace(-4, 2, 600)])
    colors = {"root-locus-pd": "tab:blue", "root-locus-pid": "tab:green"}
    for n, law in enumerate(laws):
        g, color, name = law.gains, colors[law.name], NAMES[law.name]
        big = 1.4 ** (len(laws) - 1 - n)  # the first law's markers larger: where the loops share a pole, both show
        Kd, Kp, Ki = g["Kd_Ns_per_rad"], g["Kp_N_per_rad"], g.get("Ki_N_per_rads", 0.0)
        # L(s) = k b (Kd s + Kp) / (s^2 - a) for the PD; k b (Kd s^2 + Kp s + Ki) / (s (s^2 - a)) for the PID
        numerator = np.array([Kd, Kp]) if Ki == 0 else np.array([Kd, Kp, Ki])
        denominator = np.array([1.0, 0.0, -a]) if Ki == 0 else np.array([1.0, 0.0, -a, 0.0])
        pad = np.concatenate([np.zeros(len(denominator) - len(numerator)), numerator])
        for k, branch in enumerate(_branches(denominator, b * pad, gains, VIEW).T):
            label = f"{name} locus (gains × k, k ≥ 0)" if k == 0 else None
            ax.plot(branch.real, branch.imag, "-", lw=1.6, color=color, label=label)
        poles, zeros = np.roots(denominator), np.roots(numerator)
        ax.plot(poles.real, poles.imag, "x", ms=10 * big, mew=2.2, color=color, label=f"{name} open-loop poles")
        ax.plot(zeros.real, zeros.imag, "o", ms=9 * big, mew=2, mfc="none", color=color, label=f"{name} zeros")
        p = np.array(law.poles)
        p = p[np.abs(p) > 1e-9]
        ax.plot(p.real, p.imag, "s", ms=7 * big, color=color, mec="k", label=f"{name} chosen closed-loop poles (k = 1)")
    ax.set_xlim(-VIEW[0], 10)  # the chosen poles and the imaginary axis; far branches run off-frame
    ax.set_ylim(-VIEW[1], VIEW[1])
    ax.axvline(0, color="0.5", lw=0.8)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("real part (1/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    ax.set_title("Doc 002 Task 1: root locus of θ/u = −(1/(M l)) / (s² − (M+m) g/(M l))", fontsize=11)
    ax.legend(loc="upper left", fontsize=8.5)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
