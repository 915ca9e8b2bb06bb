"""invpend reproduce: results.json's schema and claims, verdicts from independent computations, determinism."""

from __future__ import annotations

import json
import re
import resource
import subprocess
import sys

import numpy as np
import pytest
from conftest import nonlinear_loop, run_cli
from scipy.signal import place_poles

from invpend_mj import units
from invpend_mj.app.reproduce.claims import Claim, rounding

REQUIRED = """doc000.K doc000.omega0_sq doc000.P doc000.D doc000.u_max_N doc000.theta_ss_deg doc000.t_r_s
doc000.settling_2pct_s doc000.force_limit_respected doc000.roa_deg.no_limits doc000.roa_deg.position_limit
doc000.roa_deg.position_rate_limit doc000.roa_deg.nozzle_dynamics doc001.H1 doc001.H2 doc001.H3 doc001.C
doc001.table1.linear.peak_rad doc001.table1.linear.settling_s doc001.table1.linear.rise_s
doc001.table1.nonlinear.peak_rad doc001.table1.nonlinear.settling_s doc001.table1.nonlinear.rise_s
doc001.zero_input.settling_s doc001.zero_input.max_cart_ft doc002.K doc002.printed_K_poles
doc002.reference_scale doc002.K_integral doc002.task2.theta_settling_s doc002.task2.cart_peak_m
doc002.task3.cart_peak_m doc002.task3.cart_settling_s""".split()


def test_results_json_has_every_claim_in_the_schema(report):
    res = json.loads((report / "results.json").read_text())
    assert res["schema"] == "invpend-mj/results/2"
    assert {"invpend_mj", "mujoco", "control", "numpy"} <= set(res["versions"])
    assert set(REQUIRED) <= set(res["claims"])
    for cid, c in res["claims"].items():
        assert {"quantity", "unit", "source", "printed", "analytic", "mujoco", "verdict"} <= set(c), cid
        assert c["verdict"] in ("agrees", "misprint", "approximation", "not-printed"), cid
        assert (c["printed"] is None) == (c["verdict"] == "not-printed"), cid
        assert c["source"].split()[0].endswith(".txt"), cid
    for name in ("report.md", "report.html"):
        text = (report / name).read_text()
        assert "doc001.H2" in text and "misprint" in text
    html = (report / "report.html").read_text()
    # every figure embedded, and every video's poster frame
    assert html.count("<img alt=") == len(list((report / "figures").glob("*.png"))) >= 12
    assert html.count("poster='data:image/png;base64,") == 3
    assert len(list((report / "logs").glob("*.mcap"))) >= 12 and len(list((report / "videos").glob("*.mp4"))) == 3


def thesis_gains(g: float) -> dict[str, float]:
    """Solve doc 001's three-state design independently: the closed loop of the linearised rig (point bob,
    cart friction b, C = -m1 l) on (theta, theta_dot, x_dot) must have s^3 + 17 s^2 + 160 s + 500 (eq (35));
    its coefficients are affine in H, so three evaluations and a linear solve give H. Thesis units out."""
    M, m, l = 2 * units.LBM_KG, 0.25 * units.LBM_KG, 8 * units.INCH_M
    b = 0.013 * units.LBF_N / units.FOOT_M
    A = np.array([[0, 1, 0], [g / l + m * g / (M * l), 0, b / (M * l)], [-m * g / M, 0, -b / M]])
    B = np.array([[0], [-1 / (M * l)], [1 / M]])
    C = -M * l
    coeffs = lambda H: np.poly(A - B @ (C * np.asarray(H))[None, :])[1:]
    base = coeffs(np.zeros(3))
    J = np.column_stack([coeffs(e) - base for e in np.eye(3)])
    H = np.linalg.solve(J, np.array([17.0, 160.0, 500.0]) - base)
    return {"H1": H[0], "H2": H[1], "H3": H[2] * units.FOOT_M, "C": C / units.LBF_N}


