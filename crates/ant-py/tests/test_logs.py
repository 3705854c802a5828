"""MCAP logs written from Python (a Monte Carlo run, a stepped Simulation, a ParallelEnv
driven by actions, a Python controller) and read back and replayed by the same library
the CLI uses: each log replays identically, in Python and with ``antcov replay``."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

import antcov


def cli_verifies(cli: Path, log: Path) -> str:
    out = subprocess.run([str(cli), "replay", str(log), "--verify"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_a_sim_log_reads_back_and_replays(cli: Path, tmp_path: Path) -> None:
    log = tmp_path / "sim.mcap"
    result = antcov.sim("arena-2x2.5", duration=20.0, trials=2, log=log)
    assert result.trials == 2
    info = antcov.info(log)
    assert (info["world"], info["steps"], info["ended"]) == ("arena-2x2.5", 600, "time_cap")
    assert info["messages"]["/tf"] == 41  # 2 Hz over 20 s, from time 0
    assert antcov.replay(log) == {"kind": "physics", "messages": sum(info["messages"].values()), "steps": 600, "verified": True}
    assert "replay identical" in cli_verifies(cli, log)
    # The CLI's own summary of the same file is the same dict.
    cli_info = json.loads(subprocess.run([str(cli), "info", str(log), "--json"], check=True, capture_output=True, text=True).stdout)
    assert cli_info == info
    with pytest.raises(antcov.LogError, match="the file exists"):
        antcov.sim("arena-2x2.5", duration=1.0, log=log)


def test_a_parallel_env_driven_by_random_actions_replays(cli: Path, tmp_path: Path) -> None:
    log = tmp_path / "env.mcap"
    env = antcov.ParallelEnv("arena-3x4.5", robots=2, seed=3, duration=30.0, log=log)
    rng = np.random.default_rng(7)
    for episode in range(2):
        env.reset()
        for _ in range(40):
            actions = {a: (rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.25), float(rng.random() < 0.1)) for a in env.agents}
            env.step(actions)
    env.close()
    second = tmp_path / "env-1.mcap"
    for path in (log, second):
        info = antcov.info(path)
        # The two take-control commands, then a drive per robot whose action changed.
        assert info["commands"] > 2 * 40, info
        assert info["steps"] == 41 * 6  # the first control period, then 40 steps of 0.2 s
        assert antcov.replay(path)["verified"]
        cli_verifies(cli, path)


def test_a_vector_env_writes_each_envs_episode_as_a_log_that_replays(cli: Path, tmp_path: Path) -> None:
    venv = antcov.VectorEnv("arena-2x2.5", 3, robots=2, seed=5, duration=60.0)
    venv.reset()
    rng = np.random.default_rng(11)
    for _ in range(30):
        venv.step(np.stack([rng.uniform(-np.pi, np.pi, (3, 2)), rng.uniform(0.0, 0.25, (3, 2)), rng.random((3, 2)) < 0.1], -1))
    steps = int(round(venv.times[1] / 0.0333333333333))
    log = tmp_path / "env1.mcap"
    assert Path(venv.write_log(1, log)) == log
    info = antcov.info(log)
    drives = sum(1 for e in venv.events(1) if e["kind"] == "command" and e["command"]["command"] == "drive")
    assert drives >= 30 and info["commands"] >= drives, info
    assert abs(info["steps"] - steps) <= 1, (info["steps"], steps)
    assert antcov.replay(log)["verified"]
    assert "replay identical" in cli_verifies(cli, log)
    # Each env's log is its own episode; an existing file is refused unless forced.
    other = tmp_path / "env2.mcap"
    venv.write_log(2, other)
    assert other.read_bytes() != log.read_bytes()
    with pytest.raises(antcov.LogError, match="the file exists"):
        venv.write_log(1, log)
    venv.write_log(1, log, force=True)
    with pytest.raises(ValueError, match="expected a reset env of 0..3"):
        venv.write_log(3, tmp_path / "none.mcap")


def test_a_python_controller_is_recorded_and_replays(cli: Path, tmp_path: Path) -> None:
    log = tmp_path / "policy.mcap"
    world = antcov.World.load("arena-2x2.5")
    pebbles = antcov.Controller()
    with antcov.Simulation(antcov.Scenario(world, seed=5), log=log) as sim:
        sim.run(until=3.0)
        sim.set_controller(0, pebbles.tick)
        sim.run(until=30.0)
        sim.apply({"command": "set_speed_factor", "factor": 0.5})
        sim.run(until=40.0)
    assert sim.log_path is None and log.is_file()
    kinds = [e["command"]["command"] for e in sim.events() if e["kind"] == "command"]
    assert kinds[0] == "set_controller" and kinds.count("drive") > 20 and "set_speed_factor" in kinds
    assert antcov.replay(log)["steps"] == 1200
    cli_verifies(cli, log)


def _walk(value: Any, key: str, new: float) -> bool:
    if isinstance(value, dict):
        if key in value:
            value[key] = new
            return True
        return any(_walk(v, key, new) for v in value.values())
    if isinstance(value, list):
        return any(_walk(v, key, new) for v in value)
    return False


def test_a_log_whose_scenario_was_edited_fails_replay_naming_the_first_step(tmp_path: Path) -> None:
    log = tmp_path / "run.mcap"
    antcov.sim("arena-2x2.5", duration=20.0, log=log)
    edited = tmp_path / "edited.mcap"
    with log.open("rb") as f, edited.open("wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        scenario = json.loads(meta["antcov.run"]["scenario"])
        assert _walk(scenario, "track_slip", 0.3)
        meta["antcov.run"]["scenario"] = json.dumps(scenario)
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile="", library="test")
        w.add_metadata("antcov.run", meta["antcov.run"])
        schemas = {i: w.register_schema(s.name, s.encoding, s.data) for i, s in summary.schemas.items()}
        channels = {
            i: w.register_channel(c.topic, c.message_encoding, schemas.get(c.schema_id, 0), dict(c.metadata))
            for i, c in summary.channels.items()
        }
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            w.add_message(channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence)
        w.add_metadata("antcov.end", meta["antcov.end"])
        w.finish()
    assert antcov.replay(log)["verified"]
    with pytest.raises(antcov.ReplayMismatch, match=r"^replay differs at step \d+"):
        antcov.replay(edited)
    with pytest.raises(antcov.LogError, match="cannot read"):
        antcov.replay(tmp_path / "missing.mcap")
