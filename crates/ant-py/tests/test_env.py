"""The step API: ParallelEnv, with and without PettingZoo."""

from __future__ import annotations

import math

import numpy as np
import pytest

import antcov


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
    def episode() -> np.ndarray:
        env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=8, duration=10.0)
        env.reset()
        k = 0
        while env.agents:
            k += 1
            env.step({a: (math.sin(k), 0.2, 0.0) for a in env.agents})
        return env.state()

    np.testing.assert_array_equal(episode(), episode())


def test_bad_actions() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=1)
    env.reset()
    with pytest.raises(ValueError, match="robot_9"):
        env.step({"robot_9": (0.0, 0.1, 0.0)})
    with pytest.raises(ValueError, match="heading, speed, reverse"):
        env.step({"robot_0": (0.0, 0.1)})
    with pytest.raises(ValueError, match="coverages"):
        antcov.ParallelEnv("arena-2x2.5", coverages=0)


def test_pebbles_through_the_env_covers_the_arena() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=3, duration=2000.0, coverages=1)
    obs, _ = env.reset()
    c = antcov.Controller(params=env.world.spec()["controller"])
    term = {"robot_0": False}
    while env.agents:
        o = obs["robot_0"]
        cmd = c.tick({
            "ir": [None if math.isinf(d) else float(d) for d in o["ir"]],
            "left_trail": int(o["trail"][0]),
            "right_trail": int(o["trail"][1]),
            "bump": float(o["bump_angle"][0]) if o["bump"] else None,
        })
        obs, _, term, _, _ = env.step({"robot_0": cmd})
    assert term["robot_0"] is True
    assert env.sim.completed == 1


def test_pettingzoo_parallel_api() -> None:
    pytest.importorskip("gymnasium")
    test = pytest.importorskip("pettingzoo.test")
    env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=1, duration=20.0)
    test.parallel_api_test(env, num_cycles=150)
    obs, _ = env.reset(seed=1)
    for agent, o in obs.items():
        assert env.observation_space(agent).contains(o)
