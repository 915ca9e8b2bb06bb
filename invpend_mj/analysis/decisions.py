"""A certificate's early decisions on a batch of runs (docs/certificate.md): a run inside the proven level set is
brought back ("back"), one past the braking curve is lost ("lost"), decided as the runs go.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from invpend_mj.analysis.bounded_loop import LAG
from invpend_mj.analysis.certify import Certificate
from invpend_mj.model.plant import Plant


class Decider:
    """The decisions of a certificate for the runs of a batch (``batch.run_batch``'s ``decide``): 1 brought
    back, -1 lost, 0 not known yet, for runs of ``duration`` s whose criterion looks at their last ``tail`` s."""

    def __init__(self, certificate: Certificate, plant: Plant, duration: float, tail: float = 1.0) -> None:
        self.certificate, self.deadline = certificate, duration - tail
        loop = certificate.loop
        model = plant.model
        self.nozzle = None
        if plant.drive == "nozzle":
            joint = model.actuator_trnid[plant.actuator, 0]
            self.nozzle = (
                int(model.jnt_qposadr[joint]),
                int(model.jnt_dofadr[joint]),
                int(model.actuator_actadr[plant.actuator]),
                plant.actuator,
            )
        self.columns = [(*plant.state_names, "phi", "phi_dot").index(s) for s in loop.states]
        self.rate = plant.state_names.index(f"{plant.angle}_dot")  # the (first) link's rate, for the lost set

    def __call__(self, state: tuple, qpos, qvel, act, ctrl, t: float, active: np.ndarray | None = None) -> np.ndarray:
        """Return the verdicts of every row (``active``, the rows whose runs go on, is not needed: all are
        computed at once)."""
        c = self.certificate
        theta, theta_dot = state[1], state[self.rate]
        columns = list(state)
        ok = np.ones(len(theta), dtype=bool)
        if self.nozzle is not None:
            iq, iv, ia, iu = self.nozzle
            columns += [qpos[:, iq], qvel[:, iv]]
            if ia >= 0:  # the rate limiter has caught up: the setpoint state is the command
                ok = np.abs(act[:, ia] - ctrl[:, iu]) <= LAG
        z = np.column_stack([columns[i] for i in self.columns])
        v = ((z @ c.P) * z).sum(axis=1)
        back = ok & (v <= c.levels[0])
        if back.any():  # the time bound only where it can decide (asked every 50 ms: kept cheap)
            back &= t + c.time_to_criterion(v) <= self.deadline
        verdict = back.astype(np.int8)
        if math.isfinite(c.lost.theta):
            verdict -= c.lost(theta, theta_dot)
        return verdict


def decider(
    certificates: list[Certificate | None], plants: list[Plant], duration: float, tail: float = 1.0
) -> Callable[..., np.ndarray] | None:
    """Return the ``decide`` of a batch whose simulation i has ``certificates[i]`` (None: no decisions) on
    ``plants[i]``, or None if none has one."""
    parts: list[tuple[Decider, slice | np.ndarray]] = []
    for cert in {id(c): c for c in certificates if c is not None}.values():
        found = np.flatnonzero([c is cert for c in certificates])
        contiguous = found[-1] - found[0] + 1 == len(found)  # a case's rows of a batch: a view, not a copy
        rows = slice(int(found[0]), int(found[-1]) + 1) if contiguous else found
        parts.append((Decider(cert, plants[int(found[0])], duration, tail), rows))
    if not parts:
        return None
    if len(parts) == 1 and isinstance(parts[0][1], slice) and parts[0][1] == slice(0, len(certificates)):
        return parts[0][0]

    def decide(state: tuple, qpos, qvel, act, ctrl, t: float, active: np.ndarray) -> np.ndarray:
        out = np.zeros(len(certificates), dtype=np.int8)
        for d, rows in parts:
            if not active[rows].any():  # this certificate's runs have all ended: nothing to decide
                continue
            out[rows] = d(
                tuple(s[rows] for s in state), qpos[rows], qvel[rows], None if act is None else act[rows], ctrl[rows], t
            )
        return out

    return decide