def test_h2_verdict_follows_an_independent_solution_of_eq_36(report):
    res = json.loads((report / "results.json").read_text())["claims"]
    si, thesis_g = thesis_gains(units.G0), thesis_gains(32.174 * units.FOOT_M)  # g0, and the thesis's 32.174 ft/s^2
    for name in ("H1", "H2", "H3", "C"):
        claim = res[f"doc001.{name}"]
        assert claim["analytic"] == pytest.approx(si[name], rel=1e-9)
        printed, tol = claim["printed"], rounding(repr(claim["printed"]))
        off = all(abs(printed - gains[name]) > tol for gains in (si, thesis_g))
        assert claim["verdict"] == ("misprint" if off else "agrees"), name
    assert res["doc001.H2"]["verdict"] == "misprint"  # 27.7789 vs 27.3603: 1.5 %


def test_printed_k_verdict_follows_independent_pole_placement(report):
    M, m, l, g = 2.0, 0.1, 0.5, 9.81  # doc 002 Task 2 (a), eq (2.14), order theta, theta_dot, x, x_dot
    A = np.array([[0, 1, 0, 0], [(M + m) * g / (M * l), 0, 0, 0], [0, 0, 0, 1], [-m * g / M, 0, 0, 0]])
    B = np.array([[0], [-1 / (M * l)], [0], [1 / M]])
    wanted = np.array([-1.25 + 5j, -1.25 - 5j, -4.5396, -2.9748])
    K = place_poles(A, B, wanted).gain_matrix[0]
    res = json.loads((report / "results.json").read_text())["claims"]
    np.testing.assert_allclose(res["doc002.K"]["analytic"], K, rtol=1e-6)
    printed = np.array(res["doc002.K"]["printed"])
    got = np.sort_complex(np.linalg.eigvals(A - B @ printed[None, :]))
    assert np.max(np.abs(got - np.sort_complex(wanted))) > 1.0  # the printed K does not place them
    # one finding: the misprinted K is graded; the poles it places are shown beside it, not graded again
    assert res["doc002.K"]["verdict"] == "misprint" and res["doc002.printed_K_poles"]["verdict"] == "not-printed"
    np.testing.assert_allclose([complex(*p) for p in res["doc002.printed_K_poles"]["analytic"]], got, rtol=1e-6)


def test_bad_output_folder_is_one_line_and_leaves_nothing(tmp_path):
    r = run_cli("reproduce", "--out", str(tmp_path / "missing" / "rep"), "--no-video", "--quiet")
    assert r.returncode == 2 and "does not exist" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_a_write_the_disk_refuses_names_the_file_in_dir_and_leaves_nothing(tmp_path):
    # a 1 MB file-size limit (RLIMIT_FSIZE) stands in for a full disk: doc 002's first 2.3 MB log fails
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))
    r = subprocess.run([sys.executable, "-m", "invpend_mj", "reproduce", "--only", "002", "--no-video", "--quiet",
                        "--out", "rep"], capture_output=True, text=True, cwd=tmp_path, preexec_fn=limit, timeout=300)
    assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith("invpend: error: rep/logs/") and "File too large" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_verdicts_follow_the_rounding_of_the_printed_digits():
    assert rounding("-461049") == 0.5 and rounding("5.39e-3") == pytest.approx(5e-6)
    assert Claim("x", "a label", "q", "u", "s", "a quote", printed="-461049", analytic=-461049.13).verdict == "agrees"
    assert Claim("x", "a label", "q", "u", "s", "a quote", printed="-461049", analytic=-461049.6).verdict == "misprint"
    excused = Claim("x", "a label", "q", "u", "s", "a quote", printed="3.5", analytic=2.92, excuse="formula")
    assert excused.verdict == "approximation"
    assert Claim("x", "a label", "q", "u", "s", "a quote", analytic=1.0).verdict == "not-printed"


def _last_exit(t, g) -> float:
    """The time the samples g (> 0 outside a band) last leave it, on the line between the two samples around it."""
    k = np.nonzero(g > 0)[0][-1]
    return float(np.interp(0.0, [-g[k], -g[k + 1]], t[k : k + 2]))


