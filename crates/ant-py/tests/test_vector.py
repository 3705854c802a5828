"""The vector env, and the conventions of learning code in both environments: equality of
env i with a ParallelEnv of its seed, independence of num_envs and threads, the autoreset
modes, seeded streams, action checks, finite observations, rewards, rendering."""

from __future__ import annotations

import math

import numpy as np
import pytest

import antcov
from conftest import require, rounds_beside


def actions_at(k: int, num_envs: int, robots: int) -> np.ndarray:
    """Deterministic actions, some out of range (clipped by default)."""
    e = np.arange(num_envs)[:, None]
    r = np.arange(robots)[None, :]
    x = (k * 7 + e * 13 + r * 29).astype(np.float64)
    a = np.stack([2 * np.pi * np.sin(x), 0.3 * (0.5 + 0.5 * np.cos(1.3 * x)), ((k + e + 0 * r) % 11 == 0) * 1.0], -1)
    return a


def as_row(o: dict) -> np.ndarray:
    """A ParallelEnv observation as the vector env's row of observation_fields."""
    return np.concatenate(
        [o["ir"], o["ir_hit"], o["trail"], [o["bump"]], o["bump_angle"]]
    ).astype(np.float32)


@pytest.mark.parametrize("autoreset", ["next_step", "same_step"])
def test_env_i_is_the_parallel_env_of_its_seed(autoreset: str) -> None:
    n, robots, master = 3, 2, 11
    venv = antcov.VectorEnv("arena-2x2.5", n, robots=robots, seed=master, duration=3.0,
                            autoreset=autoreset, threads=2)
    obs, _ = venv.reset()
    assert obs.dtype == np.float32 and obs.shape == (n, robots, len(venv.observation_fields))
    envs = [antcov.ParallelEnv("arena-2x2.5", robots=robots, seed=antcov.VectorEnv.env_seed(master, i),
                               duration=3.0) for i in range(n)]
    assert venv.seeds == [antcov.VectorEnv.env_seed(master, i) for i in range(n)]
    pobs = [e.reset()[0] for e in envs]
    for i in range(n):
        for j, a in enumerate(envs[i].possible_agents):
            np.testing.assert_array_equal(obs[i, j], as_row(pobs[i][a]))
    ended = [False] * n
    episodes = 0
    for k in range(40):
        act = actions_at(k, n, robots)
        obs, rew, term, trunc, infos = venv.step(act)
        for i, env in enumerate(envs):
            if ended[i] and autoreset == "next_step":
                po, _ = env.reset()
                ended[i] = False
                assert rew[i, 0] == 0.0 and not term[i].any() and not trunc[i].any()
                episodes += 1
            else:
                po, pr, pt, ptr, _ = env.step({a: tuple(act[i, j]) for j, a in enumerate(env.possible_agents)})
                assert rew[i].tolist() == [pr[a] for a in env.possible_agents]
                assert term[i].tolist() == [pt[a] for a in env.possible_agents]
                assert trunc[i].tolist() == [ptr[a] for a in env.possible_agents]
                done = any(pt.values()) or any(ptr.values())
                if done and autoreset == "same_step":
                    assert infos["_final_obs"][i]
                    for j, a in enumerate(env.possible_agents):
                        np.testing.assert_array_equal(infos["final_obs"][i, j], as_row(po[a]))
                    po, _ = env.reset()
                    episodes += 1
                else:
                    ended[i] = done
            for j, a in enumerate(env.possible_agents):
                np.testing.assert_array_equal(obs[i, j], as_row(po[a]), err_msg=f"step {k}, env {i}")
            np.testing.assert_array_equal(venv.poses()[i], env.state(), err_msg=f"step {k}, env {i}")
    assert episodes == 2 * n


def test_results_do_not_depend_on_num_envs_or_threads() -> None:
    def run(n: int, threads: int) -> list[np.ndarray]:
        venv = antcov.VectorEnv("arena-2x2.5", n, seed=3, duration=2.0, threads=threads)
        assert venv.threads == threads
        out = [venv.reset()[0][:2]]
        for k in range(25):
            o, r, *_ = venv.step(actions_at(k, n, 1))
            out += [o[:2], r[:2]]
        return out

    first = run(2, 1)
    for n, t in [(2, 2), (5, 2), (8, 1)]:
        for a, b in zip(first, run(n, t)):
            np.testing.assert_array_equal(a, b)


