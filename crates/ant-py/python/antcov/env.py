"""A step API for controllers written in Python, shaped like PettingZoo's parallel API.

PettingZoo is not required: :class:`ParallelEnv` has the same methods and attributes
(``possible_agents``, ``agents``, ``reset``, ``step``, ``observation_space``,
``action_space``), so ``pettingzoo.test.parallel_api_test`` accepts it. Only the spaces
need ``gymnasium`` (extra ``antcov[gym]``).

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
from typing import Any, Mapping, Sequence

import numpy as np

from ._native import Scenario, Simulation, World

Observation = dict[str, Any]


class ParallelEnv:
    """Robots in a world as agents ``robot_0``, ``robot_1``, ...

    Observation of each agent (its own sensors at the last control tick):
    ``{"ir": float64[6]`` ranges in metres, inf where nothing is in range (order: the
    controller's sensor layout), ``"trail": int64[2]`` counts of the left and right
    proximeter arrays that sensed a trail (0..4 each), ``"bump": int`` 1 if it bumped
    since the last tick, ``"bump_angle": float64[1]`` where (radians, 0 if no bump)``}``.

    Action: ``(heading, speed, reverse)`` as an array or a dict with those keys: the
    direction to turn towards (radians, relative to the robot, counter-clockwise), the
    speed (m/s) and whether to back off (``reverse > 0.5``).

    Reward: the area newly covered by the team in the step (square metres), the same for
    every agent. Termination: ``coverages`` coverages completed; truncation: simulated
    time reached ``duration`` (default: the world's ``run.duration``).

    ``log``: each episode is written as an MCAP log, the first to ``log``, episode ``k``
    to ``STEM-k.SUFFIX`` beside it (an existing file is refused unless ``force``); every
    action is a recorded command, so ``antcov replay --verify`` rebuilds the episode. A
    log is finished at the next ``reset()`` or at ``close()``.
    """

    metadata: dict[str, Any] = {"name": "antcov_parallel_v0", "render_modes": []}
    render_mode = None

    def __init__(
        self,
        world: str | PathLike[str] | World,
        robots: int | None = None,
        seed: int | None = None,
        *,
        trial: int = 0,
        coverages: int = 1,
        duration: float | None = None,
        set: Mapping[str, Any] | Sequence[str] | None = None,
        log: str | PathLike[str] | None = None,
        force: bool = False,
    ) -> None:
        if isinstance(world, World):
            if set is not None:
                raise ValueError("set: settings apply when loading: pass a world name or path")
            base = world
        else:
            base = World.load(world, set=set)
        self.world = base.with_options(robots=robots) if robots is not None else base
        if not isinstance(coverages, int) or coverages < 1:
            raise ValueError(f"coverages: {coverages!r}: expected an int >= 1")
        spec = self.world.spec()
        self.duration = float(spec["run"]["duration"] if duration is None else duration)
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration: {duration!r}: expected a positive number of seconds")
        self.seed = int(spec["run"]["seed"] if seed is None else seed)
        self.trial = trial
        self.coverages = coverages
        self._max_range = float(spec["robot"]["ir"]["max_range"])
        self._max_speed = float(spec["controller"]["max_speed"])
        self.possible_agents = [f"robot_{i}" for i in range(self.world.robot_count)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self.sim: Simulation | None = None
        self._area = 0.0
        self._spaces: tuple[Any, Any] | None = None
        self._actions: np.ndarray | None = None
        self._log = Path(log) if log is not None else None
        self._force = force
        self._episode = 0

    @property
    def unwrapped(self) -> "ParallelEnv":
        return self

    def _make_spaces(self) -> tuple[Any, Any]:
        if self._spaces is None:
            from gymnasium import spaces

            obs = spaces.Dict(
                {
                    "ir": spaces.Box(0.0, np.inf, shape=(6,), dtype=np.float64),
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
            self._spaces = (obs, act)
        return self._spaces

    def observation_space(self, agent: str) -> Any:
        """The observation space of ``agent`` (needs gymnasium); the same object each call."""
        return self._make_spaces()[0]

    def action_space(self, agent: str) -> Any:
        """The action space of ``agent`` (needs gymnasium); the same object each call."""
        return self._make_spaces()[1]

    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[dict[str, Observation], dict[str, dict[str, Any]]]:
        """A new run (of master seed ``seed`` when given); the robots stand still through
        the first control period, as the built-in controller's do, and its readings are
        the first observations."""
        if seed is not None:
            self.seed = int(seed)
        self._close_log()
        scenario = Scenario(self.world, seed=self.seed, trial=self.trial)
        self.sim = Simulation(scenario, log=self._episode_log(), force=self._force)
        self._episode += 1
        self.sim.take_control()
        self._actions = None
        self.sim.control_step()
        self._area = self.sim.covered_area
        self.agents = list(self.possible_agents)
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
        if table is None or table.shape[0] != len(self.possible_agents):
            table = np.zeros((len(self.possible_agents), 3))
        for agent, action in actions.items():
            i = self._index.get(agent)
            if i is None:
                raise ValueError(f"actions: unknown agent {agent!r}: expected one of {self.agents}")
            table[i] = _action_row(agent, action)
        self._actions = table
        sim.set_actions(table)
        sim.control_step()
        area = sim.covered_area
        reward = area - self._area
        self._area = area
        done = sim.completed >= self.coverages
        capped = sim.time >= self.duration - 1e-9
        obs = self._observations()
        agents = self.agents
        rewards = {a: reward for a in agents}
        terminations = {a: done for a in agents}
        truncations = {a: capped and not done for a in agents}
        infos = {a: {"time": sim.time} for a in agents}
        if done or capped:
            self.agents = []
        return obs, rewards, terminations, truncations, infos

    def _observations(self) -> dict[str, Observation]:
        assert self.sim is not None
        ir, trail, bump = self.sim.observations()
        out = {}
        for i, agent in enumerate(self.agents or self.possible_agents):
            b = bump[i]
            hit = not math.isnan(b)
            out[agent] = {
                "ir": ir[i],
                "trail": trail[i],
                "bump": int(hit),
                "bump_angle": np.array([b if hit else 0.0]),
            }
        return out

    def state(self) -> np.ndarray:
        """Every robot's pose, ``(N, 3)``: x, y, heading."""
        if self.sim is None:
            raise RuntimeError("state: call reset() first")
        return self.sim.poses

    def render(self) -> None:
        """Nothing to render (read ``sim.trail`` and ``sim.poses`` instead)."""
        return None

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


def _action_row(agent: str, action: Any) -> tuple[float, float, float]:
    # Plain tuples and lists first: the step loop's hot path, where numpy costs more
    # than the rest of the conversion.
    if type(action) in (tuple, list) and len(action) == 3:
        heading, speed, reverse = action
        return float(heading), float(speed), 1.0 if float(reverse) > 0.5 else 0.0
    if isinstance(action, abc.Mapping):
        heading = float(action.get("heading", 0.0))
        speed = float(action.get("speed", 0.0))
        reverse = 1.0 if action.get("reverse", False) else 0.0
        return heading, speed, reverse
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(
            f"actions[{agent!r}]: shape {a.shape}: expected (heading, speed, reverse)"
        )
    return float(a[0]), float(a[1]), 1.0 if a[2] > 0.5 else 0.0
