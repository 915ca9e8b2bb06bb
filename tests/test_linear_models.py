"""Analytic linear models against MuJoCo's linearisation and against the documents' numbers."""

import control
import mujoco
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from invpend_mj import units
from invpend_mj.documents.doc000 import PARAMS as DOC000
from invpend_mj.documents.doc001 import PARAMS as DOC001
from invpend_mj.documents.doc002 import PARAMS as DOC002
from invpend_mj.linear import analytic, linearize, validate
from invpend_mj.model import bundled, extract
from invpend_mj.params import PlantParams

PENDULUMS = ["cartpole_katupitiya", "cartpole_hamidi1973", "vectored_nozzle_aircraft"]


@pytest.mark.parametrize("name", PENDULUMS)
def test_bundled_analytic_matches_mujoco(name):
    r = validate.cartpole_report(name)
    # Centred differences with h = 1e-6 on O(1) smooth dynamics: error ~1e-10 (linearize docstring).
    assert r.max_rel_diff_A < 1e-8
    assert r.max_rel_diff_B < 1e-8
    assert_allclose(np.array(r.poles_mujoco), np.array(r.poles_analytic), atol=1e-7)


@pytest.mark.parametrize("name, doc", [("cartpole_katupitiya", DOC002), ("cartpole_hamidi1973", DOC001),
                                       ("vectored_nozzle_aircraft", DOC000)])
def test_bundled_parameters_are_the_documents(name, doc):
    p = extract.find_cartpole(bundled.load_model(name), name).params
    # The MJCF bodies need non-zero masses/inertias: 1e-10 kg m^2 bobs, a 1e-6 kg carriage.
    assert_allclose([p.m, p.l, p.b, p.g], [doc.m, doc.l, doc.b, doc.g], rtol=1e-12)
    assert abs(p.M - doc.M) <= 1e-5 * doc.m
    assert abs(p.I - doc.I) <= 5e-8 * (doc.I + doc.m * doc.l**2)  # 1e-10 vs m l^2 >= 4.7e-3


def test_doc002_matrices_of_eq_2_22():
    A, B = analytic.state_space(DOC002).A, analytic.state_space(DOC002).B
    # Eq (2.22), printed in the document's order (theta, theta_dot, x, x_dot): 20.601, -0.4905, -1, 0.5.
    assert A[3, 1] == pytest.approx(20.601, abs=5e-4)
    assert A[2, 1] == pytest.approx(-0.4905, abs=5e-5)
    assert (B[3, 0], B[2, 0]) == pytest.approx((-1.0, 0.5))


def test_doc000_eq22_from_the_mjcf_linearisation():
    model = bundled.load_model("vectored_nozzle_aircraft")
    lin = linearize.cartpole(model, extract.find_cartpole(model, "aircraft"))
    K = lin.B[lin.states.index("theta_dot"), 0]
    omega0_sq = -lin.A[lin.states.index("theta_dot"), lin.states.index("theta")]
    # Eq (22): -1.2815e-5 / (s^2 - 1.90836), to 4 significant figures as asked.
    assert K == pytest.approx(-1.2815e-5, rel=5e-5)
    assert omega0_sq == pytest.approx(-1.90836, rel=5e-5)


def test_doc000_massless_cart_is_exact():
    K, w0sq = analytic.pendulum_gain_and_frequency(DOC000)
    # Eq (15) with M = 0 exactly: K = -l/I, omega0^2 = -g m l / I.
    assert K == pytest.approx(-DOC000.l / DOC000.I, rel=1e-14)
    assert w0sq == pytest.approx(-DOC000.g * DOC000.m * DOC000.l / DOC000.I, rel=1e-14)
    with pytest.raises(ValueError, match="M = 0 and I = 0"):
        PlantParams(M=0.0, m=1.0, l=1.0, I=0.0)


def test_doc001_open_loop_tf_from_the_si_model():
    """The transfer function under eq (27), computed in the thesis's own US units."""
    m1, m2 = 2 / 32.174, 0.25 / 32.174          # slug
    l, K, g = 8 / 12, 0.013, 32.174              # ft, lbf s/ft, ft/s^2
    den_us = [1.0, K / m1, -(g / l) * (1 + m2 / m1), -K * g / (m1 * l)]
    num_us = -1 / (m1 * l)                        # rad / (lbf s^2)
    model = bundled.load_model("cartpole_hamidi1973")
    lin = linearize.cartpole(model, extract.find_cartpole(model, "rig"))
    # The thesis's states (theta, theta_dot, x_dot), eq (27): x drives nothing and drops out.
    tf = control.ss2tf(lin.subset(("theta", "theta_dot", "x_dot")).ss(outputs=("theta",)))
    num, den = tf.num[0][0], tf.den[0][0]
    num = num[-3:]  # s^2, s, 1 coefficients
    # Denominator coefficients are 1/s^k: unit-independent. 32.174 ft/s^2 is g0 to 5 digits.
    assert_allclose(den / den[0], den_us, rtol=2e-5)
    # Numerator: rad/(N s^2) in SI; convert to rad/(lbf s^2).
    assert abs(num[0]) < 1e-9 * abs(num[1]) and abs(num[2]) < 1e-9 * abs(num[1])  # -k s: zero at 0
    assert num[1] / den[0] * units.LBF_N == pytest.approx(num_us, rel=2e-5)