def test_disabled_autoreset_resets_by_mask() -> None:
    venv = antcov.VectorEnv("arena-2x2.5", 2, seed=1, duration=1.0, autoreset="disabled")
    obs, _ = venv.reset()
    for k in range(4):
        _, _, _, trunc, _ = venv.step(actions_at(k, 2, 1))
    assert trunc.all()
    with pytest.raises(RuntimeError, match="env 0.*reset"):
        venv.step(actions_at(4, 2, 1))
    venv.reset(options={"reset_mask": np.array([True, False])})
    assert venv.episodes == [2, 1]
    with pytest.raises(RuntimeError, match="env 1"):
        venv.step(actions_at(4, 2, 1))
    venv.reset(options={"reset_mask": np.array([False, True])})
    venv.step(actions_at(4, 2, 1))
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([True])})


def test_unseeded_resets_draw_the_next_episodes_of_the_seeded_stream() -> None:
    def episode(env: antcov.ParallelEnv, seed: int | None) -> np.ndarray:
        env.reset(seed=seed)
        for _ in range(10):
            env.step({a: (0.3, 0.2, 0.0) for a in env.agents})
        return env.state().copy()

    env = antcov.ParallelEnv("arena-2x2.5", seed=0)
    a, b, c = episode(env, 5), episode(env, None), episode(env, None)
    assert not np.array_equal(a, b) and not np.array_equal(b, c)
    assert env.sim is not None and env.sim.scenario.trial == 2
    again = antcov.ParallelEnv("arena-2x2.5", seed=0)
    np.testing.assert_array_equal(episode(again, 5), a)
    np.testing.assert_array_equal(episode(again, None), b)
    np.testing.assert_array_equal(episode(again, None), c)
    # The vector env: reset(seed=s) seeds env i with env_seed(s, i); a list, one each.
    venv = antcov.VectorEnv("arena-2x2.5", 2, seed=0)
    venv.reset(seed=5)
    assert venv.seeds == [antcov.VectorEnv.env_seed(5, 0), antcov.VectorEnv.env_seed(5, 1)]
    venv.reset(seed=[7, 8])
    assert venv.seeds == [7, 8] and venv.episodes == [1, 1]
    venv.reset()
    assert venv.episodes == [2, 2]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", [0, 1, 2])
def test_non_finite_actions_are_refused_naming_agent_and_field(bad: float, field: int) -> None:
    env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=1)
    env.reset()
    assert env.sim is not None
    steps, events = env.sim.steps, len(env.sim.events())
    action = [0.0, 0.1, 0.0]
    action[field] = bad
    name = ["heading", "speed", "reverse"][field]
    with pytest.raises(ValueError, match=f"robot_1: {name} = "):
        env.step({"robot_0": (0.0, 0.1, 0.0), "robot_1": tuple(action)})
    assert env.sim.steps == steps and len(env.sim.events()) == events
    venv = antcov.VectorEnv("arena-2x2.5", 3, robots=2, seed=1)
    venv.reset()
    a = np.zeros((3, 2, 3))
    a[2, 1, field] = bad
    with pytest.raises(ValueError, match=f"env 2, robot_1: {name}"):
        venv.step(a)
    assert venv.poses().shape == (3, 2, 3)


def test_out_of_range_actions_are_clipped_by_default_or_refused() -> None:
    def run(action: tuple[float, float, float], **kw: str) -> np.ndarray:
        env = antcov.ParallelEnv("arena-2x2.5", seed=2, **kw)  # type: ignore[arg-type]
        env.reset()
        for _ in range(10):
            env.step({"robot_0": action})
        return env.state()

    np.testing.assert_array_equal(run((100.0, 5.0, -1.0)), run((math.pi, 0.25, 0.0)))
    np.testing.assert_array_equal(run((-100.0, -1.0, 3.0)), run((-math.pi, 0.0, 1.0)))
    with pytest.raises(ValueError, match=r"robot_0: speed = 5 is out of range: expected 0..=0.25"):
        run((0.0, 5.0, 0.0), out_of_range="error")
    with pytest.raises(ValueError, match="out_of_range"):
        antcov.ParallelEnv("arena-2x2.5", out_of_range="wrap")
    with pytest.raises(ValueError, match="out_of_range"):
        antcov.VectorEnv("arena-2x2.5", 2, out_of_range="wrap")


