"""The designs of documents 000-002, each checked against an independent computation."""

import math

import control
import mujoco
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from invpend_mj.app.cli import main
from invpend_mj.controllers import (
    DESIGNS,
    lqr,
    pd_aircraft,
    pole_placement,
    pole_placement_integral,
    root_locus_pd,
    root_locus_pid,
    three_state,
)
from invpend_mj.controllers.checks import DesignError
from invpend_mj.controllers.root_locus import pi_closed_loop_polynomial
from invpend_mj.conventions import STATES
from invpend_mj.design import laws
from invpend_mj.documents.doc000 import PARAMS as DOC000
from invpend_mj.documents.doc001 import PARAMS as DOC001
from invpend_mj.documents.doc002 import PARAMS as DOC002
from invpend_mj.documents.doc002 import TASK2_POLES, TASK3_POLES
from invpend_mj.linear import analytic, linearize
from invpend_mj.model import bundled, extract, upright
from invpend_mj.model.allocation import nozzle_setpoint


def mujoco_model(name):
    mj = bundled.load_model(name)
    return linearize.cartpole(mj, extract.find_cartpole(mj, name), key=upright.equilibrium_key(mj))


def sorted_poles(A):
    return np.sort_complex(np.linalg.eigvals(A))


@pytest.mark.parametrize("plant", [analytic.state_space(DOC002), mujoco_model("cartpole_katupitiya")],
                         ids=["analytic", "mujoco"])
def test_task2_places_the_requested_poles(plant):
    law = pole_placement(plant)
    A_cl = plant.A - plant.B @ law.K[None, :]
    assert_allclose(sorted_poles(A_cl), np.sort_complex(np.array(TASK2_POLES)), rtol=1e-8)


@pytest.mark.parametrize("plant", [analytic.state_space(DOC002), mujoco_model("cartpole_katupitiya")],
                         ids=["analytic", "mujoco"])
def test_task3_places_the_double_pole(plant):
    law = pole_placement_integral(plant)
    A_cl = law.closed_loop(plant).A
    # A double eigenvalue is computed only to sqrt(machine eps) (~1e-7 rel), so compare the
    # characteristic polynomial, which is what placement sets, to 1e-8 relative.
    assert_allclose(np.poly(A_cl).real, np.poly(TASK3_POLES).real, rtol=1e-8)
    simple = [p for p in TASK3_POLES if p != -4.5396]
    got = sorted_poles(A_cl)
    for p in simple:
        assert np.min(np.abs(got - p)) < 1e-8 * abs(p)


def test_printed_task2_K_places_other_poles():
    r = laws.design("cartpole_katupitiya", "pole-placement")
    printed_poles = np.array(r.printed.K_poles)
    # Independent: the printed K in the document's order on eq (2.22)'s printed matrices.
    A = np.array([[0, 1, 0, 0], [20.601, 0, 0, 0], [0, 0, 0, 1], [-0.4905, 0, 0, 0]])
    B = np.array([[0], [-1], [0], [0.5]])
    K = np.array([[-584.078, -236.387, -182.829, -84.5261]])
    assert_allclose(np.sort_complex(printed_poles), sorted_poles(A - B @ K), rtol=1e-4)
    assert np.min(np.abs(printed_poles.real)) < 0.1  # nowhere near -1.25 +- 5j, -4.5396, -2.9748


def test_reference_scaling_settles_the_cart_at_the_set_point():
    plant = analytic.state_space(DOC002)
    law = pole_placement(plant, setpoint_state="x")
    sys = law.closed_loop(plant)
    # Independent: the DC gain from r to x of python-control's own feedback construction.
    K = law.K[None, :]
    ref = control.ss(plant.A - plant.B @ K, plant.B * law.k_r, [[1, 0, 0, 0]], [[0]])
    assert control.dcgain(ref) == pytest.approx(1.0, rel=1e-10)
    assert control.dcgain(sys)[0] == pytest.approx(1.0, rel=1e-10)


