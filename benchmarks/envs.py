"""The vector env (invpend_mj.envs.vector) against a bare mj_step loop, physics steps per second, same run.

The vector env: 256 copies (gym.make_vec, vectorization_mode="vector_entry_point", MuJoCo's threads: the CPUs here)
stepped closed loop by the model's reference policy (doc 002's pole placement, doc 000's PD), the policy's numpy
included in the time: copies x frame_skip physics steps per env step. The baseline: one Python loop of mujoco.mj_step
on the same model (benchmarks/_timing.bare_steps). Prints each (median of 5 alternating trials after a warm-up)
and their ratio (issue 33: >= 0.7).
Run: python benchmarks/envs.py (200 env steps of 10 ms, 5 trials; --quick: 20 env steps, one trial)
"""

import os
import statistics
import time

import gymnasium as gym
from _timing import arguments, bare_steps

import invpend_mj.envs  # noqa: F401  (registers the ids)

COPIES = 256
CASES = [("invpend_mj/CartpoleKatupitiya-v0", "pole-placement", 0.0), ("invpend_mj/VectoredNozzleAircraft-v0",
                                                                      "pd-aircraft", 50932.0)]


def parser():
    return arguments(__doc__)


def vector_rate(env, policy, steps: int) -> float:
    """Return the physics steps per second of ``steps`` closed-loop steps of the vector env ``env``."""
    obs, _ = env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(steps):
        obs, *_ = env.step(policy(obs))
    return env.unwrapped.num_envs * env.unwrapped.frame_skip * steps / (time.perf_counter() - t)


def main(steps: int, trials: int) -> None:
    for env_id, law, reference in CASES:
        env = gym.make_vec(env_id, num_envs=COPIES, vectorization_mode="vector_entry_point")
        policy = env.unwrapped.reference_policy(law, reference=reference)
        model = env.unwrapped.plant.model
        n_bare = COPIES * steps
        vector_rate(env, policy, max(1, steps // 10))  # warm-up: thread pool, pages
        bare_steps(model, n_bare // 10)
        vec, bare = [], []
        for _ in range(trials):
            vec.append(vector_rate(env, policy, steps))
            bare.append(n_bare / bare_steps(model, n_bare))
        v, b = statistics.median(vec), statistics.median(bare)
        obs, _ = env.reset(seed=0)
        fell = 0
        for _ in range(steps):
            obs, _, terminated, _, _ = env.step(policy(obs))
            fell += int(terminated.sum())
        print(f"{env_id}: vector env {COPIES} copies {v:.3g} physics steps/s (policy included), bare mj_step loop "
              f"{b:.3g} steps/s, ratio {v / b:.2f} (need >= 0.7); {os.cpu_count()} threads, median of {trials}, "
              f"{steps} env steps; episodes that fell: {fell} of {COPIES}")
        env.close()


if __name__ == "__main__":
    quick = parser().parse_args().quick
    main(20 if quick else 200, 1 if quick else 5)
