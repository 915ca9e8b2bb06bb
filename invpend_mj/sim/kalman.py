"""The Kalman filter's noise model and gain: the measurement covariance from the sensors' noise and counts, the process
variance from the law and the plant, and the steady-state gain of the discrete filter (scipy's Riccati solver).
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.linalg

from invpend_mj.controllers import StateFeedback
from invpend_mj.errors import InputError
from invpend_mj.linear.analytic import LinearModel
from invpend_mj.sim.measurement import Sensors

PROCESS_THETA = math.radians(0.1)
"""Default Kalman process noise: the force the law commands for this much theta, N (a plant's own scale)."""


NOISE_RATIO = (1e-3, 1e6)
"""Kalman process std over the smallest measurement std (N per the state's SI unit), least and most: on the bundled
carts (measuring x, or x and theta, at 0.1 to 10 ms) scipy's Riccati solver fails on some ratios below 1e-4 and
above 3e8 (no finite solution, or estimator poles at |z| = 1) and on none from 1e-3 to 1e6."""


def noise_covariance(sensors: Sensors) -> np.ndarray:
    """The Kalman filter's measurement noise covariance: std^2 + a count's width^2 / 12."""
    var = [sensors.noise.get(n, 0.0) ** 2 + sensors.quantum(n) ** 2 / 12.0 for n in sensors.measured]
    for name, v in zip(sensors.measured, var):
        if v <= 0:
            raise InputError(
                f"--observer kalman: the sensor of {name} is perfect (its --noise std 0 or not given, no --counts "
                f"for it); the Kalman filter weighs each sensor by its noise"
            )
    return np.diag(var)


def process_variance(law: StateFeedback, lin: LinearModel, process_std: float | None) -> float:
    """The variance of the force disturbance the Kalman filter assumes, N^2."""
    if process_std is None:
        process_std = (
            abs(float(np.ravel(law.K)[lin.states.index("theta")])) * PROCESS_THETA if "theta" in lin.states else 1.0
        )
    if not (math.isfinite(process_std) and process_std > 0):
        raise InputError(f"--process-std-N {process_std:g}: expected a finite std > 0")
    return process_std**2


def kalman_gain(Ad: np.ndarray, Bd: np.ndarray, C: np.ndarray, R: np.ndarray, q: float) -> np.ndarray:
    """The steady-state discrete Kalman gain of python-control's ``dlqe`` with G = Bd, QN = q.

    The gain depends only on the ratio of the process to the measurement noise. Refused (InputError naming
    ``--process-std-N``) where the process std over the smallest measurement std is outside NOISE_RATIO: the single
    noise input's Riccati equation then nears a singular limit (scipy fails on some such ratios and not others).
    Both noises are divided by the largest entry of either, and Bd q Bd' made exactly symmetric (python-control's
    symmetry check is absolute: 1e21 N^2 fails it on rounding); a LinAlgError or ill-conditioning warning from
    scipy, or an estimator that is not stable, is refused too."""
    ratio = math.sqrt(q / float(np.min(np.diag(R))))
    least, most = NOISE_RATIO
    why = f"{ratio:.3g} times the smallest measurement std; expected {least:g} to {most:g} times"
    if least <= ratio <= most:
        Q = q * np.outer(Bd, Bd)
        Q = (Q + Q.T) / 2
        scale = max(float(np.abs(Q).max()), float(np.abs(R).max()))
        with warnings.catch_warnings():
            warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
            try:
                L, _, E = control.dlqe(Ad, np.eye(len(Ad)), C, Q / scale, R / scale)
                why = "" if np.max(np.abs(E)) < 1 else f"its estimator is unstable, |z| = {np.max(np.abs(E)):.3g}"
            except (np.linalg.LinAlgError, scipy.linalg.LinAlgWarning, ValueError) as exc:
                why = " ".join(str(exc).split())
    if why:
        raise InputError(
            f"--process-std-N {math.sqrt(q):g}: the Kalman filter cannot be designed ({why}); change "
            f"--process-std-N or the measurement noise (--noise, --counts)"
        )
    return np.asarray(L)
