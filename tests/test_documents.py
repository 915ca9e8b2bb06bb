"""The documents read once more (issue 34): each claim's verdict or value derived here independently, from the
documents' own equations with python-control, numpy and scipy, and set against results.json."""

from __future__ import annotations

import json
import math
import re

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import place_poles

from invpend_mj import units
from invpend_mj.app.reproduce.claims import rounding

# doc 001's rig (chapter VII) in SI, and its linearised state equations (26) on (theta, theta_dot, x_dot)
M1, M2, L = 2 * units.LBM_KG, 0.25 * units.LBM_KG, 8 * units.INCH_M
FRICTION, G0 = 0.013 * units.LBF_N / units.FOOT_M, units.G0
A001 = np.array([[0, 1, 0], [G0 / L * (1 + M2 / M1), 0, FRICTION / (M1 * L)], [-M2 * G0 / M1, 0, -FRICTION / M1]])
B001 = np.array([[0.0], [-1 / (M1 * L)], [1 / M1]])
C001 = -M1 * L
PRINTED_H = (214.2935, 27.7789, 15.8549 / units.FOOT_M)  # chapter VII, H3 from 1/(ft s) to 1/(m s)
PRINTED_C = -0.0414 * units.LBF_N  # chapter VII's C2, lbf s^2 to N s^2


@pytest.fixture(scope="module")
def claims(report) -> dict:
    return json.loads((report / "results.json").read_text())["claims"]


def _gains(a: float, b: float, c: float) -> np.ndarray:
    """H (SI) whose loop u = C (r - H z) gives s^3 + a s^2 + b s + c: the polynomial is affine in H."""
    poly = lambda H: np.poly(A001 - B001 @ (C001 * np.asarray(H))[None, :])[1:]
    base = poly(np.zeros(3))
    J = np.column_stack([poly(e) - base for e in np.eye(3)])
    return np.linalg.solve(J, np.array([a, b, c]) - base)


def _step(H, t, C: float = C001) -> np.ndarray:
    """theta for a unit step of r under u = C (r - H z), python-control."""
    sys = control.ss(A001 - B001 @ (C * np.asarray(H))[None, :], B001 * C, [[1, 0, 0]], 0)
    return control.step_response(sys, T=t).outputs


def _peak_settling(t, y) -> tuple[float, float]:
    """Peak |y| and the 2 % settling time (the last sample with |y| > 0.02 peak, on the line to the next)."""
    peak = np.abs(y).max()
    k = np.nonzero(np.abs(y) > 0.02 * peak)[0][-1]
    g = np.abs(y) - 0.02 * peak
    return float(peak), float(np.interp(0.0, [-g[k], -g[k + 1]], t[k : k + 2]))


def _design(z: float, wn: float, xi: float) -> np.ndarray:
    return _gains(2 * xi * wn + z, wn * wn + 2 * xi * wn * z, z * wn * wn)


