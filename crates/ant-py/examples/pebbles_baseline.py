"""The Pebbles controller as a baseline policy over a :class:`antcov.VectorEnv`.

Each robot of each env gets its own :class:`antcov.Controller` (the engine's Pebbles,
readings in, command out); the observations of the vector env become its readings (a
ranger that sees nothing, ``ir_hit = 0``, reads None). A learned policy is compared with
this: the episodes end at the first coverage (terminated) or at ``DURATION`` seconds
(truncated), and the script prints how many covered the arena, their mean cover time,
and the mean return beside a random policy's. Needs only numpy::

    python examples/pebbles_baseline.py [NUM_ENVS] [DURATION]
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

import antcov


def readings(row: np.ndarray) -> Any:
    """One robot's observation row (``VectorEnv.observation_fields``) as readings."""
    return {
        "ir": [float(row[j]) if row[6 + j] else None for j in range(6)],
        "left_trail": int(row[12]),
        "right_trail": int(row[13]),
        "bump": float(row[15]) if row[14] else None,
    }


def rollout(num_envs: int, duration: float, policy: str) -> tuple[list[float], list[float], float]:
    env = antcov.VectorEnv("arena-2x2.5", num_envs, seed=7, duration=duration, autoreset="disabled")
    params = env.world.spec()["controller"]
    controllers = [[antcov.Controller(params=params) for _ in range(env.robots)] for _ in range(num_envs)]
    rng = np.random.default_rng(1)
    obs, _ = env.reset()
    returns = np.zeros(num_envs)
    active = np.ones(num_envs, dtype=bool)
    cover_times: list[float] = []
    t = time.perf_counter()
    while active.any():
        actions = np.zeros((num_envs, env.robots, 3))
        for i in np.flatnonzero(active):
            for j in range(env.robots):
                if policy == "pebbles":
                    c = controllers[i][j].tick(readings(obs[i, j]))
                    actions[i, j] = (c["heading"], c["speed"], float(c["reverse"]))
                else:
                    actions[i, j] = (rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.25), 0.0)
        # Ended envs stand by until the batch is done (autoreset disabled): step only
        # while one is active, and mask their rewards out.
        obs, rewards, term, trunc, _ = env.step(actions) if active.all() else _step_active(env, actions, active)
        returns += np.where(active, rewards[:, 0], 0.0)
        times = env.times
        for i in np.flatnonzero(active & term[:, 0]):
            cover_times.append(times[i])
        active &= ~(term[:, 0] | trunc[:, 0])
    return cover_times, returns.tolist(), time.perf_counter() - t


def _step_active(
    env: antcov.VectorEnv, actions: np.ndarray, active: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
    """A step of the active envs: the ended ones are reset first (their results are
    masked out by the caller)."""
    env.reset(options={"reset_mask": ~active})
    return env.step(actions)


def main(num_envs: int = 8, duration: float = 600.0) -> None:
    for policy in ("pebbles", "random"):
        covered, returns, wall = rollout(num_envs, duration, policy)
        mean = f"{np.mean(covered):.0f} s" if covered else "-"
        print(f"{policy:8s}: {len(covered)}/{num_envs} envs covered the arena within {duration:.0f} s "
              f"(mean cover time {mean}), mean return {np.mean(returns):.2f} m^2, {wall:.1f} s wall")


if __name__ == "__main__":
    args = sys.argv[1:3]
    main(int(args[0]) if args else 8, float(args[1]) if len(args) > 1 else 600.0)
