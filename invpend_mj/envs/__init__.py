"""The documents' plants as Gymnasium environments (extra ``[gym]``), registered on import.

``import invpend_mj.envs`` registers (docs/envs.md):

* ``invpend_mj/CartpoleKatupitiya-v0``: doc 002's cart-pendulum (``cartpole_katupitiya``);
* ``invpend_mj/CartpoleHamidi1973-v0``: doc 001's rig (``cartpole_hamidi1973``);
* ``invpend_mj/VectoredNozzleAircraft-v0``: doc 000's aircraft on its rate-limited nozzle;
* ``invpend_mj/CartPole-v0``: any MJCF the package accepts, ``gym.make(..., model=PATH)`` (chains included).

Each has its vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``, invpend_mj.envs.vector).
``import invpend_mj`` does not import Gymnasium; this package does.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

MAX_EPISODE_STEPS = 1000
"""Steps before an episode is truncated (Gymnasium's TimeLimit)."""
BUNDLED = {
    "CartpoleKatupitiya": "cartpole_katupitiya",
    "CartpoleHamidi1973": "cartpole_hamidi1973",
    "VectoredNozzleAircraft": "vectored_nozzle_aircraft",
}
"""Environment name -> the bundled model it runs."""
IDS = tuple(f"invpend_mj/{name}-v0" for name in (*BUNDLED, "CartPole"))


def register_envs() -> None:
    """Register every id (again harmlessly: an id already registered is left as it is); a fixed id's plant is its
    ``bundled=`` keyword, so that a ``model=`` given to it is refused, not swapped in."""
    kinds = [(f"invpend_mj/{name}-v0", {"bundled": model}) for name, model in BUNDLED.items()]
    for env_id, kwargs in [*kinds, ("invpend_mj/CartPole-v0", {})]:
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="invpend_mj.envs.env:PlantEnv",
            vector_entry_point="invpend_mj.envs.vector:PlantVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=kwargs,
        )


register_envs()