def test_doc000_pd_gains_and_steady_state():
    law = pd_aircraft(analytic.state_space(DOC000))
    g = law.gains
    # Eq (20) and section 4: printed to the unit.
    assert g["P_N_per_rad"] == pytest.approx(-461049, abs=0.5)
    assert g["D_Ns_per_rad"] == pytest.approx(-312133, abs=0.5)
    # Eq (21): theta(inf) = -l/(I omega_z^2) U; printed 9 deg 21 min for U = 50932 N (sign dropped).
    theta_ss = g["theta_ss_rad_per_N"] * 50932
    assert theta_ss == pytest.approx(-DOC000.l * 50932 / (DOC000.I * 4))
    assert abs(math.degrees(theta_ss)) == pytest.approx(9 + 21 / 60, abs=0.5 / 60)
    assert g["t_r_s"] == 3.5


def test_doc000_pd_step_matches_python_control_feedback():
    plant = analytic.state_space(DOC000)
    law = pd_aircraft(plant)
    t = np.linspace(0, 10, 1001)
    mine = control.forced_response(law.closed_loop(plant), T=t, U=50932 * np.ones_like(t)).outputs[1]
    # Independent: G = K/(s^2 + omega0^2) with H = P + D s in python-control's feedback (eq (17)).
    K, w0sq = analytic.pendulum_gain_and_frequency(DOC000)
    G = control.tf([K], [1, 0, w0sq])
    H = control.tf([law.gains["D_Ns_per_rad"], law.gains["P_N_per_rad"]], [1])
    ref = control.forced_response(control.feedback(G, H), T=t, U=50932 * np.ones_like(t)).outputs
    assert_allclose(mine, ref, atol=1e-9)


def test_nozzle_allocation():
    T, limit = 148916.0, math.radians(20)
    assert nozzle_setpoint(0.0, T, limit) == 0.0
    assert nozzle_setpoint(T * math.sin(0.1), T, limit) == pytest.approx(0.1, rel=1e-12)  # phi = asin(Z / T)
    assert nozzle_setpoint(1e9, T, limit) == pytest.approx(limit)
    assert nozzle_setpoint(-60000.0, T, limit) == pytest.approx(-limit)


@pytest.mark.parametrize("plant", [analytic.state_space(DOC001), mujoco_model("cartpole_hamidi1973")],
                         ids=["analytic", "mujoco"])
def test_doc001_three_state_places_eq35(plant):
    law = three_state(plant)
    sub = plant.subset(("theta", "theta_dot", "x_dot"))
    K = np.array([law.K[plant.states.index(s)] for s in sub.states])
    assert_allclose(sorted_poles(sub.A - sub.B @ K[None, :]), np.sort_complex(np.array([-5, -6 - 8j, -6 + 8j])), rtol=1e-8)
    # The thesis's C = -m1 l makes theta/r exactly s / ((s+5)(s^2+12s+100)), eq (35).
    tf = control.ss2tf(control.ss(sub.A - sub.B @ K[None, :], sub.B * law.k_r, [[1, 0, 0]], [[0]]))
    num = tf.num[0][0] / tf.den[0][0][0]
    assert_allclose(num[-2:], [1.0, 0.0], atol=1e-9)


def test_doc001_printed_gains_h2_is_the_misprint():
    r = laws.design("cartpole_hamidi1973", "three-state")
    p = r.printed
    assert p.inconsistent == ["H2"]
    # Independent: eq (36a)-(36c) solved by hand in US units (slug, ft): H2 = 17 + 500 l/g.
    g, l = 32.174, 8 / 12
    assert p.gains["H2"].computed == pytest.approx(17 + 500 * l / g, rel=1e-5)
    assert p.gains["H1"].computed == pytest.approx(160 + (g / l) * (1 + 0.25 / 2), rel=1e-5)
    # The printed gains' polynomial, from eq (29)'s coefficient formulas in US units.
    m1, m2, Kf, C = 2 / g, 0.25 / g, 0.013, -0.0414
    H1, H2, H3 = 214.2935, 27.7789, 15.8549
    expected = [1, Kf / m1 - C * H2 / (m1 * l) + C * H3 / m1, -g / l - m2 * g / (m1 * l) - C * H1 / (m1 * l),
                -Kf * g / (m1 * l) - C * g * H3 / (m1 * l)]
    assert_allclose(p.closed_loop_polynomial, expected, rtol=1e-4)