def _regulation(t, y) -> dict:
    """Peak |y|, its time (the vertex of the parabola fitted through it and its neighbours), and the 2 % settling
    time (the last crossing of |y| = 0.02 peak)."""
    i = int(np.argmax(np.abs(y)))
    a, b, _ = np.polyfit(t[i - 1 : i + 2], y[i - 1 : i + 2], 2) if 0 < i < len(y) - 1 else (1.0, -2 * t[i], 0.0)
    return {"peak": abs(y[i]), "time_to_peak": -b / (2 * a), "settling": _last_exit(t, np.abs(y) - 0.02 * abs(y[i]))}


def test_the_mujoco_numbers_cover_the_exact_solution_of_the_documents_equations(report):
    """Each MuJoCo number +- its estimate holds the converged value computed here, and the estimate is <= 0.2 %."""
    import math

    from invpend_mj.controllers.three_state import from_thesis_units, law_from_gains
    from invpend_mj.design import laws
    from invpend_mj.documents import doc001, doc002
    from invpend_mj.linear import analytic
    from invpend_mj.model.plant import load_plant

    claims = json.loads((report / "results.json").read_text())["claims"]
    checked = {}
    lin = analytic.state_space(doc001.PARAMS)
    # Table 1's 'linear' column's claims carry MuJoCo with the exact gains, its 'nonlinear' column's with the printed
    table1 = {"table1.linear": laws.design_law(doc001.MODEL, "three-state", {}),
            "table1.nonlinear": law_from_gains(lin, *from_thesis_units(doc001.PRINTED_GAINS))}
    limit = load_plant(doc001.MODEL).force_limit
    for prefix, law in table1.items():
        t, s = nonlinear_loop(doc001.PARAMS, law, [0, 0, 0, 0], r=1.0, duration=3.0, force_limit=limit)
        exact = _regulation(t, s[1])
        for key, name in (("peak_rad", "peak"), ("settling_s", "settling"), ("rise_s", "time_to_peak")):
            checked[f"doc001.{prefix}.{key}"] = exact[name]
    limit = load_plant(doc002.MODEL).force_limit
    x0 = [0.0, math.radians(2.0), 0.0, 0.0]
    t, s = nonlinear_loop(doc002.PARAMS, laws.design_law(doc002.MODEL, "pole-placement", {}), x0, r=0.0,
                            duration=8.0, force_limit=limit)
    checked["doc002.task2.theta_settling_s"] = _regulation(t, s[1])["settling"]
    checked["doc002.task2.cart_peak_m"] = s[0][np.argmax(np.abs(s[0]))]
    t, s = nonlinear_loop(doc002.PARAMS, laws.design_law(doc002.MODEL, "pole-placement-integral", {}), x0,
                            r=1.0, duration=8.0, force_limit=limit)
    x, final = s[0], s[0][-1]
    checked["doc002.task3.cart_peak_m"] = x[np.argmax(np.abs(x))]
    checked["doc002.task3.cart_settling_s"] = _last_exit(t, np.abs(x / final - 1) - 0.02)
    for cid, exact in checked.items():
        c = claims[cid]
        assert abs(c["mujoco"] - exact) <= c["mujoco_error_est"], (cid, c["mujoco"], c["mujoco_error_est"], exact)
        assert c["mujoco_error_est"] <= 2e-3 * abs(c["mujoco"]), cid


@pytest.mark.parametrize("printed, computed, severity", [
    ("9.35", -9.3491734, "sign-only"),  # doc 000's theta(inf): the magnitude agrees
    ("214.2935", 214.29371, "last-digit"),  # doc 001's H1: agrees to 214.294
    ("15.8549", 15.854172, "last-digit"),  # doc 001's H3: 4.6e-5 relative, though 15 units of its last digit
    ("27.7789", 27.360317, "significant"),  # doc 001's H2: 1.5 % off
    ("-584.078", -97.736811, "wrong"),
    ("6", 2.0, "wrong"),  # doc 001's eq (23): one digit, and 200 % off, is no slip in a last digit
])
def test_a_misprint_is_graded_with_one_plain_sentence_and_its_printed_digits_kept(printed, computed, severity):
    c = Claim("x", "a label", "q", "u", "s", "a quote", printed=printed, analytic=computed)
    assert c.verdict == "misprint" and c.severity == severity
    sentence = {"sign-only": "sign dropped; the magnitude agrees", "last-digit": "a slip in the last printed digits",
                "significant": "a significant slip (within 10 %)", "wrong": "a wrong value"}[severity]
    assert c.reason.startswith(sentence + ": printed " + printed)
    assert c.as_json()["printed_text"] == printed and c.as_json()["severity"] == severity
    off = abs(abs(float(printed)) - abs(computed)) if severity == "sign-only" else abs(float(printed) - computed)
    assert c.as_json()["off_rel"] == pytest.approx(off / abs(computed), rel=1e-9)
    short = Claim("x", "a label", "q", "u", "s", "a quote", printed="2.40e-1", analytic=0.24)
    assert short.as_json()["printed_text"] == "2.40e-1"


