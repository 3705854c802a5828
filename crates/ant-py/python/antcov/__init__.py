"""antcov: trail-laying ant robots for robust terrain coverage, from Python.

The same engine as the ``antcov`` command line:

- :func:`grid` and :func:`sim` run seeded Monte Carlo trials (keywords named like the
  CLI's flags) and return cover times as numpy arrays with the report the CLI's
  ``--json`` prints for the same inputs (the engine makes both);
- :class:`World`, :class:`Scenario` and :class:`Simulation` build and step one trial,
  change it with commands, and read its trail, coverage and poses as arrays;
- :class:`Controller` is the Pebbles controller on its own (readings in, command out);
- :class:`ParallelEnv` is a step API shaped like PettingZoo's parallel API, and
  :class:`VectorEnv` many simulations stepped together in Rust with Gymnasium's vector
  conventions (spaces: extra ``antcov[rl]``);
- :func:`experiment` runs one of the paper's experiments and returns its report, and
  :func:`calibrate` fits modified node counting's k to a saturation report, as
  ``antcov calibrate --json`` does;
- :func:`info` and :func:`replay` read and rebuild MCAP logs (``sim(..., log=PATH)``,
  ``Simulation(scenario, log=PATH)`` and ``ParallelEnv(..., log=PATH)`` write them), as
  ``antcov info`` and ``antcov replay`` do;
- :mod:`antcov.distributed` runs trials, sweeps and experiments as Ray tasks (extra ``antcov[ray]``).

Every error is an :class:`AntcovError`; bad arguments raise ValueError or TypeError
naming the argument. Long calls release the GIL, and Ctrl-C stops them.
"""

from __future__ import annotations

from os import PathLike
from typing import Any, Mapping, Sequence

from . import _native
from ._native import (
    AntcovError,
    CommandError,
    Controller,
    LogError,
    ReplayMismatch,
    Scenario,
    ScenarioError,
    SimError,
    Simulation,
    World,
    WorldError,
    bundled_worlds,
    calibrate,
    experiments,
    info,
    replay,
)
from .env import ParallelEnv
from .vector import VectorEnv
from .results import ExperimentReport, GridResult, RunResult, SimResult, summarize, without_timing

__version__: str = _native.__version__

__all__ = [
    "AntcovError",
    "CommandError",
    "Controller",
    "ExperimentReport",
    "GridResult",
    "LogError",
    "ParallelEnv",
    "ReplayMismatch",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SimError",
    "SimResult",
    "Simulation",
    "VectorEnv",
    "World",
    "WorldError",
    "__version__",
    "bundled_worlds",
    "calibrate",
    "experiment",
    "experiments",
    "grid",
    "info",
    "replay",
    "sim",
    "summarize",
    "without_timing",
]


def grid(
    rule: str = "modified-node-counting",
    size: tuple[int, int] = (15, 15),
    *,
    world: str | PathLike[str] | None = None,
    robots: int = 1,
    markings: str = "shared",
    connectivity: int = 4,
    start: str = "corner",
    k: int = 170,
    coverages: int = 120,
    max_steps: int = 50_000_000,
    trials: int = 200,
    seed: int = 1,
    threads: int = 0,
    first_trial: int = 0,
) -> GridResult:
    """Runs trials of an ant coverage rule on a grid, like ``antcov grid``.

    ``rule``: node-counting, modified-node-counting, random-walk, lrta, edge-counting or
    vertex-ant-walk. ``size``: (width, height) of an open grid, or ``world``: an ASCII
    map file ('.' free, '#' blocked). ``markings``: "shared" or "private".
    ``connectivity``: 4 or 8. ``start``: "corner", "random" or "X,Y". ``k``: modified
    node counting's k. Trials ``first_trial .. first_trial + trials`` of master seed
    ``seed`` run on ``threads`` threads (0 = one per core; results do not depend on it).
    """
    try:
        if isinstance(size, str):
            raise TypeError
        width, height = size
    except (TypeError, ValueError):
        raise TypeError(f"size: {size!r}: expected a (width, height) tuple of ints, e.g. (15, 15)") from None
    report = _native.grid(
        rule=rule,
        size=(width, height),
        world=world,
        robots=robots,
        markings=markings,
        connectivity=connectivity,
        start=start,
        k=k,
        coverages=coverages,
        max_steps=max_steps,
        trials=trials,
        seed=seed,
        threads=threads,
        first_trial=first_trial,
    )
    return GridResult._from_native(report)


def sim(
    world: str | PathLike[str] | World,
    *,
    robots: int | None = None,
    controller: str | None = None,
    trails: str | None = None,
    coverages: int | None = None,
    duration: float | None = None,
    sample_every: float = 5.0,
    set: Mapping[str, Any] | Sequence[str] | None = None,
    trials: int = 1,
    seed: int | None = None,
    threads: int = 0,
    first_trial: int = 0,
    log: str | PathLike[str] | None = None,
    force: bool = False,
    log_topics: Sequence[str] | None = None,
) -> SimResult:
    """Runs trials of the simulated robots in a world, like ``antcov sim``.

    ``world``: a bundled world's name, a world file or a :class:`World`. ``robots``,
    ``controller`` ("pebbles" or "no-trails"), ``trails`` ("shared" or "private"),
    ``coverages`` and ``duration`` override the world file; ``set`` changes fields as
    ``--set`` does (a dict ``{"robot.track_slip": 0.1}`` or ``["robot.track_slip=0.1"]``).
    ``seed`` defaults to the world's ``run.seed``. ``covered_fraction`` holds each
    trial's covered fraction every ``sample_every`` seconds, ``report`` what ``antcov sim
    --json`` prints. ``log`` writes the first
    trial as an MCAP log (refusing an existing file unless ``force``; ``log_topics`` as
    ``--log-topics``), replayable with :func:`replay`.
    """
    report = _native.sim(
        world,
        robots=robots,
        controller=controller,
        trails=trails,
        coverages=coverages,
        duration=duration,
        sample_every=sample_every,
        set=set,
        trials=trials,
        seed=seed,
        threads=threads,
        first_trial=first_trial,
        log=log,
        force=force,
        log_topics=list(log_topics) if log_topics is not None else None,
    )
    return SimResult._from_native(report)


def experiment(
    name: str,
    *,
    trials: int | None = None,
    seed: int = 1,
    quick: bool = False,
    threads: int = 0,
    set: Mapping[str, Any] | Sequence[str] | None = None,
) -> ExperimentReport:
    """Runs one of the paper's experiments (:func:`experiments` lists them), like
    ``antcov experiment NAME``, and returns its report as a dict: the same as the
    ``NAME.json`` the CLI writes (settings, parameters, rows of paper value against
    measured value with 95 % CIs, checks, series, figure, notes).

    ``trials`` per part (default: the experiment's own), master ``seed``, ``quick`` for
    the small version, ``set`` changes a field of every world it loads.
    """
    return _native.experiment(name, trials=trials, seed=seed, quick=quick, threads=threads, set=set)
