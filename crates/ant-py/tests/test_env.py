"""The step API: ParallelEnv, with and without PettingZoo."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import antcov
from conftest import EXAMPLES, require

sys.path.insert(0, str(EXAMPLES))
import pebbles  # noqa: E402


def readings(o: dict) -> dict:
    """An observation as the readings dict a controller's tick takes."""
    return {
        "ir": [float(d) if hit else None for d, hit in zip(o["ir"], o["ir_hit"])],
        "left_trail": int(o["trail"][0]),
        "right_trail": int(o["trail"][1]),
        "bump": float(o["bump_angle"][0]) if o["bump"] else None,
    }


def test_reset_and_step_shapes() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=1, duration=30.0)
    obs, infos = env.reset(seed=4)
    assert env.agents == env.possible_agents == ["robot_0", "robot_1"]
    assert set(obs) == set(infos) == set(env.agents)
    o = obs["robot_0"]
    assert o["ir"].shape == (6,) and o["trail"].shape == (2,) and o["bump"] in (0, 1)
    actions = {a: {"heading": 0.0, "speed": 0.2, "reverse": False} for a in env.agents}
    t0 = env.sim.time
    obs, rewards, term, trunc, infos = env.step(actions)
    assert env.sim.time == pytest.approx(t0 + 0.2)
    assert rewards["robot_0"] == rewards["robot_1"] >= 0.0
    assert term == {"robot_0": False, "robot_1": False} and not any(trunc.values())


def test_rewards_sum_to_the_covered_area_and_the_run_ends() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=2, duration=20.0)
    env.reset()
    total, steps = 0.0, 0
    start = env.sim.covered_area
    while env.agents:
        _, rewards, _, trunc, _ = env.step({"robot_0": (0.3, 0.2, 0.0)})
        total += rewards["robot_0"]
        steps += 1
    assert trunc["robot_0"] is True
    assert steps == 99  # reset takes the first of the 100 periods of 20 s
    assert total == pytest.approx(env.sim.covered_area - start)
    assert total > 0
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"robot_0": (0.0, 0.0, 0.0)})


def test_same_seed_same_episode() -> None:
    def episode(seed: int) -> np.ndarray:
        env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=seed, duration=10.0)
        env.reset()
        k = 0
        while env.agents:
            k += 1
            env.step({a: (math.sin(k), 0.2, 0.0) for a in env.agents})
        return env.state()

    np.testing.assert_array_equal(episode(8), episode(8))
    assert not np.array_equal(episode(8), episode(9))


def test_bad_actions() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=1)
    env.reset()
    with pytest.raises(ValueError, match="robot_9"):
        env.step({"robot_9": (0.0, 0.1, 0.0)})
    with pytest.raises(ValueError, match="heading, speed, reverse"):
        env.step({"robot_0": (0.0, 0.1)})
    with pytest.raises(ValueError, match="coverages"):
        antcov.ParallelEnv("arena-2x2.5", coverages=0)


def test_an_action_moves_the_robot_in_the_step_it_is_given() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=1)
    env.reset()
    start = env.state().copy()
    env.step({"robot_0": (0.0, 0.0, 0.0)})
    np.testing.assert_array_equal(env.state(), start)
    env.step({"robot_0": (0.0, 0.2, 0.0)})
    moved = np.hypot(*(env.state()[0, :2] - start[0, :2]))
    assert moved > 0.02, moved
    env.step({"robot_0": (0.0, 0.0, 0.0)})
    after_go = env.state().copy()
    env.step({"robot_0": (0.0, 0.0, 0.0)})
    assert np.hypot(*(env.state()[0, :2] - after_go[0, :2])) < 1e-3


@pytest.mark.parametrize("robots, seed", [(1, 2), (3, 5)])
def test_python_pebbles_through_the_env_follows_the_built_in_controller(robots: int, seed: int) -> None:
    env = antcov.ParallelEnv("arena-2x2.5", robots=robots, seed=seed, duration=120.0)
    obs, _ = env.reset()
    assert env.sim is not None
    rust = antcov.Simulation(antcov.Scenario(env.world, seed=seed, trial=env.trial))
    rust.step(env.sim.steps)
    params = env.world.spec()["controller"]
    policies = {a: pebbles.Pebbles(params) for a in env.agents}
    steps = 0
    while env.agents:
        actions = {a: policies[a].tick(readings(obs[a])) for a in env.agents}
        # What the built-in controller answered to the same readings, at the same tick.
        for i, a in enumerate(env.agents):
            assert actions[a] == rust.command(i), f"env step {steps}, {a}"
        obs, *_ = env.step(actions)
        rust.step(env.sim.steps - rust.steps)
        steps += 1
        np.testing.assert_array_equal(env.sim.poses, rust.poses, err_msg=f"env step {steps}")
    # To the time cap (599 steps after reset) or the first coverage.
    assert 100 < steps <= 599 and env.sim.time == rust.time
    assert rust.cover_times == env.sim.cover_times
    np.testing.assert_array_equal(env.sim.trail, rust.trail)
    assert env.sim.coverage.sum() > 0
    np.testing.assert_array_equal(env.sim.coverage, rust.coverage)


def test_pebbles_through_the_env_covers_the_arena() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=3, duration=2000.0, coverages=1)
    obs, _ = env.reset()
    c = antcov.Controller(params=env.world.spec()["controller"])
    term = {"robot_0": False}
    while env.agents:
        obs, _, term, _, _ = env.step({"robot_0": c.tick(readings(obs["robot_0"]))})
    assert term["robot_0"] is True
    assert env.sim.completed == 1


def test_pettingzoo_parallel_api() -> None:
    require("gymnasium")
    test = require("pettingzoo.test")
    env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=1, duration=20.0)
    test.parallel_api_test(env, num_cycles=150)
    obs, _ = env.reset(seed=1)
    for agent, o in obs.items():
        assert env.observation_space(agent).contains(o)


def test_reset_forgets_the_last_episodes_actions() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=1)
    env.reset()
    env.step({"robot_0": (0.0, 0.2, 0.0)})
    env.reset()
    start = env.state().copy()
    env.step({})
    np.testing.assert_array_equal(env.state(), start)
