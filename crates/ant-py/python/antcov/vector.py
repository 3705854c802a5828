"""A vector environment for learning at scale: many simulations of one world stepped
together in Rust, with Gymnasium 1.x's vector conventions.

One call steps every env on a thread pool without the GIL; observations, rewards and
flags come back as numpy arrays (no per-env Python objects). Each env is the engine's
episode step that :class:`antcov.ParallelEnv` takes: env ``i`` of a ``VectorEnv`` of seed
``s`` is, step for step, the ``ParallelEnv`` of seed ``VectorEnv.env_seed(s, i)`` given
the same actions. gymnasium (extra ``antcov[rl]``) is needed only for the spaces.
"""

from __future__ import annotations

from os import PathLike
from typing import Any, Mapping, Sequence

import numpy as np

from . import _native
from ._native import World
from .env import _gymnasium_spaces, _load

_AUTORESET = {"next_step": "NEXT_STEP", "same_step": "SAME_STEP", "disabled": "DISABLED"}


class VectorEnv:
    """``num_envs`` independent simulations of ``world`` with ``robots`` robots each
    (default: the world's), stepped together.

    - ``reset(seed=None, options=None) -> (obs, infos)`` and ``step(actions) -> (obs,
      rewards, terminations, truncations, infos)``: observations float32 ``(num_envs,
      robots, obs_dim)`` (the values named by :attr:`observation_fields`, every one
      finite), actions ``(num_envs, robots, 3)`` (heading, speed, reverse per robot, as
      :class:`antcov.ParallelEnv`'s, any float dtype), rewards float64 and flags bool
      ``(num_envs, robots)``.
    - Seeds: env ``i`` of master seed ``seed`` has seed ``env_seed(seed, i)``, and its
      episode ``k`` is trial ``k`` of that seed, whatever ``num_envs``, ``threads`` or the
      machine. ``reset(seed=s)`` restarts every env's stream from master seed ``s`` (a
      list gives one seed per env); ``reset()`` draws each env's next episode.
    - ``autoreset``: ``"next_step"`` (the default, Gymnasium's): the step after an env's
      episode ended resets it instead of stepping it (its actions are ignored) and returns
      its new first observations with reward 0 and no flags; ``"same_step"``: the step
      that ends it returns the new first observations, and the ended episode's last ones in
      ``infos["final_obs"]`` (an array like ``obs``, set where ``infos["_final_obs"]``);
      ``"disabled"``: stepping an ended env raises RuntimeError until
      ``reset(options={"reset_mask": mask})`` resets it.
    - Episodes end, actions are checked and rewarded as :class:`antcov.ParallelEnv`'s
      (``coverages``, ``duration``, ``max_cycles``, ``out_of_range``, ``reward`` by name).
    - ``threads``: the pool's threads (default: one per core).
    """

    render_mode = None

    def __init__(
        self,
        world: str | PathLike[str] | World,
        num_envs: int,
        robots: int | None = None,
        seed: int | None = None,
        *,
        coverages: int = 1,
        duration: float | None = None,
        max_cycles: int | None = None,
        autoreset: str = "next_step",
        out_of_range: str = "clip",
        reward: str = "team_area",
        threads: int | None = None,
        set: Mapping[str, Any] | Sequence[str] | None = None,
    ) -> None:
        self.world = _load(world, robots, set)
        spec = self.world.spec()
        self.seed = int(spec["run"]["seed"] if seed is None else seed)
        self._native = _native.VectorEnv(
            self.world,
            num_envs,
            seed=self.seed,
            coverages=coverages,
            duration=duration,
            max_cycles=max_cycles,
            autoreset=autoreset,
            out_of_range=out_of_range,
            reward=reward,
            threads=threads,
        )
        self.num_envs: int = self._native.num_envs
        self.robots: int = self._native.robots
        self.autoreset = autoreset
        self.observation_fields: list[str] = list(_native.VectorEnv.observation_fields)
        self.action_fields: list[str] = list(_native.VectorEnv.action_fields)
        self.metadata: dict[str, Any] = {"autoreset_mode": _autoreset_mode(autoreset), "render_modes": []}
        self._max_range = float(spec["robot"]["ir"]["max_range"])
        self._max_speed = float(spec["controller"]["max_speed"])
        self._spaces: tuple[Any, Any, Any, Any] | None = None
        self.closed = False

    @staticmethod
    def env_seed(master: int, index: int) -> int:
        """The seed of env ``index`` of a vector env of master seed ``master``."""
        return _native.VectorEnv.env_seed(master, index)

    @property
    def unwrapped(self) -> "VectorEnv":
        return self

    @property
    def seeds(self) -> list[int]:
        """Each env's seed: episode ``k`` of env ``i`` is trial ``k`` of ``seeds[i]``."""
        return self._native.seeds

    @property
    def episodes(self) -> list[int]:
        """Each env's episodes begun since its seed was set."""
        return self._native.episodes

    @property
    def times(self) -> list[float]:
        """Each env's simulated time in its episode, seconds."""
        return self._native.times

    @property
    def threads(self) -> int:
        """Threads of the pool."""
        return self._native.threads

    def _make_spaces(self) -> tuple[Any, Any, Any, Any]:
        if self._spaces is None:
            spaces = _gymnasium_spaces()
            from gymnasium.vector.utils import batch_space

            low = np.zeros(len(self.observation_fields), dtype=np.float32)
            high = np.ones(len(self.observation_fields), dtype=np.float32)
            high[:6] = self._max_range
            high[12:14] = 4.0
            low[15], high[15] = -np.pi, np.pi
            shape = (self.robots, len(self.observation_fields))
            obs = spaces.Box(np.broadcast_to(low, shape), np.broadcast_to(high, shape), dtype=np.float32)
            act = spaces.Box(
                low=np.tile([-np.pi, 0.0, 0.0], (self.robots, 1)),
                high=np.tile([np.pi, self._max_speed, 1.0], (self.robots, 1)),
                dtype=np.float64,
            )
            self._spaces = (obs, act, batch_space(obs, self.num_envs), batch_space(act, self.num_envs))
        return self._spaces

    @property
    def single_observation_space(self) -> Any:
        """One env's observation space, ``(robots, obs_dim)`` float32 (needs gymnasium)."""
        return self._make_spaces()[0]

    @property
    def single_action_space(self) -> Any:
        """One env's action space, ``(robots, 3)`` (needs gymnasium)."""
        return self._make_spaces()[1]

    @property
    def observation_space(self) -> Any:
        """The batched observation space, ``(num_envs, robots, obs_dim)`` (needs gymnasium)."""
        return self._make_spaces()[2]

    @property
    def action_space(self) -> Any:
        """The batched action space, ``(num_envs, robots, 3)`` (needs gymnasium)."""
        return self._make_spaces()[3]

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: Mapping[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets every env (or those set in ``options["reset_mask"]``, a bool per env)
        and returns ``(obs, infos)``."""
        mask = None
        if options is not None and "reset_mask" in options:
            m = np.asarray(options["reset_mask"])
            if m.dtype != np.bool_ or m.shape != (self.num_envs,):
                raise ValueError(
                    f"options['reset_mask']: expected a bool array of shape ({self.num_envs},), "
                    f"got {m.dtype} {m.shape}"
                )
            mask = [bool(x) for x in m]
        s: int | list[int] | None
        if seed is None or isinstance(seed, (int, np.integer)):
            s = None if seed is None else int(seed)
        else:
            s = [int(x) for x in seed]
        obs = self._native.reset(s, mask)
        return obs, {}

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control period of every env; returns ``(obs, rewards, terminations,
        truncations, infos)``."""
        obs, rewards, term, trunc, reset, final = self._native.step(actions)
        infos: dict[str, Any] = {}
        if self.autoreset == "same_step" and reset.any():
            infos["final_obs"] = final
            infos["_final_obs"] = reset
        return obs, rewards, term, trunc, infos

    def poses(self) -> np.ndarray:
        """Every robot's pose in every env, float64 ``(num_envs, robots, 3)``."""
        return self._native.poses()

    def scenario(self, i: int) -> _native.Scenario:
        """The scenario of env ``i``'s episode in progress (with :meth:`events`, what
        ``Simulation.replay`` needs)."""
        return self._native.scenario(i)

    def write_log(
        self,
        i: int,
        path: str | PathLike[str],
        force: bool = False,
        topics: list[str] | None = None,
    ) -> str:
        """Writes env ``i``'s episode so far to the MCAP log ``path`` (an existing file is
        refused unless ``force``; ``topics`` as ``antcov sim --log-topics``, None = all) and
        returns its path. The log is rebuilt from the episode's scenario and recorded
        actions, so ``antcov.replay(path, verify=True)`` checks it like any run's log."""
        return self._native.write_log(i, path, force, topics)

    def events(self, i: int, start: int = 0) -> list[dict[str, Any]]:
        """The events of env ``i``'s episode in progress (its actions are the ``drive``
        commands among them)."""
        out: list[dict[str, Any]] = self._native.events(i, start)
        return out

    def render(self) -> None:
        """Nothing to render (a ``ParallelEnv`` of an env's seed renders its episode)."""
        return None

    def close(self, **kwargs: Any) -> None:
        """Marks the env closed (the simulations are freed with it)."""
        self.closed = True

    def __repr__(self) -> str:
        return f"antcov.VectorEnv({self.num_envs} envs of {self.robots} robots, {self.autoreset})"


def _autoreset_mode(name: str) -> Any:
    """Gymnasium's ``AutoresetMode`` member when gymnasium is installed, else ``name``."""
    if name not in _AUTORESET:
        raise ValueError(f"autoreset: {name!r}: expected one of {', '.join(_AUTORESET)}")
    try:
        from gymnasium.vector import AutoresetMode
    except ImportError:
        return name
    return getattr(AutoresetMode, _AUTORESET[name])