def test_each_feedback_removed_in_turn_is_unstable_as_its_poles_say(report):
    """Doc 001: 'complete instability resulted when any one of the feedback variable was eliminated'. The poles
    come from the linearised equations written here (point bob: M x'' = u - b x' - m g theta, M l theta'' =
    (M + m) g theta - (u - b x')) with the thesis-unit gains of results.json."""
    claims = json.loads((report / "results.json").read_text())["claims"]
    M, m, l = 2 * units.LBM_KG, 0.25 * units.LBM_KG, 8 * units.INCH_M
    b, g = 0.013 * units.LBF_N / units.FOOT_M, units.G0
    A = np.array([[0, 1, 0], [(M + m) * g / (M * l), 0, b / (M * l)], [-m * g / M, 0, -b / M]])  # theta, theta', x'
    B = np.array([[0], [-1 / (M * l)], [1 / M]])
    H = np.array([claims["doc001.H1"]["analytic"], claims["doc001.H2"]["analytic"],
                  claims["doc001.H3"]["analytic"] / units.FOOT_M])
    C = claims["doc001.C"]["analytic"] * units.LBF_N
    for k, name in enumerate(("H1", "H2", "H3")):
        cut = H.copy()
        cut[k] = 0.0
        pole = np.linalg.eigvals(A - B @ (C * cut)[None, :]).real.max()
        c = claims[f"doc001.feedback_removed.{name}.max_real_pole_per_s"]
        assert pole > 0 and c["analytic"] == pytest.approx(pole, rel=1e-6)
        assert c["mujoco"] == pytest.approx(pole, rel=1e-6)
        if pole > 1.0:  # falls within the run
            assert 0 < claims[f"doc001.feedback_removed.{name}.fall_s"]["mujoco"] < 10 / pole
        else:  # only slowly unstable: said so, and MuJoCo's cart speed grows at the pole's rate
            growth = claims[f"doc001.feedback_removed.{name}.cart_speed_growth_per_s"]
            assert growth["mujoco"] == pytest.approx(pole, rel=1e-4)
            words = f"slowly unstable: the pendulum stays up for the whole 20 s; e-folding time {1 / pole:.2g} s"
            assert growth["note"].startswith(words) and "'complete instability'" in growth["note"]
    assert {"H1", "H2"} == {n for n in ("H1", "H2", "H3") if f"doc001.feedback_removed.{n}.fall_s" in claims}
    assert abs(claims["doc001.table1.nonlinear_vs_linear.peak_rel"]["mujoco"]) < 1e-4  # "insignificant"
    for target in ("pendulum", "cart"):
        assert claims[f"doc001.push_{target}.largest_survived_Ns"]["mujoco"] > 0.05


