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

from invpend_mj.analytic import LinearModel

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


def plot_root_locus(plant: LinearModel, laws: list[StateFeedback], path) -> None:
    """Write a PNG of the root loci of the PD and PID loops with the chosen poles marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a, b = _plant(plant)
    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    gains = np.concatenate([np.linspace(0, 1, 400), np.logspace(0, 1.5, 300)])
    colors = {"root-locus-pd": "tab:blue", "root-locus-pid": "tab:green"}
    for law in laws:
        g = law.gains
        Kd, Kp = g["Kd_Ns_per_rad"], g["Kp_N_per_rad"]
        Ki = g.get("Ki_N_per_rads", 0.0)
        locus = []
        for k in gains:  # scale all gains together: the locus of the chosen controller's shape
            poly = [1.0, b * k * Kd, b * k * Kp - a] if Ki == 0 else [1.0, b * k * Kd, b * k * Kp - a, b * k * Ki]
            locus.append(np.roots(poly))
        for branch in np.array(locus).T:
            ax.plot(branch.real, branch.imag, ".", ms=1.5, color=colors[law.name])
        ax.plot([], [], "-", color=colors[law.name], label=f"{law.name} locus (gain x k, k >= 0)")
        p = np.array(law.poles)
        p = p[np.abs(p) > 1e-9]
        ax.plot(p.real, p.imag, "x", ms=10, mew=2, color=colors[law.name], label=f"{law.name} chosen poles")
    ax.plot([-np.sqrt(a), np.sqrt(a)], [0, 0], "ko", mfc="none", ms=8, label="open-loop poles ±√a")
    ax.set_xlim(-25, 10)  # the chosen poles and the imaginary axis; far branches run off-frame
    ax.set_ylim(-15, 15)
    ax.axvline(0, color="0.5", lw=0.8)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("real part (1/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    ax.set_title("Doc 002 Task 1: root locus of theta/u = -1/(M l) / (s^2 - (M+m) g/(M l))")
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)
