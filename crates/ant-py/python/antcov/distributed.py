"""Trials and parameter sweeps as Ray tasks (extra ``antcov[ray]``).

Each task runs a contiguous block of trials (``first_trial``, ``trials``) of the same
master seed, so trial ``i`` draws from the same streams wherever it runs; the blocks'
cover times are stacked in trial order and summarised once, which gives results
identical to a local run of the same seeds. Call ``ray.init(...)`` first (or let Ray
start a local cluster on first use).
"""

from __future__ import annotations

from typing import Any, Callable, Iterable, Mapping, Sequence

from . import _native
from .results import GridResult, RunResult, SimResult

__all__ = ["grid", "sim", "sweep"]


def _ray() -> Any:
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("antcov.distributed needs Ray: pip install 'antcov[ray]'") from e
    return ray


def _blocks(trials: int, chunk: int) -> list[tuple[int, int]]:
    if not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials: {trials!r}: expected an int >= 1")
    if not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk: {chunk!r}: expected an int >= 1")
    return [(first, min(chunk, trials - first)) for first in range(0, trials, chunk)]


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
