"""Throughput of :class:`antcov.VectorEnv` beside the engine's own rate, measured side by
side in one run (a benchmark script, not a test: its numbers depend on the machine).

For 1 and 10 robots and 1, 16 and 64 envs of the arena, each with a constant action,
it prints robot-control-steps per second (one robot's action and observation per 0.2 s
control period) of the vector env on ``THREADS`` threads; of ``antcov sim`` of the same
world and as many trials at ``--threads THREADS`` (its simulated seconds per wall second
converted to control steps; its robots run the Pebbles controller, which keeps them off
the walls); and of the engine's own loop with the vector env's constant action
(``Simulation.run`` of as many simulations on ``THREADS`` Python threads, one call each:
the same work without a step per control period), and the vector env's ratio to each;
then the per-step Python overhead: the wall time of one ``VectorEnv.step`` of one env and
one robot minus the engine's time for one control period. Needs only numpy::

    python examples/bench_vector.py [ANTCOV_BINARY] [THREADS]
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import antcov

WORLD = "arena-2x2.5"
CONTROL_PERIOD = 0.2


ACTION = (0.3, 0.2, 0.0)


def loop_rate(num_envs: int, robots: int, seconds: float, threads: int) -> float:
    world = antcov.World.load(WORLD).with_options(robots=robots)
    sims = []
    for i in range(num_envs):
        sim = antcov.Simulation(antcov.Scenario(world, seed=1, trial=i))
        sim.take_control()
        sim.set_actions(np.tile(np.array(ACTION), (robots, 1)))
        sims.append(sim)
    t = time.perf_counter()
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(lambda s: s.run(until=seconds), sims))
    return num_envs * seconds / CONTROL_PERIOD * robots / (time.perf_counter() - t)


def vector_rate(num_envs: int, robots: int, steps: int, threads: int) -> float:
    env = antcov.VectorEnv(WORLD, num_envs, robots=robots, seed=1, duration=1e6, threads=threads)
    env.reset()
    action = np.tile(np.array(ACTION), (num_envs, robots, 1))
    env.step(action)
    t = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    return steps * num_envs * robots / (time.perf_counter() - t)


def engine_rate(cli: str, trials: int, robots: int, seconds: float, threads: int) -> float:
    out = subprocess.run(
        [cli, "sim", WORLD, "--robots", str(robots), "--trials", str(trials), "--duration", str(seconds),
         "--coverages", "100", "--threads", str(threads), "--json"],
        check=True, capture_output=True, text=True,
    )
    timing = json.loads(out.stdout)["timing"]
    return float(timing["sim_seconds_per_wall_second"]) / CONTROL_PERIOD * robots


def main(cli: str = "antcov", threads: int = 2) -> None:
    print(f"arena, constant action, {threads} threads; robot-control-steps/s (best of 3 interleaved runs)")
    print(f"{'robots':>6} {'envs':>5} {'VectorEnv':>10} {'antcov sim':>10} {'ratio':>5} "
          f"{'engine loop':>11} {'ratio':>5}")
    for robots in (1, 10):
        for num_envs in (1, 16, 64):
            # About 1.5 s of work per measurement at the engine's rate.
            steps = max(20, int(60_000 / (num_envs * robots)))
            seconds = steps * CONTROL_PERIOD
            v, e, loop = [], [], []
            for _ in range(3):
                v.append(vector_rate(num_envs, robots, steps, threads))
                e.append(engine_rate(cli, num_envs, robots, seconds, threads))
                loop.append(loop_rate(num_envs, robots, seconds, threads))
            print(f"{robots:>6} {num_envs:>5} {max(v):>10,.0f} {max(e):>10,.0f} {max(v) / max(e):>5.2f} "
                  f"{max(loop):>11,.0f} {max(v) / max(loop):>5.2f}")
    # Per-step overhead: one env, one robot, one thread.
    steps = 20_000
    per_step = 1e6 / vector_rate(1, 1, steps, 1)
    engine = 1e6 / engine_rate(cli, 1, 1, steps * CONTROL_PERIOD, 1)
    print(f"one env, one robot, 1 thread: VectorEnv.step {per_step:.1f} us, the engine's control "
          f"period {engine:.1f} us: per-step Python overhead {per_step - engine:.1f} us")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "antcov", int(sys.argv[2]) if len(sys.argv) > 2 else 2)