def test_table1_columns_pair_with_the_gains_python_control_says(claims):
    """Table 1's 'linear' column is the exact gains' response, its 'nonlinear' the printed (H2-slipped) gains', each
    within about 1 %, and 11-13 % from the other set: the settling times' difference comes from the gains."""
    t = np.linspace(0, 3, 300_001)
    figures = {name: _peak_settling(t, _step(H, t, C)) for name, H, C in (("exact", _design(5, 10, 0.6), C001),
                                                                          ("printed", PRINTED_H, PRINTED_C))}
    table = {"linear": (5.45e-3, 0.970), "nonlinear": (5.39e-3, 0.870)}
    off = {(col, g): max(abs(p / v - 1) for p, v in zip(table[col], figures[g])) for col in table for g in figures}
    assert off["linear", "exact"] < 0.01 and off["nonlinear", "printed"] < 0.01
    assert 0.10 < off["linear", "printed"] < 0.13 and 0.10 < off["nonlinear", "exact"] < 0.13
    for col, paired in (("linear", "exact"), ("nonlinear", "printed")):
        c = claims[f"doc001.table1.{col}.off_by_gains"]
        np.testing.assert_allclose(c["analytic"], [off[col, "exact"], off[col, "printed"]], rtol=1e-3)
        assert paired in c["note"] or (paired == "printed" and "printed gains" in c["note"])
        peak, settling = claims[f"doc001.table1.{col}.peak_rad"], claims[f"doc001.table1.{col}.settling_s"]
        assert peak["analytic"] == pytest.approx(figures[paired][0], rel=1e-5)
        assert settling["analytic"] == pytest.approx(figures[paired][1], abs=2e-5)
        assert f"{'exact' if paired == 'exact' else 'printed'} gains" in peak["quantity"]
    gap = claims["doc001.table1.settling_difference_s"]
    assert gap["analytic"] == pytest.approx(figures["exact"][1] - figures["printed"][1], abs=3e-5)
    assert abs(gap["mujoco"] - gap["analytic"]) < 1e-3  # the nonlinearity adds next to nothing
    # no Table 1 entry is excused as an approximation: the thesis never says it approximated
    for cid, c in claims.items():
        if cid.startswith("doc001.table1."):
            assert c["verdict"] != "approximation", cid
            if c["printed"] is not None:
                ref = c["analytic"] if c["quantity"].count("linear model with") else c["mujoco"]
                tol = rounding(c["printed_text"]) + (0.0 if cid.endswith("peak_rad") else 1e-3)
                assert (c["verdict"] == "agrees") == (abs(c["printed"] - ref) <= tol * (1 + 1e-9)), cid


def test_no_verdict_without_its_definition(claims):
    """An approximation only where the document's quoted words say it approximated; a misprint's severity and
    off_rel as its numbers give them; one finding graded once; the package's own tests are not claims."""
    for cid, c in claims.items():
        if c["verdict"] == "approximation":
            assert "approximate" in c["quote"].lower(), cid
        if c["verdict"] == "misprint" and c["severity"] != "sign-only" and c.get("off_rel") is not None:
            assert (c["off_rel"] <= 0.1) == (c["severity"] in ("last-digit", "significant")), cid
        if c["verdict"] == "misprint" and c["severity"] == "last-digit":
            printed = np.atleast_1d(np.array(c["printed"], dtype=float))
            digits = max(rounding(p) for p in np.atleast_1d(c["printed_text"]))
            assert c["off_rel"] <= 1e-4 or c["off_rel"] * np.abs(printed).max() <= 10 * digits + 1e-3, cid
    # the thesis's gains, solved here: H3 is 4.6e-5 off (a slip in its last digits), H2 1.5 % (significant)
    exact = _design(5, 10, 0.6)
    h3 = claims["doc001.H3"]
    assert h3["off_rel"] == pytest.approx(abs(15.8549 / (exact[2] * units.FOOT_M) - 1), rel=1e-6)
    assert h3["off_rel"] < 1e-4 and h3["severity"] == "last-digit"
    assert claims["doc001.H2"]["severity"] == "significant" and 0.01 < claims["doc001.H2"]["off_rel"] < 0.1
    assert claims["doc002.printed_K_poles"]["verdict"] == "not-printed"
    assert not [cid for cid in claims if "rate_limiter_plugin" in cid]


def test_doc000_t_r_is_a_0_73_percent_settling_time(claims):
    """7/omega_z = 3.5 s: the critically damped loop (double pole at -2) is within (1 + 2 t) exp(-2 t) there."""
    band = (1 + 2 * 3.5) * math.exp(-2 * 3.5)
    c = claims["doc000.t_r_band"]
    assert c["analytic"] == pytest.approx(band, rel=1e-12)
    assert f"{100 * band:.2f} %" in claims["doc000.t_r_s"]["quantity"]
    assert claims["doc000.t_r_s"]["verdict"] == "approximation"
    assert band < c["mujoco"] < 0.02  # the paper's setting (limits, sin theta) is slower, still inside 2 %