def test_observations_are_finite_over_10000_random_steps() -> None:
    venv = antcov.VectorEnv("arena-2x2.5", 10, robots=2, seed=4, duration=30.0)
    obs, _ = venv.reset()
    rng = np.random.default_rng(0)
    hits = misses = bumps = 0
    for _ in range(500):
        a = rng.uniform([-4.0, -0.1, 0.0], [4.0, 0.4, 1.0], size=(10, 2, 3))
        obs, *_ = venv.step(a)
        assert np.isfinite(obs).all()
        hits += int(obs[..., 6:12].sum())
        misses += int((obs[..., 6:12] == 0).sum())
        bumps += int(obs[..., 14].sum())
    # 500 steps x 10 envs x 2 robots = 10 000 robot steps.
    assert hits > 0 and misses > 0 and bumps > 0
    env = antcov.ParallelEnv("arena-2x2.5", seed=4)
    o, _ = env.reset()
    for _ in range(200):
        o, *_ = env.step({"robot_0": tuple(rng.uniform([-4.0, -0.1, 0.0], [4.0, 0.4, 1.0]))})
        assert all(np.isfinite(np.asarray(v, dtype=float)).all() for v in o["robot_0"].values())
        assert o["robot_0"]["ir"].max() <= env.world.spec()["robot"]["ir"]["max_range"]


def test_step_releases_the_gil() -> None:
    venv = antcov.VectorEnv("arena-2x2.5", 16, seed=1, duration=1e6, threads=1)
    venv.reset()
    a = np.tile([0.3, 0.2, 0.0], (16, 1, 1))

    def steps() -> None:
        for _ in range(30):
            venv.step(a)

    assert rounds_beside(steps) > 1000


def test_spaces_follow_gymnasiums_vector_conventions() -> None:
    gym = require("gymnasium")
    from gymnasium.vector.utils import batch_space

    venv = antcov.VectorEnv("arena-2x2.5", 4, robots=2, seed=1, autoreset="same_step")
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    assert venv.single_observation_space.shape == (2, 16)
    assert venv.observation_space == batch_space(venv.single_observation_space, 4)
    assert venv.action_space == batch_space(venv.single_action_space, 4)
    obs, infos = venv.reset(seed=3)
    assert venv.observation_space.contains(obs) and isinstance(infos, dict)
    for _ in range(20):
        a = venv.action_space.sample()
        obs, rew, term, trunc, infos = venv.step(a)
        assert venv.observation_space.contains(obs)
        assert rew.shape == term.shape == trunc.shape == (4, 2)
        assert rew.dtype == np.float64 and term.dtype == trunc.dtype == np.bool_
    assert antcov.VectorEnv("arena-2x2.5", 1).metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP


@pytest.mark.parametrize("robots", [1, 2, 10])
def test_pettingzoo_checks(robots: int) -> None:
    require("gymnasium")
    test = require("pettingzoo.test")
    world = "arena-3x4.5" if robots == 10 else "arena-2x2.5"
    env = antcov.ParallelEnv(world, robots=robots, seed=1, duration=20.0)
    test.parallel_api_test(env, num_cycles=100)
    test.parallel_seed_test(lambda: antcov.ParallelEnv(world, robots=robots, seed=1, duration=20.0), num_cycles=50)
    obs, _ = env.reset(seed=1)
    assert env.state_space.contains(env.state())
    for agent, o in obs.items():
        assert env.observation_space(agent).contains(o)


def test_rewards_by_name_or_callable_and_max_cycles() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=1, reward="idleness", max_cycles=5)
    env.reset()
    steps = 0
    while env.agents:
        _, r, term, trunc, _ = env.step({"robot_0": (0.0, 0.0, 0.0)})
        assert r["robot_0"] < 0
        steps += 1
    assert steps == 5 and trunc["robot_0"] and not term["robot_0"]
    seen = []

    def reward(e: antcov.ParallelEnv) -> dict[str, float]:
        assert e.sim is not None
        seen.append(e.sim.time)
        return {"robot_0": 2.0 * e.sim.time}

    env = antcov.ParallelEnv("arena-2x2.5", seed=1, reward=reward)
    env.reset()
    _, r, *_ = env.step({"robot_0": (0.0, 0.2, 0.0)})
    assert r == {"robot_0": pytest.approx(2.0 * seen[0])}
    with pytest.raises(ValueError, match="reward"):
        antcov.ParallelEnv("arena-2x2.5", reward="area")
    with pytest.raises(ValueError, match="max_cycles"):
        antcov.ParallelEnv("arena-2x2.5", max_cycles=0)
    venv = antcov.VectorEnv("arena-2x2.5", 2, seed=1, max_cycles=3, reward="idleness")
    venv.reset()
    for _ in range(3):
        _, r, _, trunc, _ = venv.step(np.zeros((2, 1, 3)))
        assert (r < 0).all()
    assert trunc.all()