def test_doc000s_linear_vs_nonlinear_difference_is_the_rigid_bodys_alone(report):
    """Doc 000 eqs (5)-(6) (massless carriage, the lateral force the PD's u = U - P theta - D theta_dot, no
    limit reached) and their linearisation, both by solve_ivp (rtol 1e-10): MuJoCo's converged largest
    difference +- its estimate holds the exact one, and the limits' effect is most of the paper's 0.8 deg."""
    import math

    from scipy.integrate import solve_ivp

    from invpend_mj.documents.doc000 import PARAMS as p

    claims = json.loads((report / "results.json").read_text())["claims"]
    P, D, U = claims["doc000.P"]["analytic"], claims["doc000.D"]["analytic"], 50932.0

    def f(t, s, nonlinear):
        x, th, xd, thd = s
        u = U - P * th - D * thd  # the PD of eq (20) on theta (P, D < 0 as printed), U the step
        c, sn = (math.cos(th), math.sin(th)) if nonlinear else (1.0, th)
        mass = np.array([[p.M + p.m, p.m * p.l * c], [p.m * p.l * c, p.m * p.l ** 2 + p.I]])
        rhs = np.array([u - p.b * xd + (p.m * p.l * thd ** 2 * sn if nonlinear else 0.0),
                        p.m * p.g * p.l * sn - p.c * thd])
        return [xd, thd, *np.linalg.solve(mass, rhs)]

    t = np.linspace(0, 10, 1_000_001)
    theta = [solve_ivp(f, (0, 10), [0, 0, 0, 0], t_eval=t, args=(nl,), rtol=1e-10, atol=1e-13, method="DOP853").y[1]
             for nl in (True, False)]
    exact = math.degrees(np.abs(theta[0] - theta[1]).max())
    c = claims["doc000.linear_vs_nonlinear.max_abs_diff_deg"]
    assert abs(c["mujoco"] - exact) <= c["mujoco_error_est"] <= 1e-3 * exact, (c, exact)
    assert claims["doc000.limits_effect.max_abs_diff_deg"]["mujoco"] > 10 * exact


def test_each_simulated_claim_says_what_its_run_includes(report):
    claims = json.loads((report / "results.json").read_text())["claims"]
    simulated = {cid: c for cid, c in claims.items() if "mujoco_error_est" in c}
    assert len(simulated) >= 25 and all(c["mujoco_includes"].startswith("rigid-body nonlinearity") for c in
                                        simulated.values())
    assert "+-10 N force limit" in claims["doc001.table1.nonlinear.peak_rad"]["mujoco_includes"]  # the model's
    assert "60 deg/s" in claims["doc000.t_r_s"]["mujoco_includes"]  # the paper's setting
    assert "60 deg/s" not in claims["doc000.linear_vs_nonlinear.max_abs_diff_deg"]["mujoco_includes"]


def test_the_sentences_no_claim_checks_are_listed_with_their_reason(report):
    from invpend_mj.app.reproduce.typeset import maths
    from invpend_mj.documents import DOCUMENTS

    md, html = (report / "report.md").read_text(), (report / "report.html").read_text()
    for doc in DOCUMENTS.values():
        assert doc.UNCHECKED
        for where, sentence, why in doc.UNCHECKED:
            assert f'- {where}: "{sentence}": {maths(why)}' in md  # the reason's maths typeset
            assert sentence.split(" ...")[0].split("'")[0][:40] in html


def test_the_report_scrolls_its_tables_and_says_how_to_open_the_logs(report):
    from invpend_mj.app.reproduce.report import LOGS_HOWTO
    from invpend_mj.io import mcapread
    from invpend_mj.sim import record

    html, md = (report / "report.html").read_text(), (report / "report.md").read_text()
    assert "<meta name='viewport' content='width=device-width, initial-scale=1'>" in html
    assert html.count("<table") == html.count("<div class='scroll'><table") >= 5  # each table in its own box
    import html as markup

    for line in LOGS_HOWTO:
        assert line in md and markup.escape(line) in html
    for c in record.TABLE:
        assert f"| `{c.name}` | {c.unit} | {c.topic} |" in md
    # the Python line does what it says on a log of the report
    log = next((report / "logs").glob("001_table1_step_exact_gains.mcap"))
    theta = mcapread.read_log(log).topics["/state"]["theta_rad"]
    assert len(theta) > 1000 and abs(theta).max() == pytest.approx(0.00545, rel=2e-3)


ASCII_MATHS = re.compile(r"\btheta|\bomega|\+-|\^2|_dot\b|\bxi\b")
"""The code's ASCII maths, which the report's prose shows as symbols (θ, ω, ±, ², θ̇, ξ)."""