def test_figure6_least_gains_by_an_independent_search(claims):
    """'It is desired to meet the requirement with the minimum gains': the reported design meets M_p <= 0.2 rad and
    T_s < 1 s (python-control, 0.1 ms), its gains (eq (36) solved here) are each below the thesis's by the reported
    ratio, no point of a grid around it does better, and omega_n = 8 at the same xi and z settles in about 0.8 s."""
    c = claims["doc001.fig6.least_gain_ratio"]
    z, wn, xi = (float(v) for v in re.search(r"found: z = ([\d.]+), omega_n = ([\d.]+), xi = ([\d.]+)",
                                              c["note"]).groups())
    thesis = np.abs(_design(5, 10, 0.6))
    t = np.linspace(0, 6, 60_001)
    ratio = lambda H: float(np.max(np.abs(H) / thesis))

    def meets(z, wn, xi) -> bool:
        peak, settling = _peak_settling(t, _step(_design(z, wn, xi), t))
        return peak <= 0.2 and settling < 1.0

    assert meets(z, wn, xi) and c["analytic"] == pytest.approx(ratio(_design(z, wn, xi)), rel=1e-9)
    assert c["analytic"] < 1
    near = [(zz, ww, xx) for zz in (z - 0.5, z, z + 0.5) for ww in (wn - 0.5, wn, wn + 0.5)
            for xx in (xi - 0.05, xi, xi + 0.05)]
    assert all(ratio(_design(*p)) >= c["analytic"] - 1e-9 or not meets(*p) for p in near)
    peak, settling = _peak_settling(t, _step(_design(5, 8, 0.6), t))
    assert 0.78 < settling < 0.84 and np.all(np.abs(_design(5, 8, 0.6)) < thesis)
    thesis_peak = _peak_settling(t, _step(_design(5, 10, 0.6), t))[0]
    assert claims["doc001.fig6.mp_margin"]["analytic"] == pytest.approx(0.2 / thesis_peak, rel=1e-3)


def test_doc000_figure1_final_values_by_the_final_value_theorem(claims):
    """The free airframe's pitch is K/s^2 (no gravity term): under the PD of eq (20) theta(inf) = K U/(K P) = U/P;
    the pendulum's is -l U/(I omega_z^2) (eq (21)). Their largest difference from the two linear loops."""
    m, I, l, g, U, wz = 15180.0, 4.2138e5, 5.4, 9.81, 50932.0, 2.0
    P, D, K = -(I / l * wz**2 + m * g), -2 * I / l * wz, -l / I
    c = claims["doc000.fig1.airframe_final_deg"]
    assert c["analytic"] == pytest.approx(math.degrees(U / P), rel=1e-9)
    assert abs(c["mujoco"] - math.degrees(U / P)) < 1e-3  # the limits no longer act at 10 s
    pendulum = math.degrees(-l * U / (I * wz**2))
    assert claims["doc000.theta_ss_deg"]["analytic"] == pytest.approx(pendulum, rel=1e-9)
    t = np.linspace(0, 10, 100_001)
    w0sq = -g * m * l / I
    air = control.forced_response(control.tf([K], [1, K * D, K * P]), T=t, U=np.full(len(t), U)).outputs
    pend = control.forced_response(control.tf([K], [1, K * D, K * P + w0sq]), T=t, U=np.full(len(t), U)).outputs
    diff = claims["doc000.fig1.max_abs_diff_deg"]
    assert diff["analytic"] == pytest.approx(math.degrees(np.abs(pend - air).max()), rel=1e-6)
    assert diff["analytic"] == pytest.approx(abs(pendulum - math.degrees(U / P)), rel=1e-4)  # at the end