def test_root_locus_pd_and_pid_poles_and_the_pi_that_cannot():
    plant = analytic.state_space(DOC002)
    pd = root_locus_pd(plant)
    a = (DOC002.M + DOC002.m) * DOC002.g / (DOC002.M * DOC002.l)
    # Independent closed loop of u = Kp theta + Kd theta_dot on eq (2.12): s^2 + Kd s + Kp - a (b = 1).
    assert_allclose(np.sort_complex(np.roots([1, pd.gains["Kd_Ns_per_rad"], pd.gains["Kp_N_per_rad"] - a])),
                    np.sort_complex(np.array([p for p in pd.poles if abs(p) > 1e-9])), rtol=1e-9)
    pid = root_locus_pid(plant)
    sub = [p for p in pid.poles if abs(p) > 1e-9]
    assert_allclose(np.sort_complex(np.array(sub)), np.sort_complex(np.roots(np.poly([-8, -5.6 + 5.713142742834281j, -5.6 - 5.713142742834281j]))), rtol=1e-8)
    for Kp, Ki in ((30.0, 1.0), (100.0, 50.0), (1e4, 1e3)):
        assert np.max(np.roots(pi_closed_loop_polynomial(plant, Kp, Ki)).real) >= 0


def test_lqr_gain_is_optimal_by_its_lyapunov_cost():
    # Independent of the design's Riccati solver: for the law's own K, the cost matrix P of the
    # closed loop solves the Lyapunov equation (A - BK)' P + P (A - BK) + Q + K' r K = 0; K is the
    # LQR optimum exactly when it is stabilising and K = B' P / r (the stationarity condition).
    plant = analytic.state_space(DOC002)
    Q, r = np.diag([2.0 if s == "x" else 5.0 if s == "theta" else 0.0 for s in plant.states]), 0.1
    law = lqr(plant, q=dict(zip(plant.states, np.diag(Q))), r=r)  # every weight named (one not named keeps its default)
    A, B, K = plant.A, plant.B[:, [0]], law.K[None, :]
    Acl = A - B @ K
    assert np.all(np.linalg.eigvals(Acl).real < 0)
    P = scipy.linalg.solve_continuous_lyapunov(Acl.T, -(Q + K.T @ K * r))
    assert_allclose(K, B.T @ P / r, rtol=1e-8)


def test_design_input_checks():
    plant = analytic.state_space(DOC002)
    with pytest.raises(DesignError, match="3 poles given"):
        pole_placement(plant, poles=[-1, -2, -3])
    with pytest.raises(DesignError, match="no complex conjugate"):
        pole_placement(plant, poles=[-1 + 1j, -1 + 1j, -2, -3])
    blind = analytic.LinearModel(plant.A, np.zeros((4, 1)))
    with pytest.raises(DesignError, match="not controllable: smallest PBH singular value 0 at the eigenvalue"):
        pole_placement(blind)


def test_two_identical_pendulums_on_one_input_are_refused_with_their_singular_value():
    # two identical decoupled cart-pendulums driven by one force: each mode is there twice, and one force cannot
    # move the two copies apart (x1 - x2 obeys the free dynamics): uncontrollable, though each copy alone is not
    one = analytic.state_space(DOC002)
    A, B = scipy.linalg.block_diag(one.A, one.A), np.vstack([one.B, one.B])
    assert np.linalg.matrix_rank(control.ctrb(one.A, one.B)) == 4  # python-control: each copy is controllable
    twin = analytic.LinearModel(A, B, tuple(f"{s}_{k}" for k in (1, 2) for s in one.states))
    for designed in (lambda: lqr(twin), lambda: pole_placement(twin, poles=[-1, -2, -3, -4, -5, -6, -7, -8])):
        with pytest.raises(DesignError) as refused:
            designed()
        message = str(refused.value)
        sigma = float(message.split("smallest PBH singular value ")[1].split()[0])
        assert sigma < 1e-12 and "at the eigenvalue" in message
    assert np.linalg.matrix_rank(control.ctrb(A, B)) < 8  # python-control's Kalman rank agrees, on this one