def test_the_report_has_its_title_summary_contents_and_claims_alike_in_both_formats(report):
    import html as markup

    import mujoco

    md, page = (report / "report.md").read_text(), (report / "report.html").read_text()
    claims = json.loads((report / "results.json").read_text())["claims"]
    for text in (md, page):
        assert f"MuJoCo {mujoco.__version__}" in text
    for doc in ("000", "001", "002"):  # the summary, counted here from results.json
        mine = [c for cid, c in claims.items() if cid.startswith(f"doc{doc}.")]
        verdicts = [c["verdict"] for c in mine]
        counts = [len(mine), verdicts.count("agrees")]
        row = next(line for line in md.splitlines() if line.startswith(f"| [{doc}: "))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert [int(cells[1]), int(cells[2])] == counts
        assert int(cells[4]) == verdicts.count("approximation") and int(cells[5]) == verdicts.count("not-printed")
        severities = [c["severity"] for c in mine if c["verdict"] == "misprint"]
        assert sum(int(n) for n in re.findall(r"(\d+) [a-z-]+", cells[3])) == len(severities)
        assert f"<a href='#doc{doc}'>" in page and f"id='doc{doc}'" in page and f"id='doc{doc}-claims'" in page
    for png in (report / "figures").glob("*.png"):
        assert f"id='fig-{png.stem}'" in page and f"(#fig-{png.stem})" in md
    for cid, c in claims.items():  # a label and the document's words beside each claim, in both
        assert c["label"] and c["quote"], cid
        assert markup.escape(c["quote"]) in page and c["quote"] in md, cid
        for link in c.get("logs", []) + ([c["figure"]] if "figure" in c else []):
            assert (report / link).is_file(), (cid, link)
    from invpend_mj.app.reproduce.report import LEGEND, READING

    for name, meaning in LEGEND:
        assert f"**{name}**: {meaning}" in md and f"<b>{markup.escape(name)}</b>: {markup.escape(meaning)}" in page
    for line in READING:
        assert line in md and markup.escape(line) in page
    # the notes, misprints and approximations of report.md are report.html's, line for line
    lists = [line[2:] for line in md.splitlines() if line.startswith("- ") and "(doc0" in line]
    assert len(lists) > 30 and all(f"<li>{markup.escape(x)}</li>" in page for x in lists)
    # prose typeset: claim rows, lists and captions carry no ASCII maths (ids and file names aside)
    prose = [line for line in md.splitlines() if line.startswith(("| **", "- ", "*"))]
    prose = [re.sub(r"`[^`]*`|\(doc0[^)]*\)|\[[^\]]*\]\([^)]*\)|logs/\S+", "", line) for line in prose]
    assert not [line for line in prose if ASCII_MATHS.search(line)][:3]


@pytest.mark.parametrize("ascii_text, shown", [
    ("theta_dot0 = 0, |theta| <= 1 deg", "θ̇₀ = 0, |θ| ≤ 1°"),
    ("K/(s^2 + omega0^2), omega_z = 2 rad/s", "K/(s² + ω₀²), ω_z = 2 rad/s"),
    ("+-20 deg and 60 deg/s", "±20° and 60°/s"),
    ("printed 5.39e-3, last |theta| > 0.02 x its peak", "printed 5.39×10⁻³, last |θ| > 0.02 × its peak"),
    ("poles -1.25-5j and theta(inf)", "poles −1.25 − 5j and θ(∞)"),
    ("x_dot(10 s), phi, zeta 0.7, xi = 0.6; maximum, the three-state law",
     "ẋ(10 s), φ, ζ 0.7, ξ = 0.6; maximum, the three-state law"),
])
def test_the_reports_prose_shows_its_maths_as_symbols(ascii_text, shown):
    from invpend_mj.app.reproduce.typeset import maths, number

    assert maths(ascii_text) == shown
    assert number(-1.2815e-05) == "−1.2815×10⁻⁵" and number(-461049.13) == "−461049"


def test_the_documents_sensor_cases_stay_up_as_their_linear_loops_say(report):
    """Doc 002 section 2.3.1 from the encoders and doc 001's rig with its noisy sensors (invpend_mj.sim.observer)."""
    claims = json.loads((report / "results.json").read_text())["claims"]
    rig = claims["doc001.rig_sensors.theta_rms_deg"]
    # a 10 s run holds about 50 of the loop's correlation times: its rms within 30 % of the stationary one
    assert 0.7 < rig["mujoco"] / rig["analytic"] < 1.3
    enc = claims["doc002.task2.encoders.theta_rms_deg"]
    count = 360 / 4096
    # the unquantised linear loop settles (what is left of it is Task 2's own decay); the counts leave a cycle of
    # about a count
    assert enc["analytic"] < 0.15 * enc["mujoco"] and 0.3 * count < enc["mujoco"] < 2 * count
    assert enc["mujoco_error_est"] < enc["mujoco"] / 2  # the cycle's spread over the steps
    for claim, figure in ((enc, "figures/002_task2_encoders.png"), (rig, "figures/001_rig_sensors.png")):
        assert claim["figure"] == figure and (report / figure).exists()