def test_doc000_eq5_slip_from_the_equations_solved_here(claims):
    """Eqs (5)-(6) (M = 0, b = 0) under the PD, as printed (m l theta_dot^2) and as derived (m l theta_dot^2 sin
    theta), solved as a mass-matrix system with scipy."""
    m, I, l, g, U, wz = 15180.0, 4.2138e5, 5.4, 9.81, 50932.0, 2.0
    P, D = -(I / l * wz**2 + m * g), -2 * I / l * wz
    M = 1e-9  # a massless cart: the mass matrix stays invertible

    def f(_, y, printed):
        x, th, xd, thd = y
        u = U - P * th - D * thd
        mass = [[M + m, m * l * math.cos(th)], [m * l * math.cos(th), I + m * l * l]]
        rhs = [u + m * l * thd**2 * (1.0 if printed else math.sin(th)), m * g * l * math.sin(th)]
        return [xd, thd, *np.linalg.solve(mass, rhs)]

    t = np.linspace(0, 10, 10_001)
    theta = [solve_ivp(f, (0, 10), [0, 0, 0, 0], t_eval=t, args=(p,), rtol=1e-10, atol=1e-12, method="DOP853").y[1]
             for p in (True, False)]
    c = claims["doc000.eq5.slip_max_abs_diff_deg"]
    assert c["analytic"] == pytest.approx(math.degrees(np.abs(theta[0] - theta[1]).max()), rel=1e-4)


def _doc002():
    """Doc 002's eq (2.22) matrices (order theta, theta_dot, x, x_dot) and Task 2's K by scipy's pole placement."""
    A = np.array([[0, 1, 0, 0], [20.601, 0, 0, 0], [0, 0, 0, 1], [-0.4905, 0, 0, 0]])
    B = np.array([[0.0], [-1.0], [0.0], [0.5]])
    K = place_poles(A, B, [-1.25 + 5j, -1.25 - 5j, -4.5396, -2.9748]).gain_matrix
    return A, B, K


def test_doc002_disturbance_offsets_by_the_final_value_theorem(claims):
    """A constant force d on the cart: under reference scaling (2.26) the loop x' = (A - B K) x + B (k_r r + d) comes
    to rest at x = r + d/k_r, k_r = K x_f + u_f from the inverse in (2.26); under integral action at x = r."""
    A, B, K = _doc002()
    C = np.array([[0, 0, 1, 0]])
    xf_uf = np.linalg.solve(np.block([[A, B], [C, np.zeros((1, 1))]]), [0, 0, 0, 0, 1.0])
    k_r = float((K @ xf_uf[:4])[0] + xf_uf[4])
    rest = lambda d: float(-(C @ np.linalg.solve(A - B @ K, B * d))[0, 0])  # x at rest per d, r = 0
    assert rest(1.0) == pytest.approx(1 / k_r, rel=1e-9)
    scaled, integral = (claims[f"doc002.disturbance.{n}.final_x_m"] for n in ("scaling", "integral"))  # 1 N, r = 1 m
    assert scaled["analytic"] == pytest.approx(1 + 1 / k_r, rel=1e-9) and abs(scaled["mujoco"] - 1 - 1 / k_r) < 1e-5
    assert integral["analytic"] == pytest.approx(1.0, abs=1e-12) and abs(integral["mujoco"] - 1) < 1e-5
    assert abs(1 / k_r) > 0.02  # the scaled loop misses by 2.7 cm per N