def test_every_design_runs_on_a_user_mjcf_linearisation(write_xml):
    path = write_xml("""<mujoco><option gravity="0 0 -9.81"/><worldbody><body name="c">
      <joint name="s" type="slide" axis="1 0 0"/><geom type="box" size="0.2 0.1 0.05" mass="1"/>
      <body name="p"><joint name="h" type="hinge" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.02" mass="0.2"/>
      </body></body></worldbody><actuator><motor joint="s" ctrlrange="-30 30"/></actuator></mujoco>""")
    model = mujoco.MjModel.from_xml_path(str(path))
    h = model.opt.timestep
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    Ad, Bd = np.zeros((4, 4)), np.zeros((4, 1))  # MuJoCo's own discrete linearisation, not the design's model
    mujoco.mjd_transitionFD(model, data, 1e-6, True, Ad, Bd, None, None)
    # MuJoCo's state (qpos s, h; qvel s, h) is (x, theta, x_dot, theta_dot): a hinge about +y tips the pole to +x
    for name in DESIGNS:
        r = laws.design(str(path), name, plant="mujoco")
        law = r.law
        K = np.array([[law.K[law.states.index(n)] if n in law.states else 0.0 for n in STATES]])
        if law.integral_of:  # u = -K x + k_i xi, xi' = r - (the state it integrates), r = 0
            row = -h * np.eye(1, 4, STATES.index(law.integral_of))
            loop = np.block([[Ad - Bd @ K, Bd * law.k_i], [row, np.ones((1, 1))]])
        else:
            loop = Ad - Bd @ K
        radius = np.abs(np.linalg.eigvals(loop))
        assert np.all(radius <= 1 + 1e-7), (name, radius)  # inside the unit circle (PD on theta: the cart's at 1)
        if name == "pole-placement":  # and where the design placed them: |z| = exp(Re(p) h), to the sampling's O(h)
            assert_allclose(np.sort(radius), np.sort(np.exp(np.real(r.poles_mujoco) * h)), rtol=1e-3)


def test_design_cli_warns_when_the_force_exceeds_the_actuator(capsys, tmp_path):
    assert main(["design", "cartpole_hamidi1973", "--controller", "three-state", "--theta0-deg", "20"]) == 0
    assert "more than the actuator's 10 N" in capsys.readouterr().err
    assert main(["design", "cartpole_katupitiya", "--controller", "nope"]) == 2
    assert main(["design", "cartpole_katupitiya", "--controller", "lqr", "--poles", "-1"]) == 2
    png = tmp_path / "rl.png"
    assert main(["design", "cartpole_katupitiya", "--controller", "root-locus-pd", "--png", str(png),
                 "--json", str(tmp_path / "d.json")]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_three_state_step_matches_python_control_feedback():
    plant = analytic.state_space(DOC001)
    law = three_state(plant)
    t = np.linspace(0, 3, 601)
    mine = control.step_response(law.closed_loop(plant), T=t).outputs[plant.states.index("theta")]
    # Independent: the thesis's loop, Figure 5: plant theta/u times C, state feedback H in ss form.
    sub = plant.subset(("theta", "theta_dot", "x_dot"))
    H = np.array([[law.gains["H1_per_s2"], law.gains["H2_per_s"], law.gains["H3_per_ms"]]])
    G = control.ss(sub.A, sub.B * law.gains["C_Ns2"], np.eye(3), np.zeros((3, 1)))
    loop = control.feedback(G, control.ss([], [], [], H), sign=-1)
    ref = control.step_response(loop, T=t).outputs[0]
    assert_allclose(np.squeeze(mine), np.squeeze(ref), atol=1e-12)
    # And eq (35) itself: theta/r = s / ((s+5)(s^2+12s+100)).
    eq35 = control.step_response(control.tf([1, 0], np.polymul([1, 5], [1, 12, 100])), T=t).outputs
    assert_allclose(np.squeeze(mine), np.squeeze(eq35), atol=1e-9)


def test_pole_placement_step_matches_python_control_feedback():
    plant = analytic.state_space(DOC002)
    law = pole_placement(plant, setpoint_state="x")
    t = np.linspace(0, 8, 801)
    mine = control.step_response(law.closed_loop(plant), T=t).outputs[plant.states.index("x")]
    # Independent: plant with state outputs, static gain K in python-control's feedback, r scaled.
    G = control.ss(plant.A, plant.B, np.eye(4), np.zeros((4, 1)))
    loop = control.feedback(G, control.ss([], [], [], law.K[None, :])) * law.k_r
    ref = control.step_response(loop, T=t).outputs[plant.states.index("x")]
    assert_allclose(np.squeeze(mine), np.squeeze(ref), atol=1e-12)


def test_lqr_weights_without_a_riccati_solution_are_a_design_error():
    with pytest.raises(DesignError, match="Riccati"):
        lqr(analytic.state_space(DOC002), q={"x": 1e30, "theta": 1e30}, r=1e-30)