def test_each_mujoco_number_is_converged_within_its_budget(report):
    """Issue 13: a MuJoCo number's discretisation error estimate is at most a tenth of the printed value's last
    digit (its digits as printed), else 1e-4 of its value (of 1 for a ratio), the searches' results (regions of
    attraction, largest pushes) too. The loop that reads quantised encoders is left out: its limit cycle does not
    converge as h shrinks (its estimate is a spread, said in its note; docs/results.md)."""
    from decimal import Decimal

    claims = json.loads((report / "results.json").read_text())["claims"]
    checked = 0
    for cid, c in claims.items():
        if c.get("mujoco_error_est") is None or cid == "doc002.task2.encoders.theta_rms_deg":
            continue
        if c["printed_text"] is not None:
            budget = 10.0 ** Decimal(c["printed_text"]).as_tuple().exponent / 10
        else:
            budget = 1e-4 * (1.0 if c["unit"] == "1" else abs(c["mujoco"]))
        assert c["mujoco_error_est"] <= budget, (cid, c["mujoco"], c["mujoco_error_est"], budget)
        checked += 1
    assert checked >= 37


def test_the_converged_regions_of_the_ideal_nozzle_are_their_static_bounds(report):
    """With the ideal nozzle and no rate limit, the largest theta0 brought back is where the largest lateral force
    just holds the pendulum at rest: atan(Z_max / (m g)), Z_max = T (angle unbounded) or T sin 20 deg (section 1;
    computed here). The regions converged in the step hold it within their estimates, themselves within 1e-4 (at
    the model's step alone the boundaries sit 0.02-0.04 deg below it)."""
    import math

    claims = json.loads((report / "results.json").read_text())["claims"]
    m, g, T = 15180.0, 9.81, 148916.0
    for case, z_max in (("no_limits", T), ("position_limit", T * math.sin(math.radians(20)))):
        c = claims[f"doc000.roa_deg.{case}"]
        bound = math.degrees(math.atan(z_max / (m * g)))
        assert abs(c["mujoco"] - bound) <= c["mujoco_error_est"] <= 1e-4 * bound, (case, c, bound)


