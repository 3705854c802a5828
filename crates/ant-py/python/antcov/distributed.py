"""Trials, parameter sweeps and the paper's experiments as Ray tasks (extra ``antcov[ray]``).

Each task runs a contiguous block of trials (``first_trial``, ``trials``) of the same
master seed, so trial ``i`` draws from the same streams wherever it runs; the blocks'
cover times are stacked in trial order and summarised once, which gives results
identical to a local run of the same seeds. :func:`experiment` does the same for every
part of an experiment: the engine assembles the blocks' outcomes into the report.
Call ``ray.init(...)`` first (or let Ray start a local cluster on first use).
"""

from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping, Sequence

from . import _native
from .results import ExperimentReport, GridResult, RunResult, SimResult

__all__ = ["experiment", "grid", "sim", "sweep"]


def _ray() -> Any:
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("antcov.distributed needs Ray: pip install 'antcov[ray]'") from e
    return ray


def _check_count(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name}: {value!r}: expected an int >= 1")
    return value


def _blocks(trials: int, chunk: int, first: int = 0) -> list[tuple[int, int]]:
    _check_count("trials", trials)
    _check_count("chunk", chunk)
    return [(i, min(chunk, trials - i)) for i in range(first, trials, chunk)]


def _run_block(kind: str, kwargs: dict[str, Any], first: int, count: int) -> dict[str, Any]:
    import antcov

    run = antcov.grid if kind == "grid" else antcov.sim
    r = run(**kwargs, first_trial=first, trials=count, threads=1)
    return {"spec": r.spec, "outcomes": r._outcomes, "wall": r.report["timing"]["wall_seconds"]}


def _merge(cls: type[RunResult], parts: Sequence[dict[str, Any]], kind: str) -> RunResult:
    """One result of the blocks of a run, in trial order: the engine joins their outcomes
    and makes the report once, as a local run of all the trials makes it."""
    wall = sum(p["wall"] for p in parts)
    native = _native.merge(kind, parts[0]["spec"], [p["outcomes"] for p in parts], wall)
    return cls._from_native(native)


def _submit(kind: str, kwargs: dict[str, Any], trials: int, chunk: int) -> list[Any]:
    ray = _ray()
    task = ray.remote(_run_block)
    return [task.remote(kind, kwargs, first, count) for first, count in _blocks(trials, chunk)]


def grid(*, trials: int = 200, chunk: int = 50, **kwargs: Any) -> GridResult:
    """:func:`antcov.grid` with its trials split into Ray tasks of ``chunk`` trials."""
    ray = _ray()
    parts = ray.get(_submit("grid", kwargs, trials, chunk))
    return _merge(GridResult, parts, "grid")  # type: ignore[return-value]


def sim(world: Any, *, trials: int = 1, chunk: int = 1, **kwargs: Any) -> SimResult:
    """:func:`antcov.sim` with its trials split into Ray tasks of ``chunk`` trials.
    ``world`` must be a name or a path (tasks load it themselves)."""
    if not isinstance(world, (str, bytes)) and not hasattr(world, "__fspath__"):
        raise TypeError("world: expected a bundled world's name or a path (a World is not sent to tasks)")
    ray = _ray()
    parts = ray.get(_submit("sim", {"world": world, **kwargs}, trials, chunk))
    return _merge(SimResult, parts, "sim")  # type: ignore[return-value]


def sweep(
    run: Callable[..., RunResult],
    parameters: Iterable[Mapping[str, Any]],
    *,
    chunk: int | None = None,
    **common: Any,
) -> list[RunResult]:
    """Runs ``run`` (:func:`antcov.grid` or :func:`antcov.sim`) once per parameter set in
    ``parameters`` (each merged over ``common``), every trial block a Ray task, all in
    flight at once; returns the results in the order of ``parameters``."""
    import antcov

    cls: type[RunResult]
    if run is antcov.grid:
        kind, cls, default_chunk = "grid", GridResult, 50
    elif run is antcov.sim:
        kind, cls, default_chunk = "sim", SimResult, 1
    else:
        raise TypeError("run: expected antcov.grid or antcov.sim")
    ray = _ray()
    jobs = []
    for p in parameters:
        kwargs = {**common, **p}
        trials = kwargs.pop("trials", _native.defaults(kind)["trials"])
        jobs.append((kwargs, _submit(kind, kwargs, trials, chunk or default_chunk)))
    out = []
    for _, refs in jobs:
        out.append(_merge(cls, ray.get(refs), kind))
    return out


# The most trials antcov.experiment takes per part (its native range).
_MAX_EXPERIMENT_TRIALS = 2**32 - 1


def _experiment_block(name: str, args: dict[str, Any], first: int, count: int) -> tuple[bytes, int]:
    from . import _native as native

    return native.experiment_block(name, first, count, threads=1, **args)


def experiment(
    name: str,
    *,
    trials: int | None = None,
    seed: int = 1,
    quick: bool = False,
    set: Mapping[str, Any] | Sequence[str] | None = None,
    chunk: int = 1,
) -> ExperimentReport:
    """:func:`antcov.experiment` with its trials as Ray tasks of ``chunk`` trial indices
    each (every part's trials of those indices, one thread per task): the same report as
    the local run with the same arguments (outside timing), which the engine assembles
    from the tasks' outcomes. An experiment that plans a part from earlier parts' results
    cannot be split and raises ValueError saying so. ``trials=None`` takes the
    experiment's own number: a first task learns how many there are."""
    names = [e["name"] for e in _native.experiments()]
    if name not in names:
        raise ValueError(f"name: unknown experiment {name!r}: expected one of {', '.join(names)}")
    if trials is not None:
        _check_count("trials", trials)
        if trials > _MAX_EXPERIMENT_TRIALS:
            raise ValueError(f"trials: {trials!r}: expected an int in 1..={_MAX_EXPERIMENT_TRIALS}")
    _check_count("chunk", chunk)
    args: dict[str, Any] = {"trials": trials, "seed": seed, "quick": quick, "set": set}
    ray = _ray()
    task = ray.remote(_experiment_block)

    def submit(needed: int, first: int) -> list[Any]:
        return [task.remote(name, args, i, count) for i, count in _blocks(needed, chunk, first)]

    covered = trials if trials is not None else chunk
    results: list[tuple[bytes, int]] = ray.get(submit(covered, 0))
    # Parts may plan more trials than ``trials`` (or, unset, than the first block): the
    # blocks then go on to the most any part plans.
    needed = max(n for _, n in results)
    if needed > covered:
        results += ray.get(submit(needed, covered))
    return _native.assemble_experiment(name, [b for b, _ in results], **args)