def test_doc002_a_pi_cannot_stabilise_theta_and_the_cart_drifts(claims):
    """Eq (2.12) with M = 2, m = 0.1, l = 0.5: theta/u = -(1/(M l)) / (s^2 - a). The PI u = Kp theta + Ki int theta
    closes to s^3 + (b Kp - a) s + b Ki: Routh's first column holds its zero s^2 coefficient, for any Kp and Ki.
    Under the PD, theta settles and the cart keeps x_dot(inf) = (Kp Theta(0) - Kd theta0 - m g Theta(0))/M, Theta(0)
    = theta0 b Kd / (b Kp - a) (the final-value theorem)."""
    from invpend_mj.controllers.root_locus import root_locus_pd, root_locus_pid
    from invpend_mj.documents import doc002
    from invpend_mj.linear import analytic

    M, m, l, g = 2.0, 0.1, 0.5, 9.81
    a, b = (M + m) * g / (M * l), 1 / (M * l)
    lin = analytic.state_space(doc002.PARAMS)
    pid = root_locus_pid(lin).gains
    poly = [1.0, 0.0, b * pid["Kp_N_per_rad"] - a, b * pid["Ki_N_per_rads"]]
    c = claims["doc002.task1.pi_max_real_pole_per_s"]
    assert c["analytic"] == pytest.approx(np.roots(poly).real.max(), rel=1e-9) and c["analytic"] >= 0
    rng = np.random.default_rng(0)
    for kp, ki in rng.uniform(0, 500, (20, 2)):  # Hurwitz needs every coefficient > 0: the s^2 one is 0
        assert np.roots([1.0, 0.0, b * kp - a, b * ki]).real.max() >= -1e-9
    pd = root_locus_pd(lin).gains
    kp, kd, theta0 = pd["Kp_N_per_rad"], pd["Kd_Ns_per_rad"], math.radians(2.0)
    big_theta = theta0 * b * kd / (b * kp - a)
    speed = (kp * big_theta - kd * theta0 - m * g * big_theta) / M
    c = claims["doc002.task1_pd.cart_final_speed_mps"]
    assert c["analytic"] == pytest.approx(speed, rel=1e-6) and c["mujoco"] == pytest.approx(speed, rel=0.01)


def test_doc002_small_angles_stop_holding_on_the_1m_moves(claims):
    """The 1 m moves swing to 17 and 30 deg; eqs (2.6)-(2.7) solved here under the same laws against the linear loop
    give the small-angle model's miss, against which the MuJoCo claims are set."""
    from conftest import nonlinear_loop

    from invpend_mj.design import laws
    from invpend_mj.documents import doc002
    from invpend_mj.linear import analytic
    from invpend_mj.model.plant import load_plant

    lin = analytic.state_space(doc002.PARAMS)
    limit = load_plant(doc002.MODEL).force_limit
    x0 = [0.0, math.radians(2.0), 0.0, 0.0]
    for name, design, options in (("scaling_1m", "pole-placement", {"setpoint_state": "x"}),
                                  ("task3_1m", "pole-placement-integral", {})):
        law = laws.design_law(doc002.MODEL, design, options)
        t, s = nonlinear_loop(doc002.PARAMS, law, x0, r=1.0, duration=8.0, force_limit=limit)
        sys = law.closed_loop(lin)
        start = np.zeros(sys.nstates)
        start[lin.states.index("theta")] = x0[1]
        linear = control.forced_response(sys, T=t, U=np.ones(len(t)), X0=start).outputs[lin.states.index("theta")]
        rel = np.abs(s[1] - linear).max() / np.abs(s[1]).max()
        c = claims[f"doc002.small_angle.{name}.rel_diff"]
        assert c["mujoco"] == pytest.approx(rel, abs=1e-3) and rel > 0.2
        assert claims[f"doc002.small_angle.{name}.peak_theta_deg"]["mujoco"] == pytest.approx(
            math.degrees(np.abs(s[1]).max()), abs=1e-3)
        assert claims[f"doc002.small_angle.{name}.peak_theta_deg"]["mujoco"] > 15


def test_equation_slips_and_the_rig_band(claims):
    """Eq (23)'s cos series (1 - theta^2/2!, printed /6), eq (2.22)'s numbers, and chapter VIII's 15 % band."""
    c = claims["doc001.eq23.theta_sq_divisor"]
    assert c["printed"] == 6 and c["analytic"] == math.factorial(2) and c["verdict"] == "misprint"
    A, B, _ = _doc002()
    assert claims["doc002.eq2_22.A"]["verdict"] == claims["doc002.eq2_22.B"]["verdict"] == "agrees"
    assert claims["doc002.eq2_22.A"]["analytic"] == pytest.approx([(2.1 * 9.81) / 1.0, -0.1 * 9.81 / 2])
    band, settle = claims["doc001.rig.predicted_settling_band_s"], claims["doc001.zero_input.settling_s"]
    assert band["analytic"] == pytest.approx([0.85 * settle["analytic"], 1.15 * settle["analytic"]], rel=1e-12)