def _doc000_step(limited: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """(t, theta, largest |Z|) of doc 000's step U = 50932 N under its PD (eq (20), omega_z = 2 rad/s), from eqs
    (5)-(6) (the theta_dot^2 term with its sin theta) with the MJCF's carriage and nozzle masses (1e-6 + 1e-9 kg),
    solve_ivp (DOP853, rtol 1e-12), sampled every 10 us over 10 s. The lateral force Z = T sin(phi) follows the
    nozzle setpoint phi_c = asin(u / T) clipped to +-20 deg: ``limited`` with the ideal nozzle rate-limited at
    60 deg/s (phi slews at +-60 deg/s while phi_c runs away faster, and is phi_c otherwise: the switches are
    events), else Z = u (the nozzle angle unbounded, |u| < T throughout)."""
    from scipy.integrate import solve_ivp

    m, M, I, l, g, T, U = 15180.0, 1e-6 + 1e-9, 4.2138e5, 5.4, 9.81, 148916.0, 50932.0
    rate, limit, wz = np.radians(60.0), np.radians(20.0), 2.0
    P, D = -(I / l * wz**2 + m * g), -2 * I / l * wz

    def accel(s, Z):
        th, thd = s[1], s[3]
        c, sn = np.cos(th), np.sin(th)
        return np.linalg.solve([[M + m, m * l * c], [m * l * c, I + m * l * l]],
                               [Z + m * l * sn * thd * thd, m * g * l * sn])

    def setpoint(s):
        """phi_c and its rate along the tracking motion (Z = T sin phi_c)."""
        u = U - P * s[1] - D * s[3]
        phi = np.arcsin(np.clip(u / T, -1, 1))
        if abs(phi) >= limit:
            return float(np.sign(phi) * limit), 0.0
        du = -P * s[3] - D * accel(s, T * np.sin(phi))[1]
        return float(phi), float(du / (T * np.cos(phi)))

    def rhs(mode):
        def f(t, s):
            Z = T * np.sin(s[4]) if mode else T * np.sin(setpoint(s)[0])
            acc = accel(s, Z)
            return [s[2], s[3], acc[0], acc[1], mode * rate if mode else setpoint(s)[1]]
        return f

    t = np.linspace(0.0, 10.0, 1_000_001)
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    if not limited:
        free = lambda _, s: [s[2], s[3], *accel(s, U - P * s[1] - D * s[3])]
        sol = solve_ivp(free, (0, 10), [0, 0, 0, 0], **opts)
        theta = sol.sol(t)[1]
        return t, theta, float(np.abs(U - P * theta - D * sol.sol(t)[3]).max())
    def meets(mode):  # phi, slewing in the direction of mode, reaches phi_c from behind
        event = lambda _, s: s[4] - setpoint(s)[0]
        event.terminal, event.direction = True, mode
        return event

    outruns = lambda _, s: abs(setpoint(s)[1]) - rate
    outruns.terminal, outruns.direction = True, 1
    theta, peak, start, state, mode = np.empty(len(t)), 0.0, 0.0, np.zeros(5), 1  # phi below phi_c: slew up
    while start < 10.0:
        sol = solve_ivp(rhs(mode), (start, 10.0), state, events=meets(mode) if mode else outruns, **opts)
        span = (t >= start) & (t <= sol.t[-1])
        if span.any():
            seg = sol.sol(t[span])
            theta[span] = seg[1]
            Z = T * np.sin(seg[4]) if mode else T * np.sin([setpoint(col)[0] for col in seg.T[::50]])
            peak = max(peak, float(np.abs(Z).max()))
        start, state = sol.t[-1], sol.y[:, -1].copy()
        if start < 10.0:  # a switch: slew toward phi_c while it runs away faster than the limit, else follow it
            state[4], speed = setpoint(state)
            mode = 0 if abs(speed) <= rate else int(np.sign(speed))
            peak = max(peak, abs(T * np.sin(state[4])))
    return t, theta, peak


def test_doc000_s_step_covers_the_exact_solution_of_its_equations(report):
    """Doc 000's step: each MuJoCo number +- its estimate holds the value of eqs (5)-(6) solved here (the paper's
    setting, and with no nozzle limits against the linear model), within the reference's own 1e-9 deg."""
    import math

    from scipy.integrate import solve_ivp

    claims = json.loads((report / "results.json").read_text())["claims"]
    t, paper, corner = _doc000_step(limited=True)
    _, free, _ = _doc000_step(limited=False)
    m, I, l, g, U, wz = 15180.0, 4.2138e5, 5.4, 9.81, 50932.0, 2.0
    P, D = -(I / l * wz**2 + m * g), -2 * I / l * wz
    linear = solve_ivp(lambda _, s: [s[1], (m * g * l * s[0] - l * (U - P * s[0] - D * s[1])) / I], (0, 10), [0, 0],
                       method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t).y[0]  # eqs (5)-(6) linearised, M = 0
    final = paper[-1]
    exact = {
        "doc000.theta_ss_deg": math.degrees(final),
        "doc000.settling_2pct_s": _last_exit(t, np.abs(paper / final - 1) - 0.02),
        "doc000.force_limit_respected": corner,
        "doc000.linear_vs_nonlinear.max_abs_diff_deg": float(np.degrees(np.abs(free - linear)).max()),
        "doc000.limits_effect.max_abs_diff_deg": float(np.degrees(np.abs(paper - free)).max()),
    }
    for cid, value in exact.items():
        c = claims[cid]
        slack = 1e-9 if c["unit"] == "deg" else 0.0
        assert abs(c["mujoco"] - value) <= c["mujoco_error_est"] + slack, (cid, c["mujoco"], value)
