"""World, Scenario and Simulation: loading, round trips, stepping, commands, arrays."""

from __future__ import annotations

import _thread
import json
import pickle
import threading

import numpy as np
import pytest

import antcov
from conftest import rounds_beside


@pytest.fixture()
def scenario() -> antcov.Scenario:
    return antcov.Scenario(antcov.World.load("arena-2x2.5"), seed=3, trial=1)


def test_world_load_with_settings() -> None:
    w = antcov.World.load("arena-2x2.5", set={"robot.track_slip": 0.05, "run.trails": "private"})
    assert w.spec()["robot"]["track_slip"] == 0.05
    assert w.spec()["run"]["trails"] == "private"
    same = antcov.World.load("arena-2x2.5", set=["robot.track_slip=0.05", "run.trails=private"])
    assert same.spec() == w.spec()
    assert "arena-2x2.5" in antcov.bundled_worlds()


def test_world_errors() -> None:
    with pytest.raises(antcov.WorldError):
        antcov.World.load("no-such-world")
    with pytest.raises(antcov.WorldError, match="run.dt"):
        antcov.World.load("arena-2x2.5", set={"run.dt": -1.0})
    with pytest.raises(TypeError, match="set"):
        antcov.World.load("arena-2x2.5", set=3)


def test_scenario_round_trips_through_json_and_toml(scenario) -> None:
    text = scenario.to_json()
    data = json.loads(text)
    assert data["schema"] == 1 and data["seed"] == 3 and data["trial"] == 1
    # Re-serialised by Python (another layout) and read back by the Rust parser.
    back = antcov.Scenario.from_json(json.dumps(data, indent=None, sort_keys=True))
    assert back.hash() == scenario.hash()
    assert json.loads(back.to_json()) == data
    assert antcov.Scenario.from_toml(scenario.to_toml()).hash() == scenario.hash()
    assert pickle.loads(pickle.dumps(scenario)).hash() == scenario.hash()
    assert scenario.trial_seed == scenario.with_trial(1).trial_seed != scenario.with_trial(2).trial_seed


def test_scenario_errors(scenario) -> None:
    data = json.loads(scenario.to_json())
    data["schema"] = 9
    with pytest.raises(antcov.ScenarioError, match="schema"):
        antcov.Scenario.from_json(json.dumps(data))
    data["schema"] = 1
    data["world"]["run"]["dt"] = -0.1
    with pytest.raises(antcov.AntcovError, match="run.dt"):
        antcov.Scenario.from_json(json.dumps(data))
    with pytest.raises(ValueError, match="seed"):
        antcov.Scenario(antcov.World.load("arena-2x2.5"), seed=-1)


def test_same_scenario_same_run(scenario) -> None:
    a, b = antcov.Simulation(scenario), antcov.Simulation(scenario)
    a.step(300)
    b.run(until=10.0)
    assert a.steps == b.steps == round(10.0 / a.dt)
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.trail, b.trail)


def test_run_stops_for_its_reason(scenario) -> None:
    s = antcov.Simulation(scenario)
    assert s.run(until=5.0) == "time_cap"
    assert s.time == pytest.approx(5.0)
    assert s.run(until=10_000.0, coverages=1) == "coverages"
    assert s.completed == 1 and len(s.cover_times) == 1
    assert s.run(until=10_000.0, covered=0.3) == "covered"
    assert s.covered_fraction >= 0.3
    events = s.events()
    assert events[0]["kind"] == "coverage_completed" and events[0]["index"] == 1
    assert events[0]["cover_time"] == s.cover_times[0]
    for reason in ("coverages", "covered", "time_cap", "stalled"):
        assert reason in antcov.Simulation.stop_reasons()


def test_arrays(scenario) -> None:
    s = antcov.Simulation(scenario)
    s.run(until=20.0)
    trail, coverage, covered, coverable = s.trail, s.coverage, s.covered, s.coverable
    assert trail.ndim == 2 and trail.dtype == np.float32 and 0 < trail.max() <= 1
    assert coverage.dtype == np.uint32 and coverage.shape == covered.shape == coverable.shape
    assert covered.sum() / coverable.sum() == pytest.approx(s.covered_fraction)
    trail[:] = 0
    assert s.trail.max() > 0, "arrays are copies"
    poses = s.poses
    assert poses.shape == (1, 3) and poses.dtype == np.float64
    assert s.robot_ids == [0]
    r = s.readings(0)
    assert r is not None and len(r["ir"]) == 6 and 0 <= r["left_trail"] <= 4
    c = s.command(0)
    assert c is not None and set(c) == {"heading", "speed", "reverse"}
    with pytest.raises(antcov.SimError, match="no robot 7"):
        s.readings(7)


def test_commands_are_applied_and_recorded(scenario) -> None:
    s = antcov.Simulation(scenario)
    assert s.apply({"command": "set_speed_factor", "factor": 0.5}) == {"done": True}
    out = s.apply({"command": "add_robot"})
    assert out["robot_added"] == 1 and s.robot_ids == [0, 1]
    s.step(30)
    s.apply({"command": "fill_trails", "darkness": 1.0})
    assert s.trail.min() == pytest.approx(1.0, abs=0.01)
    kinds = [e["kind"] for e in s.events()]
    assert kinds[:3] == ["command", "command", "robot_added"]
    assert s.events()[0]["command"] == {"command": "set_speed_factor", "factor": 0.5}
    assert len(s.events(start=2)) == len(s.events()) - 2


def test_refused_commands_change_nothing(scenario) -> None:
    s = antcov.Simulation(scenario)
    with pytest.raises(antcov.CommandError):
        s.apply({"command": "set_speed_factor", "factor": 99.0})
    with pytest.raises(antcov.CommandError, match="robot = 5"):
        s.apply({"command": "remove_robot", "robot": 5})
    with pytest.raises(antcov.CommandError):
        s.apply({"command": "fly"})
    with pytest.raises(TypeError):
        s.apply({"command": object()})
    assert s.events() == []


def test_bad_step_arguments(scenario) -> None:
    s = antcov.Simulation(scenario)
    with pytest.raises(ValueError, match="n"):
        s.step(-1)
    with pytest.raises(ValueError, match="covered"):
        s.run(covered=1.5)
    with pytest.raises(ValueError, match="until"):
        s.run(until=float("nan"))


def test_ctrl_c_interrupts_a_long_run(scenario, python_sigint) -> None:
    s = antcov.Simulation(scenario)
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        s.run(until=1e6)
    timer.join()
    t = s.time
    assert 0 < t < 1e6
    s.step(1)
    assert s.time > t, "the simulation is usable after the interrupt"


def test_ctrl_c_interrupts_a_long_monte_carlo(python_sigint) -> None:
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        antcov.sim("arena-2x2.5", trials=2, duration=1e6, threads=1)
    timer.join()


def test_the_gil_is_released_while_stepping(scenario) -> None:
    s = antcov.Simulation(scenario)
    assert rounds_beside(lambda: s.step(20_000)) > 1000


def test_python_controller_errors_are_raised(scenario) -> None:
    s = antcov.Simulation(scenario)

    def broken(readings: dict) -> dict:
        raise RuntimeError("policy failed")

    s.set_controller(0, broken)
    with pytest.raises(RuntimeError, match="policy failed"):
        s.run(until=100.0)
    assert s.time < 100.0