def test_doc000_a_smaller_model_with_the_same_ratios_gives_the_same_theta(claims):
    """Section 2: m and I scaled by 1e-3 with l kept keep K = -l/I and omega0^2 = -g m l/I in ratio to the force:
    eq (20)'s P and D scale alike, so theta/U' = K/(s^2 + K D s + K P + omega0^2) with U' = 1e-3 U is the same."""
    m, I, l, g, U, wz = 15180.0, 4.2138e5, 5.4, 9.81, 50932.0, 2.0
    t = np.linspace(0, 10, 10_001)
    thetas = []
    for k in (1.0, 1e-3):
        K, w0sq = -l / (k * I), -g * k * m * l / (k * I)
        P, D = -(k * I / l * wz**2 + k * m * g), -2 * k * I / l * wz
        sys = control.tf([K], [1, K * D, K * P + w0sq])
        thetas.append(control.forced_response(sys, T=t, U=np.full(len(t), k * U)).outputs)
    c = claims["doc000.scaled_model.max_abs_diff_deg"]
    assert math.degrees(np.abs(thetas[0] - thetas[1]).max()) < 1e-9 and c["analytic"] < 1e-9


def _printed_values(c) -> list[tuple[complex, float]]:
    """The printed digits of a claim as numbers, each with half a unit in its last digit (the legend's rounding)."""
    texts = c["printed_text"] if isinstance(c["printed_text"], list) else [c["printed_text"]]
    out = []
    for text in texts:
        text = text.replace("−", "-").replace(" ", "")
        parts = re.findall(r"[0-9.]+(?:e[-+]?[0-9]+)?", text)
        half = max(rounding(p) for p in parts) * (2**0.5 if "j" in text else 1)
        out.append((complex(text), half))
    return out


def test_every_verdict_and_grade_meets_the_legends_words(claims):
    """The legend, applied here to results.json's numbers: agrees exactly when each printed value is within half a
    unit of its last digit plus the claim's stated tolerance of the value it is judged against; otherwise an
    approximation only where the document's quoted words say approximate, else a misprint graded sign-only (the
    magnitudes agree), last-digit (within 10 % and five units of the last digit plus the tolerance, or 1e-4
    relative), significant (within 10 %) or wrong; not printed exactly when nothing is printed."""
    graded = 0
    for cid, c in claims.items():
        if c["printed"] is None:
            assert c["verdict"] == "not-printed" and "judged_against" not in c, cid
            continue
        ref = np.atleast_1d(np.asarray(c[c["judged_against"]], dtype=float))
        if ref.ndim == 2:  # complex values as [re, im]
            ref = ref[:, 0] + 1j * ref[:, 1]
        printed = _printed_values(c)
        tol = c.get("tolerance", 0.0)
        if len(printed) != len(ref):
            assert (c["verdict"], c["severity"]) == ("misprint", "wrong"), cid
            continue
        off = [abs(p - v) - (half + tol) for (p, half), v in zip(printed, ref)]
        if max(off) <= 1e-9 * max(half + tol for _, half in printed):
            assert c["verdict"] == "agrees", cid
            continue
        if "approximate" in c["quote"].lower():
            assert c["verdict"] == "approximation", cid
            continue
        k = int(np.argmax(off))
        (p, half), v = printed[k], ref[k]
        miss = abs(p - v)
        if abs(abs(p) - abs(v)) <= (half + tol) * (1 + 1e-9):
            severity = "sign-only"
        elif miss <= 0.1 * abs(v) and (miss <= 10 * half + tol or miss <= 1e-4 * abs(v)):
            severity = "last-digit"
        else:
            severity = "significant" if miss <= 0.1 * abs(v) else "wrong"
        assert (c["verdict"], c["severity"]) == ("misprint", severity), (cid, c["verdict"], c["severity"], severity)
        graded += 1
    assert graded >= 8


