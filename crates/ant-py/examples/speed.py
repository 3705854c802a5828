"""Speed of the bindings, measured (not a test): Python overhead on a grid Monte Carlo
against the CLI, and the step API's robot-control-steps per second.

    python examples/speed.py [path/to/antcov]
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

import antcov


def grid_overhead(cli: str, trials: int = 1000, repeats: int = 3) -> None:
    args = dict(rule="node-counting", size=(15, 15), coverages=120, trials=trials, seed=2)
    flags = ["grid", "--rule", "node-counting", "--size", "15x15", "--coverages", "120",
             "--trials", str(trials), "--seed", "2", "--json"]
    py, cli_inner, cli_outer = [], [], []
    for _ in range(repeats):
        t = time.perf_counter()
        antcov.grid(**args)
        py.append(time.perf_counter() - t)
        t = time.perf_counter()
        out = subprocess.run([cli, *flags], check=True, capture_output=True, text=True).stdout
        cli_outer.append(time.perf_counter() - t)
        cli_inner.append(json.loads(out)["timing"]["wall_seconds"])
    best = min(py)
    print(f"grid {trials} trials x 120 coverages, node counting 15x15: python {best:.3f} s, "
          f"cli process {min(cli_outer):.3f} s, cli monte carlo {min(cli_inner):.3f} s "
          f"(best of {repeats}); python vs cli process: {100 * (best / min(cli_outer) - 1):+.1f} %, "
          f"vs the cli's own monte carlo time: {100 * (best / min(cli_inner) - 1):+.1f} %")


def step_api(robots: int, seconds: float = 200.0) -> None:
    env = antcov.ParallelEnv("arena-2x2.5", robots=robots, seed=1, duration=seconds)
    env.reset()
    action = (0.3, 0.2, 0.0)
    steps = 0
    t = time.perf_counter()
    while env.agents:
        env.step({a: action for a in env.agents})
        steps += 1
    wall = time.perf_counter() - t
    sim = env.sim
    assert sim is not None
    raw = antcov.Simulation(antcov.Scenario(env.world, seed=1))
    raw.take_control()
    raw.set_actions(np.tile(np.array(action), (robots, 1)))
    t = time.perf_counter()
    for _ in range(steps):
        raw.control_step()
    raw_wall = time.perf_counter() - t
    print(f"step API, arena, {robots} robot(s), trivial policy: {steps} env steps in {wall:.3f} s = "
          f"{steps * robots / wall:,.0f} robot-control-steps/s; the bare control_step loop: "
          f"{steps * robots / raw_wall:,.0f}/s ({sim.steps_per_tick} physics steps per control step)")


if __name__ == "__main__":
    grid_overhead(sys.argv[1] if len(sys.argv) > 1 else "antcov")
    for n in (1, 4):
        step_api(n)
