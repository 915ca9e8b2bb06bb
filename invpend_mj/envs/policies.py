"""The package's analytic laws as policies on an environment's observations (``env.unwrapped.reference_policy``).

A law is designed as ``invpend run`` designs it (``scenario.design_law``: on its document's analytic model, a user's
MJCF on its extracted parameters) and evaluated as a run evaluates it: the force by ``steps.law_force`` (one
expression summed in one order) and the control by the plant's allocation (``Plant.allocation`` for one
observation, ``Plant.ctrl`` for a vector env's rows), so a policy's actions are the controls ``invpend run`` writes,
bit for bit, and a vector env's rows equal single envs'. The action is then clipped to the actuator's ctrlrange
(the action space), which MuJoCo's own clamp would give it anyway.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from invpend_mj.controllers import StateFeedback
from invpend_mj.design import laws
from invpend_mj.errors import InputError
from invpend_mj.model.plant import Plant
from invpend_mj.sim.steps import law_force, law_gains


class ReferencePolicy:
    """obs -> action for a law u = -K x + k_r r (no integral action: a policy keeps no state between calls).

    ``obs`` is one observation (n,) or a vector env's (num_envs, n); the action is (1,) or (num_envs, 1).
    Observations of measured channels fill the states they measure; the law must read no other state.
    """

    def __init__(self, plant: Plant, law: StateFeedback, observed: tuple[str, ...], reference: float):
        if law.integral_of is not None or law.k_i != 0:
            raise InputError(
                f"reference policy {law.name}: its integral action keeps a state between steps; a policy here is "
                f"obs -> action (use pole-placement, lqr, three-state or pd-aircraft)"
            )
        names = plant.state_names
        gains = law_gains(law, names)
        blind = [s for s, k in zip(names, gains) if k != 0 and s not in observed]
        if blind:
            raise InputError(
                f"reference policy {law.name}: it feeds back {', '.join(blind)}, which the env does not observe "
                f"(observations: {', '.join(observed)}); measure every state it reads"
            )
        self.law, self.plant, self.reference, self.observed = law, plant, float(reference), observed
        self.force = law_force(gains, float(law.k_r), float(law.k_i))
        self.columns = tuple(observed.index(s) if s in observed else None for s in names)
        self.one = plant.allocation()
        lo, hi = plant.model.actuator_ctrlrange[plant.actuator]
        limited = bool(plant.model.actuator_ctrllimited[plant.actuator])
        self.lo, self.hi = (float(lo), float(hi)) if limited else (-np.inf, np.inf)

    def __call__(self, obs) -> np.ndarray:
        obs = self.checked(obs)
        if obs.ndim == 1:
            row = obs.tolist()
            state = tuple(0.0 if i is None else row[i] for i in self.columns)
            c = self.one(self.force(state, self.reference, 0.0))
            return np.array([min(max(c, self.lo), self.hi)])
        zero = np.zeros(len(obs))
        states = tuple(zero if i is None else obs[:, i] for i in self.columns)
        c = self.plant.ctrl(self.force(states, self.reference, 0.0))
        return np.minimum(np.maximum(c, self.lo), self.hi)[:, None]

    def checked(self, obs) -> np.ndarray:
        """Return ``obs`` as float64, or refuse one not of shape (n,) or (num_envs, n) (n: the env's observations)
        or with an entry that is not a finite number."""
        n = len(self.observed)
        try:
            a = np.asarray(obs, dtype=np.float64)
        except (TypeError, ValueError):
            a = np.full(0, np.nan)
        if not (a.ndim in (1, 2) and a.shape[-1] == n and np.isfinite(a).all()) or a.size == 0:
            raise InputError(
                f"reference policy {self.law.name}: observation of shape {a.shape}: expected finite numbers of shape "
                f"({n},) or (num_envs, {n}), the env's {', '.join(self.observed)}"
            )
        return a


def reference_policy(
    plant: Plant, model: str, observed: tuple[str, ...], name: str, reference: float, options: Mapping[str, object]
) -> ReferencePolicy:
    """Design ``name`` for ``model`` with its design ``options``; return it as a policy (:class:`ReferencePolicy`)."""
    law = laws.design_law(model, name, dict(options))
    return ReferencePolicy(plant, law, observed, reference)