def test_the_summary_counts_follow_from_the_grades(report, claims):
    """report.md's summary row per document: claims, agree, misprints by severity, approximations and not printed,
    each counted here from results.json."""
    md = (report / "report.md").read_text()
    for doc in ("000", "001", "002"):
        mine = [c for cid, c in claims.items() if cid.startswith(f"doc{doc}.")]
        row = next(line for line in md.splitlines() if line.startswith(f"| [{doc}: "))
        cells = [cell.strip() for cell in row.strip("|").split("|")]
        verdicts = [c["verdict"] for c in mine]
        assert [int(cells[1]), int(cells[2]), int(cells[4]), int(cells[5])] == [
            len(mine), verdicts.count("agrees"), verdicts.count("approximation"), verdicts.count("not-printed")]
        shown = {name: int(n) for n, name in re.findall(r"(\d+) ([a-z-]+)", cells[3])}
        severities = [c["severity"] for c in mine if c["verdict"] == "misprint"]
        assert shown == {s: severities.count(s) for s in set(severities)}, doc


def test_doc000_thrust_and_what_the_nozzle_servo_changes(claims):
    """Section 4's thrust is the weight m g at g = 9.81; the servo 400/(s^2+40s+400) between the PD's command and
    the force, on the linear loop: theta/U = 400 K / ((s^2+40s+400)(s^2+omega0^2) + 400 K (D s + P))."""
    m, I, l, g, U, wz = 15180.0, 4.2138e5, 5.4, 9.81, 50932.0, 2.0
    thrust = claims["doc000.thrust_N"]
    assert thrust["analytic"] == pytest.approx(m * g, rel=1e-12) and thrust["verdict"] == "agrees"
    P, D, K, w0sq = -(I / l * wz**2 + m * g), -2 * I / l * wz, -l / I, -g * m * l / I
    t = np.linspace(0, 10, 100_001)
    ideal = control.forced_response(control.tf([K], [1, K * D, K * P + w0sq]), T=t, U=np.full(len(t), U)).outputs
    den = np.polyadd(np.polymul([1, 40, 400], [1, 0, w0sq]), 400 * K * np.array([D, P]))
    servo = control.forced_response(control.tf([400 * K], den), T=t, U=np.full(len(t), U)).outputs
    c = claims["doc000.servo_effect.max_abs_diff_deg"]
    assert c["analytic"] == pytest.approx(math.degrees(np.abs(servo - ideal).max()), rel=1e-3)
    assert c["analytic"] < 0.1 * math.degrees(abs(ideal[-1]))  # small against theta(inf), as the note says
    assert c["mujoco"] < 0.1 * math.degrees(abs(ideal[-1]))


def test_doc001_eqs_26_35_36_as_printed(claims):
    """Eq (35)'s and (36)'s numbers are (s + 5)(s^2 + 12 s + 100) expanded; eq (26)'s printed entries are A001 and
    B001 here, and MuJoCo's linearisation gives them."""
    c = claims["doc001.eq35_36.coefficients"]
    assert c["verdict"] == "agrees"
    assert c["analytic"] == pytest.approx([12, 100, *np.polymul([1, 5], [1, 12, 100])[1:]], rel=1e-12)
    eq26 = claims["doc001.eq26.entries"]
    ours = [A001[1, 0], A001[1, 2], A001[2, 0], A001[2, 2], B001[1, 0], B001[2, 0]]
    assert eq26["analytic"] == pytest.approx(ours, rel=1e-12)
    assert eq26["mujoco"] == pytest.approx(ours, rel=1e-4)