def test_render_rgb_array() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", seed=1, render_mode="rgb_array")
    env.reset()
    for _ in range(40):
        env.step({"robot_0": (0.4, 0.2, 0.0)})
    img = env.render()
    assert img is not None and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert env.sim is not None
    assert img.shape[:2] == env.sim.trail.shape
    red = (img[..., 0] > 200) & (img[..., 1] < 60)
    green = (img[..., 1] == 240) & (img[..., 0] == 200)
    assert red.any() and green.any()
    assert antcov.ParallelEnv("arena-2x2.5").render() is None
    with pytest.raises(ValueError, match="render_mode"):
        antcov.ParallelEnv("arena-2x2.5", render_mode="human")


def test_missing_gymnasium_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real = builtins.__import__

    def no_gym(name: str, *args: object, **kw: object) -> object:
        if name.startswith("gymnasium"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", no_gym)
    with pytest.raises(ModuleNotFoundError, match=r"antcov\[rl\]"):
        antcov.ParallelEnv("arena-2x2.5").observation_space("robot_0")
    venv = antcov.VectorEnv("arena-2x2.5", 2)
    assert venv.metadata["autoreset_mode"] == "next_step"
    with pytest.raises(ModuleNotFoundError, match=r"antcov\[rl\]"):
        venv.single_observation_space


def test_vector_env_episodes_replay_from_their_events() -> None:
    venv = antcov.VectorEnv("arena-2x2.5", 2, robots=2, seed=6, duration=60.0)
    venv.reset()
    for k in range(20):
        venv.step(actions_at(k, 2, 2))
    events = venv.events(1)
    drives = [e for e in events if e["kind"] == "command" and e["command"]["command"] == "drive"]
    assert len(drives) >= 20
    sim = antcov.Simulation(venv.scenario(1))
    applied = 0
    for e in events:
        if e["kind"] != "command":
            continue
        sim.step(e["step"] - sim.steps)
        sim.apply(e["command"])
        applied += 1
    sim.step(int(round(venv.times[1] / sim.dt)) - sim.steps)
    np.testing.assert_array_equal(sim.poses, venv.poses()[1])
    assert applied >= len(drives)


def test_agents_follow_robots_added_and_removed() -> None:
    env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=1)
    env.reset()
    assert env.sim is not None
    env.step({a: (0.0, 0.2, 0.0) for a in env.agents})
    added = env.sim.apply({"command": "add_robot"})["robot_added"]
    assert added == 2
    obs, rewards, *_ = env.step({"robot_0": (0.0, 0.2, 0.0)})
    assert env.agents == ["robot_0", "robot_1", "robot_2"] == list(obs) == list(rewards)
    assert "robot_2" in env.possible_agents and env.sim.controlled == [0, 1, 2]
    start = env.sim.poses[2].copy()
    env.step({"robot_2": (0.0, 0.0, 0.0)})
    # Standing still (the physics may settle it by a hair where it was placed).
    assert np.hypot(*(env.sim.poses[2, :2] - start[:2])) < 1e-3
    env.step({"robot_2": (0.0, 0.2, 0.0)})
    assert np.hypot(*(env.sim.poses[2, :2] - start[:2])) > 0.01
    env.sim.apply({"command": "remove_robot", "robot": 0})
    # The policy's action for the removed robot is ignored.
    obs, *_ = env.step({"robot_0": (0.0, 0.2, 0.0), "robot_1": (0.0, 0.2, 0.0)})
    assert env.agents == ["robot_1", "robot_2"] == list(obs)
    with pytest.raises(ValueError, match="robot_7"):
        env.step({"robot_7": (0.0, 0.2, 0.0)})
    env.reset()
    assert env.agents == env.possible_agents == ["robot_0", "robot_1"]


def test_own_area_rewards_add_up_to_the_team_area() -> None:
    def rewards(reward: str) -> list[dict[str, float]]:
        env = antcov.ParallelEnv("arena-2x2.5", robots=2, seed=3, reward=reward)
        env.reset()
        out = []
        for k in range(100):
            _, r, *_ = env.step({"robot_0": (0.3, 0.2, 0.0), "robot_1": (0.0, 0.2 if k >= 30 else 0.0, 0.0)})
            out.append(r)
        return out

    own, team = rewards("own_area"), rewards("team_area")
    for o, t in zip(own, team):
        assert o["robot_0"] + o["robot_1"] == pytest.approx(t["robot_0"], abs=1e-9)
    assert sum(o["robot_1"] for o in own[:30]) == 0.0 < sum(o["robot_0"] for o in own[:30])
    assert sum(o["robot_1"] for o in own[30:]) > 0.0
    venv = antcov.VectorEnv("arena-2x2.5", 2, robots=2, seed=3, reward="own_area")
    venv.reset()
    _, r, *_ = venv.step(np.tile([0.3, 0.2, 0.0], (2, 2, 1)))
    assert r.shape == (2, 2)