@pytest.mark.parametrize("integrator", ["implicitfast", "RK4"])
def test_discrete_transition_is_the_zoh_to_the_integrators_order(integrator):
    model = bundled.load_model("cartpole_katupitiya")  # RK4, its default; implicitfast as the earlier default
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    cart = extract.find_cartpole(model, "k")
    an = analytic.state_space(cart.params)
    for h in (1e-3, 1e-4):
        dis = linearize.discrete(model, cart, h)
        idx = [dis.states.index(s) for s in an.states]
        Bd = dis.Bd[idx, dis.inputs.index("force")]
        zoh = scipy.linalg.expm(np.block([[an.A, an.B[:, [0]]], [np.zeros((1, 5))]]) * h)  # exact (Ad, Bd)
        err = np.abs(dis.Ad[np.ix_(idx, idx)] - zoh[:4, :4]).max()
        if integrator == "RK4":  # RK4's one-step error ~ (|A| h)^5 / 120, below the differences' ~1e-10
            assert err < 1e-9 and np.abs(Bd - zoh[:4, 4]).max() < 1e-9
        else:  # semi-implicit Euler's one-step error is (A h)^2 / 2 ~ |A|^2 h^2 / 2, |A| ~ 20.6
            assert err < 20.6**2 * h**2 / 2 * 1.1
            assert_allclose(Bd[2:], an.B[2:, 0] * h, rtol=1e-6)  # velocity rows: B h


FOREIGN = {
    # Different names, degrees, hinge axis -y, cart damping, several geoms on one pole body.
    "degrees_minus_y": ("""
<mujoco><compiler angle="degree"/><option gravity="0 0 -9.8"/>
 <worldbody><body name="trolley" pos="0 0 1">
  <joint name="rail" type="slide" axis="1 0 0" damping="0.7" range="-90 90"/>
  <geom type="box" size="0.2 0.1 0.05" mass="1.5"/>
  <body name="stick"><joint name="pivot" type="hinge" axis="0 -1 0" range="-60 60"/>
   <geom type="box" size="0.01 0.01 0.3" pos="0 0 0.3" mass="0.2"/>
   <geom type="sphere" size="0.05" pos="0 0 0.6" mass="0.3"/>
  </body></body></worldbody>
 <actuator><motor joint="rail" gear="20" ctrlrange="-1 1"/></actuator></mujoco>""",
     dict(M=1.5, m=0.5, b=0.7, g=9.8,
          l=(0.2 * 0.3 + 0.3 * 0.6) / 0.5,
          I=0.2 * (0.02**2 + 0.6**2) / 12 + 0.4 * 0.3 * 0.05**2
          + 0.2 * (0.3 - 0.48)**2 + 0.3 * (0.6 - 0.48)**2), -1.0, 20.0),
    # A capsule pole from density, the slide along world -y, hinge about +x.
    "capsule_density_y_track": ("""
<mujoco><option gravity="0 0 -9.81"/>
 <worldbody><body name="base"><joint name="track" type="slide" axis="0 -1 0"/>
  <geom type="box" size="0.1 0.1 0.1" density="500"/>
  <body name="pole" pos="0 0 0.1"><joint name="swing" type="hinge" axis="1 0 0"/>
   <geom type="capsule" fromto="0 0 0 0 0 1" size="0.02" density="1000"/>
  </body></body></worldbody></mujoco>""", None, None, None),
    # The pendulum in a nested body with a hinge damping and an armature on the slide.
    "nested_damped": ("""
<mujoco><option gravity="0 0 -9.81"/>
 <worldbody><body name="c"><joint name="s" type="slide" axis="1 0 0" armature="0.25"/>
  <inertial pos="0 0 0" mass="3" diaginertia="1 1 1"/>
  <body name="p" pos="0 0 0.2"><joint name="h" type="hinge" axis="0 1 0" damping="0.05"/>
   <inertial pos="0 0 0.4" mass="0.4" diaginertia="0.01 0.02 0.03"/>
   <body name="tip" pos="0 0 0.8"><inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/></body>
  </body></body></worldbody></mujoco>""",
     dict(M=3.25, m=0.5, b=0.0, g=9.81, c=0.05, l=(0.4 * 0.4 + 0.1 * 0.8) / 0.5,
          I=0.02 + 1e-4 + 0.4 * (0.4 - 0.48)**2 + 0.1 * (0.8 - 0.48)**2), 1.0, None),
}


@pytest.mark.parametrize("case", list(FOREIGN))
def test_foreign_cartpole_mjcf(case, write_xml):
    text, expected, sign, gear = FOREIGN[case]
    path = write_xml(text)
    r = validate.cartpole_report(str(path))
    assert r.max_rel_diff_A < 1e-6 and r.max_rel_diff_B < 1e-6
    if expected is not None:  # hand-computed parameters (parallel-axis sums written out above)
        p = r.params
        keys = {"M": "M_kg", "m": "m_kg", "l": "l_m", "I": "I_kgm2", "b": "b_Nspm", "g": "g_mps2", "c": "c_Nmsprad"}
        for k, v in expected.items():
            assert p[keys[k]] == pytest.approx(v, rel=1e-9), k
        assert r.theta_sign == sign
    if gear is not None:
        # N per ctrl is the gear (a motor's gain is 1); the force range is gear x ctrlrange (+-1)
        assert r.force_per_ctrl_N == gear
        assert tuple(r.force_range_N) == (-gear, gear)