def test_doc002_eq2_10_as_printed_lets_the_1m_move_fall(claims):
    """(2.9) and (2.10) written here term by term as printed (the second moment without m) and with the m, under the
    scaled 1 m move u = -K x + k3 r clipped to 100 N: as printed the pendulum falls, as derived it comes back. The
    reference scale of (2.26) is k3 (x_f = (0, 0, 1, 0), u_f = 0)."""
    A, B, K = _doc002()
    k_r = claims["doc002.reference_scale"]["analytic"]
    assert k_r == pytest.approx(K[0, 2], rel=1e-9) and claims["doc002.K"]["analytic"][2] == pytest.approx(k_r)
    M, m, l, g = 2.0, 0.1, 0.5, 9.81

    def f(_, y, m_second):
        th, thd, x, xd = y
        u = float(np.clip(k_r * 1.0 - K[0] @ y, -100.0, 100.0))
        s, c = math.sin(th), math.cos(th)
        # unknowns (x'', theta''): (2.9) M x'' + m (x'' + l c theta'' - l s thd^2) = u
        # (2.10) m (x'' + l c theta'' - l s thd^2) l c - m_second (-l s theta'' - l c thd^2) l s = m g l s
        lhs = [[M + m, m * l * c], [m * l * c, m * l * l * c * c + m_second * l * l * s * s]]
        rhs = [u + m * l * s * thd**2, m * g * l * s + m * l * l * c * s * thd**2 - m_second * l * l * c * s * thd**2]
        xdd, thdd = np.linalg.solve(lhs, rhs)
        return [thd, thdd, xd, xdd]

    def falls(_, y, m_second):
        return abs(y[0]) - math.pi / 2

    falls.terminal = True
    y0 = [math.radians(2.0), 0.0, 0.0, 0.0]
    printed = solve_ivp(f, (0, 8), y0, args=(1.0,), events=falls, rtol=1e-10, atol=1e-12, method="DOP853")
    derived = solve_ivp(f, (0, 8), y0, args=(m,), events=falls, rtol=1e-10, atol=1e-12, method="DOP853")
    assert len(derived.t_events[0]) == 0 and len(printed.t_events[0]) == 1
    c = claims["doc002.eq2_10.slip_fall_s"]
    assert c["analytic"] == pytest.approx(printed.t_events[0][0], abs=1e-6)


def test_doc002_task3_redesigns_the_state_feedback_and_the_plant_integrates_twice(claims):
    """Section 2.3.3: Task 3's K' = [K, -k_I] by Ackermann's formula on eq (2.31)'s (A', B') (the double pole needs
    it: one input) differs from Task 2's K in every entry; x/u = (s^2/(M) - g/(M l)) / (s^2 (s^2 - a)) from (2.12)
    -(2.13) has a double pole at s = 0 and no zero there."""
    A, B, K2 = _doc002()
    Aa = np.block([[A, np.zeros((4, 1))], [-np.array([[0, 0, 1, 0]]), np.zeros((1, 1))]])
    Ba = np.vstack([B, [[0.0]]])
    Ka = np.asarray(control.acker(Aa, Ba, [-1.25 + 5j, -1.25 - 5j, -4.5396, -4.5396, -2.9748])).ravel()
    assert claims["doc002.K_integral"]["analytic"] == pytest.approx([*Ka[:4], -Ka[4]], rel=1e-6)
    change = claims["doc002.task3.state_feedback_change_rel"]
    assert change["analytic"] == pytest.approx(np.max(np.abs(Ka[:4] - K2[0]) / np.abs(K2[0])), rel=1e-6)
    assert np.all(np.abs(Ka[:4] - K2[0]) > 0.1 * np.abs(K2[0]))  # every k changes, by more than 10 %
    M, l, g = 2.0, 0.5, 9.81
    num, den = np.array([1 / M, 0, -g / (M * l)]), np.polymul([1, 0, 0], [1, 0, -A[1, 0]])
    assert num[-1] != 0 and den[-1] == den[-2] == 0 and den[-3] != 0
    assert claims["doc002.open_loop.x_integrators"]["analytic"] == 2
