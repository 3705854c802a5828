"""A step API for controllers written in Python, shaped like PettingZoo's parallel API.

PettingZoo is not required: :class:`ParallelEnv` has the same methods and attributes
(``possible_agents``, ``agents``, ``reset``, ``step``, ``observation_space``,
``action_space``, ``state``, ``state_space``), so ``pettingzoo.test.parallel_api_test``
accepts it. Only the spaces need ``gymnasium`` (extra ``antcov[rl]``).

Each step is one :class:`Simulation` episode step of the engine (``begin_episode``,
``episode_step``), the same as each env of :class:`antcov.VectorEnv` takes: a
``ParallelEnv`` of seed ``VectorEnv.env_seed(master, i)`` is env ``i`` of a vector env of
master seed ``master``, step for step, given the same actions.

One env step is one control period (0.2 s): the actions given drive the robots from
the first physics step of the period, the physics steps to the next control tick, and
the readings of that tick are the next observations. An action answers the
observations it was computed from with no delay, as the built-in controller answers its
readings, so a policy that computes what the built-in Pebbles does follows the same
trajectory step for step.
"""

from __future__ import annotations

import math
from collections import abc
from os import PathLike
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ._native import Scenario, Simulation, World

Observation = dict[str, Any]


class ParallelEnv:
    """Robots in a world as agents ``robot_0``, ``robot_1``, ...

    Observation of each agent (its own sensors at the last control tick), every value
    finite: ``{"ir": float64[6]`` ranges in metres, the maximum range where nothing is in
    range (order: the controller's sensor layout), ``"ir_hit": int8[6]`` 1 where the
    ranger sees something, ``"trail": int64[2]`` counts of the left and right proximeter
    arrays that sensed a trail (0..4 each), ``"bump": int`` 1 if it bumped since the last
    tick, ``"bump_angle": float64[1]`` where (radians, 0 if no bump)``}``: the values of
    ``VectorEnv.observation_fields``.

    Action: ``(heading, speed, reverse)`` as an array or a dict with those keys: the
    direction to turn towards (radians, relative to the robot, counter-clockwise,
    ``-pi..pi``), the speed (m/s, ``0..controller.max_speed``) and whether to back off
    (``reverse > 0.5``). A NaN or infinite value raises ValueError naming the agent and
    the field, and nothing moves. A value outside the action space is clipped to it
    (``out_of_range="clip"``, the default, as Gymnasium's ``ClipAction`` does, so that a
    policy with an unbounded output trains without a wrapper) or refused with ValueError
    (``out_of_range="error"``).

    Reward: ``"team_area"`` (the default), the area newly covered by the team in the step
    (square metres, the same for every agent); ``"own_area"``, the area the agent itself
    newly covered (each new patch credited to the nearest robot; they add up to the
    team's); ``"idleness"``, minus the mean time since each coverable patch was last
    visited over the step (seconds, the same for every agent: a patrolling reward); or a
    callable ``reward(env) -> float | dict[agent, float]`` called after each step
    (``env.sim`` is the stepped simulation). Termination: ``coverages`` coverages
    completed; truncation: simulated time reached ``duration`` (default: the world's
    ``run.duration``), or ``max_cycles`` steps were taken.

    Agents follow the robots: one added with ``env.sim.apply({"command": "add_robot"})``
    joins ``agents`` (and ``possible_agents``) as ``robot_ID`` at the next step, standing
    still until given an action; one removed leaves them.

    Episodes: the first ``reset()`` (or ``reset(seed=s)``) begins trial ``trial`` of
    master seed ``seed``; each later ``reset()`` without a seed draws the next trial of
    the same seed, so the sequence of episodes repeats from the same first seed.

    ``log``: each episode is written as an MCAP log, the first to ``log``, episode ``k``
    to ``STEM-k.SUFFIX`` beside it (an existing file is refused unless ``force``); every
    action is a recorded command, so ``antcov replay --verify`` rebuilds the episode. A
    log is finished at the next ``reset()`` or at ``close()``.
    """

    metadata: dict[str, Any] = {"name": "antcov_parallel_v0", "render_modes": ["rgb_array"]}

    def __init__(
        self,
        world: str | PathLike[str] | World,
        robots: int | None = None,
        seed: int | None = None,
        *,
        trial: int = 0,
        coverages: int = 1,
        duration: float | None = None,
        max_cycles: int | None = None,
        reward: str | Callable[["ParallelEnv"], float | Mapping[str, float]] = "team_area",
        out_of_range: str = "clip",
        render_mode: str | None = None,
        set: Mapping[str, Any] | Sequence[str] | None = None,
        log: str | PathLike[str] | None = None,
        force: bool = False,
    ) -> None:
        self.world = _load(world, robots, set)
        if not isinstance(coverages, int) or coverages < 1:
            raise ValueError(f"coverages: {coverages!r}: expected an int >= 1")
        if max_cycles is not None and (not isinstance(max_cycles, int) or max_cycles < 1):
            raise ValueError(f"max_cycles: {max_cycles!r}: expected an int >= 1 (or None)")
        if out_of_range not in ("clip", "error"):
            raise ValueError(f"out_of_range: {out_of_range!r}: expected 'clip' or 'error'")
        if callable(reward):
            self._reward_fn: Callable[["ParallelEnv"], float | Mapping[str, float]] | None = reward
            self._reward = "team_area"
        elif reward in ("team_area", "own_area", "idleness"):
            self._reward_fn = None
            self._reward = reward
        else:
            raise ValueError(
                f"reward: {reward!r}: expected 'team_area', 'own_area', 'idleness' or a callable reward(env)"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r}: expected None or 'rgb_array'")
        self.render_mode = render_mode
        spec = self.world.spec()
        self.duration = float(spec["run"]["duration"] if duration is None else duration)
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration: {duration!r}: expected a positive number of seconds")
        self.seed = int(spec["run"]["seed"] if seed is None else seed)
        self.trial = trial
        self.coverages = coverages
        self.max_cycles = max_cycles
        self.out_of_range = out_of_range
        self._max_range = float(spec["robot"]["ir"]["max_range"])
        self._max_speed = float(spec["controller"]["max_speed"])
        self.possible_agents = [f"robot_{i}" for i in range(self.world.robot_count)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        # The agents of the rows of the actions and observations: the robots controlled.
        self._live: list[str] = []
        self.sim: Simulation | None = None
        self._spaces: tuple[Any, Any, Any] | None = None
        self._actions: np.ndarray | None = None
        self._log = Path(log) if log is not None else None
        self._force = force
        # Episodes begun since the seed was set (the next one is trial `trial + _drawn`),
        # and ever (for the log's file names).
        self._drawn = 0
        self._episode = 0

    @property
    def unwrapped(self) -> "ParallelEnv":
        return self

    def _make_spaces(self) -> tuple[Any, Any, Any]:
        if self._spaces is None:
            spaces = _gymnasium_spaces()
            obs = spaces.Dict(
                {
                    "ir": spaces.Box(0.0, self._max_range, shape=(6,), dtype=np.float64),
                    "ir_hit": spaces.MultiBinary(6),
                    "trail": spaces.MultiDiscrete([5, 5]),
                    "bump": spaces.Discrete(2),
                    "bump_angle": spaces.Box(-np.pi, np.pi, shape=(1,), dtype=np.float64),
                }
            )
            act = spaces.Box(
                low=np.array([-np.pi, 0.0, 0.0]),
                high=np.array([np.pi, self._max_speed, 1.0]),
                dtype=np.float64,
            )
            n = len(self.possible_agents)
            state = spaces.Box(
                low=np.tile([-np.inf, -np.inf, -np.pi], (n, 1)),
                high=np.tile([np.inf, np.inf, np.pi], (n, 1)),
                dtype=np.float64,
            )
            self._spaces = (obs, act, state)
        return self._spaces

    def observation_space(self, agent: str) -> Any:
        """The observation space of ``agent`` (needs gymnasium); the same object each call."""
        return self._make_spaces()[0]

    def action_space(self, agent: str) -> Any:
        """The action space of ``agent`` (needs gymnasium); the same object each call."""
        return self._make_spaces()[1]

    @property
    def state_space(self) -> Any:
        """The space of :meth:`state` (needs gymnasium): every robot's x, y, heading."""
        return self._make_spaces()[2]

    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[dict[str, Observation], dict[str, dict[str, Any]]]:
        """A new episode: with ``seed``, trial ``trial`` of that master seed; without, the
        next trial of the current seed. The robots stand still through the first control
        period, as the built-in controller's do, and its readings are the first
        observations."""
        if seed is not None:
            self.seed = int(seed)
            self._drawn = 0
        self._close_log()
        scenario = Scenario(self.world, seed=self.seed, trial=self.trial + self._drawn)
        self.sim = Simulation(scenario, log=self._episode_log(), force=self._force)
        self._drawn += 1
        self._episode += 1
        self.sim.begin_episode(
            coverages=self.coverages,
            duration=self.duration,
            max_cycles=self.max_cycles,
            out_of_range=self.out_of_range,
            reward=self._reward,
        )
        self._actions = None
        self.possible_agents = [f"robot_{i}" for i in range(self.world.robot_count)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._live = list(self.possible_agents)
        self.agents = list(self._live)
        return self._observations(), {a: {} for a in self.agents}

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, Observation],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        """One control period with ``actions`` (agents left out keep their last action)."""
        sim = self.sim
        if sim is None or not self.agents:
            raise RuntimeError("step: call reset() first (or again, after the run ended)")
        table = self._actions
        ids = sim.episode_follow()
        if ids is not None:
            # Robots were added or removed (``sim.apply``): the agents follow them, and
            # the others keep their last actions.
            live = [f"robot_{i}" for i in ids]
            old = table
            table = np.zeros((len(live), 3))
            if old is not None:
                for k, agent in enumerate(live):
                    j = self._index.get(agent)
                    if j is not None and agent in self._live:
                        table[k] = old[j]
            self.possible_agents += [a for a in live if a not in self.possible_agents]
            self._live = live
            self._index = {a: i for i, a in enumerate(live)}
            self.agents = list(live)
        elif table is None:
            table = np.zeros((len(self._live), 3))
        else:
            table = table.copy()
        for agent, action in actions.items():
            i = self._index.get(agent)
            if i is None and agent in self.possible_agents:
                # A robot removed since the policy saw it: nothing to drive.
                continue
            if i is None:
                raise ValueError(f"actions: unknown agent {agent!r}: expected one of {self.agents}")
            table[i] = _action_row(agent, action)
        own, done, capped = sim.episode_step(table)
        self._actions = table
        obs = self._observations()
        agents = self.agents
        if self._reward_fn is not None:
            r = self._reward_fn(self)
            if isinstance(r, abc.Mapping):
                rewards = {a: float(r[a]) for a in agents}
            else:
                rewards = {a: float(r) for a in agents}
        else:
            rewards = dict(zip(self._live, own))
        terminations = {a: done for a in agents}
        truncations = {a: capped for a in agents}
        infos = {a: {"time": sim.time} for a in agents}
        if done or capped:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _observations(self) -> dict[str, Observation]:
        assert self.sim is not None
        o = self.sim.episode_observations()
        out = {}
        for i, agent in enumerate(self._live):
            row = o[i]
            out[agent] = {
                "ir": row[0:6],
                "ir_hit": row[6:12].astype(np.int8),
                "trail": row[12:14].astype(np.int64),
                "bump": int(row[14]),
                "bump_angle": row[15:16],
            }
        return out

    def state(self) -> np.ndarray:
        """Every robot's pose, ``(N, 3)``: x, y, heading (see :attr:`state_space`)."""
        if self.sim is None:
            raise RuntimeError("state: call reset() first")
        return self.sim.poses

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``, the world as an image, uint8 ``(H, W, 3)``
        with row 0 at the top: trails dark on white, the patches swept in the coverage in
        progress tinted green, the robots as red squares; None otherwise."""
        if self.render_mode != "rgb_array":
            return None
        if self.sim is None:
            raise RuntimeError("render: call reset() first")
        return render_rgb(self.sim)

    def close(self) -> None:
        """Finishes the episode's log, if any, and drops the simulation."""
        self._close_log()
        self.sim = None

    def _episode_log(self) -> Path | None:
        if self._log is None:
            return None
        if self._episode == 0:
            return self._log
        return self._log.with_name(f"{self._log.stem}-{self._episode}{self._log.suffix}")

    def _close_log(self) -> None:
        if self.sim is not None:
            self.sim.close_log("closed")


def _load(
    world: str | PathLike[str] | World,
    robots: int | None,
    set: Mapping[str, Any] | Sequence[str] | None,
) -> World:
    if isinstance(world, World):
        if set is not None:
            raise ValueError("set: settings apply when loading: pass a world name or path")
        base = world
    else:
        base = World.load(world, set=set)
    return base.with_options(robots=robots) if robots is not None else base


def _gymnasium_spaces() -> Any:
    """``gymnasium.spaces``, or an ImportError that names the extra to install."""
    try:
        from gymnasium import spaces
    except ModuleNotFoundError as e:
        raise ModuleNotFoundError(
            "the spaces of antcov's environments need gymnasium: pip install 'antcov[rl]'",
            name=e.name,
        ) from e
    return spaces


def render_rgb(sim: Simulation) -> np.ndarray:
    """``sim``'s world as an RGB image (see :meth:`ParallelEnv.render`): one pixel per
    trail cell."""
    trail = sim.trail
    rows, cols = trail.shape
    g = sim.geometry
    (tx, ty), cell = g["trail_origin"], g["trail_cell"]
    (px, py), patch = g["patch_origin"], g["patch_size"]
    covered = sim.covered
    ny, nx = covered.shape
    # The patch under each pixel's centre (-1 off the patch grid).
    j = np.floor((ty + (np.arange(rows) + 0.5) * cell - py) / patch).astype(np.int64)
    i = np.floor((tx + (np.arange(cols) + 0.5) * cell - px) / patch).astype(np.int64)
    jv, iv = (j >= 0) & (j < ny), (i >= 0) & (i < nx)
    swept = covered[np.clip(j, 0, ny - 1)][:, np.clip(i, 0, nx - 1)] & jv[:, None] & iv[None, :]
    img = np.full((rows, cols, 3), 255.0)
    img[swept] = (200.0, 240.0, 200.0)
    img *= (1.0 - 0.85 * trail)[:, :, None]
    half = max(1, int(0.5 * float(sim.world_spec()["robot"]["width"]) / cell))
    for x, y, _ in sim.poses:
        r, c = int((y - ty) / cell), int((x - tx) / cell)
        img[max(0, r - half) : r + half, max(0, c - half) : c + half] = (220.0, 30.0, 30.0)
    return np.ascontiguousarray(img[::-1].astype(np.uint8))


def _action_row(agent: str, action: Any) -> tuple[float, float, float]:
    # Plain tuples and lists first: the step loop's hot path, where numpy costs more
    # than the rest of the conversion.
    if type(action) in (tuple, list) and len(action) == 3:
        heading, speed, reverse = action
        return float(heading), float(speed), float(reverse)
    if isinstance(action, abc.Mapping):
        heading = float(action.get("heading", 0.0))
        speed = float(action.get("speed", 0.0))
        reverse = float(action.get("reverse", False))
        return heading, speed, reverse
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(
            f"actions[{agent!r}]: shape {a.shape}: expected (heading, speed, reverse)"
        )
    return float(a[0]), float(a[1]), float(a[2])
