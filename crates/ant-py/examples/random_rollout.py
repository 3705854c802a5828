"""A random policy over a :class:`antcov.VectorEnv`: the loop a learner's rollout runs.

Steps ``NUM_ENVS`` arenas of one robot with uniformly random actions (drawn with numpy
from the action ranges, so gymnasium is not needed) for a number of steps, and prints
the throughput and the mean return of the episodes that ended. Needs only numpy::

    python examples/random_rollout.py [NUM_ENVS] [STEPS]
"""

from __future__ import annotations

import sys
import time

import numpy as np

import antcov


def main(num_envs: int = 16, steps: int = 500) -> None:
    env = antcov.VectorEnv("arena-2x2.5", num_envs, seed=1, duration=60.0)
    max_speed = float(env.world.spec()["controller"]["max_speed"])
    low = np.array([-np.pi, 0.0, 0.0])
    high = np.array([np.pi, max_speed, 1.0])
    rng = np.random.default_rng(0)
    obs, _ = env.reset()
    returns = np.zeros(num_envs)
    ended: list[float] = []
    done = np.zeros(num_envs, dtype=bool)
    t = time.perf_counter()
    for _ in range(steps):
        actions = rng.uniform(low, high, size=(num_envs, env.robots, 3))
        # Reverse only now and then: backing off half the time covers little.
        actions[..., 2] = actions[..., 2] > 0.95
        obs, rewards, term, trunc, _ = env.step(actions)
        # Next-step autoreset: the step after an episode ended is its reset (reward 0).
        returns = np.where(done, 0.0, returns + rewards[:, 0])
        done = term[:, 0] | trunc[:, 0]
        ended += returns[done].tolist()
    wall = time.perf_counter() - t
    rate = steps * num_envs * env.robots / wall
    print(f"{num_envs} envs x {env.robots} robot(s), {steps} steps in {wall:.2f} s: "
          f"{steps / wall:,.0f} vector steps/s, {rate:,.0f} robot-control-steps/s "
          f"({env.threads} threads)")
    if ended:
        print(f"{len(ended)} episodes ended, mean return {np.mean(ended):.3f} m^2 newly covered")
    assert np.isfinite(obs).all()


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
