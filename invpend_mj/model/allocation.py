"""How the law's force u (N, along +x) reaches a plant's actuator.

Two drives:

* ``"force"``: a motor on the cart's slide joint; ctrl = u / (force per ctrl), clamped by
  MuJoCo to its ctrlrange.
* ``"nozzle"``: doc 000's vectored nozzle. The lateral force Z = u is allocated to the nozzle
  setpoint phi = asin(Z / T) (:func:`nozzle_setpoint`), clipped to the actuator's ctrlrange;
  the engine's pid element rate-limits it (its ``act``) and its servo moves the nozzle, so the
  force that reaches the carriage is T sin(phi) of the nozzle's actual angle.

:func:`allocate` is that allocation for one plant or, with arrays of the plants' numbers, for
each simulation of a batch of model variants (each with its own thrust or gear).
"""

from __future__ import annotations

import numpy as np


def nozzle_setpoint(Z, thrust, limit, scratch: np.ndarray | None = None):
    """Return the nozzle angle setpoint phi = asin(Z/T), rad, clipped to +-limit (doc 000 eq (5)).

    Z: lateral force, N, along +x (a float or an array); T: thrust, N (a float or an array of
    the same shape). The engine enforces the rate limit (models/vectored_nozzle_aircraft.xml);
    |Z| >= T sin(limit) saturates. A float goes through a 1-element array: numpy's array arcsin
    can differ from its scalar one in the last bit, and batched runs (arrays) must equal
    one-by-one runs bit for bit; ``scratch`` is that array, reused by a caller that allocates often
    (a run's loop, :meth:`Plant.allocation`).
    """
    if isinstance(Z, (int, float)):  # min/max select exactly as np.clip does
        one = np.empty(1) if scratch is None else scratch
        one[0] = min(max(float(Z) / thrust, -1.0), 1.0)
        np.arcsin(one, out=one)
        return min(max(one.item(0), -limit), limit)
    # np.minimum(np.maximum()) selects as np.clip does (a nan stays nan), at a third of its cost on a batch's rows
    phi = np.arcsin(np.minimum(np.maximum(np.asarray(Z, dtype=float) / thrust, -1.0), 1.0))
    return np.minimum(np.maximum(phi, -limit), limit)


def allocate(u, drive: str, force_per_ctrl, thrust, nozzle_limit):
    """Return the actuator control for force ``u`` (N along +x) of a plant's ``drive``.

    "force": u / (N per ctrl); "nozzle": :func:`nozzle_setpoint` of u. The numbers are one
    plant's floats, or arrays with one entry per simulation of a batch.
    """
    if drive == "force":
        return u / force_per_ctrl
    return nozzle_setpoint(u, thrust, nozzle_limit)
