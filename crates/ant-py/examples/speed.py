"""Speed of the bindings, measured (not a test): Python overhead on a grid Monte Carlo
against the CLI, and the step API's robot-control-steps per second.

    python examples/speed.py [path/to/antcov] [repeats]

The grid runs alternate (CLI process, ``antcov.grid`` in this process, a fresh
``python -c`` process that imports antcov and calls it) so that load from other work on
the machine falls on all three alike; each is given as median and minimum wall time and
median CPU time (user + system) over the repetitions, and the median (with the middle
half) of its wall-time ratio to the CLI run just before it.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from typing import Any

import numpy as np

import antcov

GRID: dict[str, Any] = dict(rule="node-counting", size=(15, 15), coverages=120, trials=1000, seed=2)
FLAGS = ["grid", "--rule", "node-counting", "--size", "15x15", "--coverages", "120",
         "--trials", "1000", "--seed", "2", "--json"]


def child_run(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one child process."""
    before = os.times()
    t = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return wall, cpu


def in_process(threads: int) -> tuple[float, float]:
    """Wall and CPU seconds of one ``antcov.grid`` call here."""
    c, t = time.process_time(), time.perf_counter()
    antcov.grid(**GRID, threads=threads)
    return time.perf_counter() - t, time.process_time() - c


def line(name: str, runs: list[tuple[float, float]], cli: list[tuple[float, float]] | None) -> str:
    wall = [w for w, _ in runs]
    vs = ""
    if cli is not None:
        # Ratios of the runs made one after the other, so that a change of load between
        # repetitions falls on both sides of each ratio.
        ratios = sorted(w / c for (w, _), (c, _) in zip(runs, cli))
        q = len(ratios) // 4
        vs = (f"; paired wall ratio to the CLI: median {100 * (statistics.median(ratios) - 1):+.1f} %"
              f" (middle half {100 * (ratios[q] - 1):+.1f} to {100 * (ratios[-1 - q] - 1):+.1f} %)")
    return (f"  {name:<26} median {statistics.median(wall):.3f} s, min {min(wall):.3f} s, "
            f"cpu {statistics.median(c for _, c in runs):.3f} s{vs}")


def grid_overhead(cli: str, repeats: int, threads: int) -> None:
    script = f"import antcov; antcov.grid(**{GRID!r}, threads={threads})"
    flags = [*FLAGS, "--threads", str(threads)]
    runs: dict[str, list[tuple[float, float]]] = {"cli": [], "here": [], "python": []}
    in_process(threads)  # warm: the wheel's pages and numpy loaded
    for _ in range(repeats):
        runs["cli"].append(child_run([cli, *flags]))
        runs["here"].append(in_process(threads))
        runs["python"].append(child_run([sys.executable, "-c", script]))
    on = "one thread per core" if threads == 0 else f"{threads} thread(s)"
    print(f"grid, node counting 15x15, 1000 trials x 120 coverages, {on}, {repeats} runs each:")
    print(line("antcov grid (process)", runs["cli"], None))
    print(line("antcov.grid (call)", runs["here"], runs["cli"]))
    print(line("python -c import + call", runs["python"], runs["cli"]))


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
    cli = sys.argv[1] if len(sys.argv) > 1 else "antcov"
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 7
    for threads in (0, 1):
        grid_overhead(cli, repeats, threads)
    for n in (1, 4):
        for _ in range(3):
            step_api(n)
