"""The Pebbles controller on its own, and its Python port in examples/."""

from __future__ import annotations

import random
import sys

import numpy as np
import pytest

import antcov
from conftest import EXAMPLES

sys.path.insert(0, str(EXAMPLES))
import pebbles  # noqa: E402


def test_controller_turns_away_from_a_wall() -> None:
    c = antcov.Controller()
    cmd = c.tick({"ir": [None, None, None, 0.1, None, None], "left_trail": 0, "right_trail": 1, "bump": None})
    assert cmd["heading"] < 0 and cmd["speed"] > 0 and cmd["reverse"] is False
    back = c.tick({"bump": 0.0})
    assert back["reverse"] is True
    c.reset()
    assert c.params()["max_speed"] > 0


def test_controller_argument_errors() -> None:
    with pytest.raises(ValueError, match="ir"):
        antcov.Controller().tick({"ir": [0.1, 0.2]})
    with pytest.raises(ValueError, match="left_trail"):
        antcov.Controller().tick({"left_trail": 9})
    with pytest.raises(ValueError, match="max_speed"):
        antcov.Controller(params={"max_speed": -1.0})
    with pytest.raises(ValueError, match="params"):
        antcov.Controller(params={"no_such_key": 1})
    with pytest.raises(ValueError, match="controller"):
        antcov.Controller(kind="clever")
    with pytest.raises(TypeError):
        antcov.Controller().tick([1, 2, 3])


def test_python_port_gives_identical_commands() -> None:
    params = antcov.World.load("arena-2x2.5").spec()["controller"]
    rust, python = antcov.Controller(params=params), pebbles.Pebbles(params)
    rng = random.Random(4)
    for _ in range(5000):
        readings = {
            "ir": [rng.choice([None, rng.uniform(0.0, 0.4)]) for _ in range(6)],
            "left_trail": rng.randint(0, 4),
            "right_trail": rng.randint(0, 4),
            "bump": rng.uniform(-3.2, 3.2) if rng.random() < 0.03 else None,
        }
        assert python.tick(readings) == rust.tick(readings)


@pytest.mark.parametrize("world, robots", [("arena-2x2.5", 1), ("arena-2x2.5", 3)])
def test_python_port_follows_the_rust_trajectory(world: str, robots: int) -> None:
    w = antcov.World.load(world).with_options(robots=robots)
    scenario = antcov.Scenario(w, seed=2)
    rust = antcov.Simulation(scenario)
    rust.run(until=120.0)
    python = antcov.Simulation(scenario)
    for robot in python.robot_ids:
        python.set_controller(robot, pebbles.Pebbles(w.spec()["controller"]).tick)
    python.run(until=120.0)
    np.testing.assert_array_equal(rust.poses, python.poses)
    np.testing.assert_array_equal(rust.trail, python.trail)
    assert rust.cover_times == python.cover_times
    # The Python run also records its controllers: the switch to them and each new answer.
    outside = [e for e in python.events() if e["kind"] == "command"]
    assert {e["command"]["command"] for e in outside} == {"set_controller", "drive"}
    assert rust.events() == [e for e in python.events() if e["kind"] != "command"]
