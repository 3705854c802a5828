"""Results of Monte Carlo runs: cover times as numpy arrays and their summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypeVar, TypedDict

import numpy as np

from . import _native


R = TypeVar("R", bound="RunResult")


def without_timing(report: dict[str, Any]) -> dict[str, Any]:
    """``report`` without what differs between two runs of the same inputs: ``timing``
    (wall-clock figures) and ``antcov_version``."""
    return {k: v for k, v in report.items() if k not in ("timing", "antcov_version")}


@dataclass(frozen=True)
class RunResult:
    """Trials of one run.

    ``report`` is the dict ``antcov grid --json`` or ``antcov sim --json`` prints for the
    same inputs (the engine makes both), ``timing`` included. ``cover_times`` is a float64
    array of shape ``(trials, coverages)``: row ``i`` is trial ``first_trial + i``,
    column ``j`` coverage ``j + 1``, NaN where the trial did not complete that coverage.
    ``spec`` is every input of the run, defaults filled in.
    """

    cover_times: np.ndarray
    report: dict[str, Any]
    spec: dict[str, Any]
    _outcomes: str = field(default="[]", repr=False, compare=False)

    @property
    def trials(self) -> int:
        """Number of trials."""
        return int(self.cover_times.shape[0])

    @property
    def coverages(self) -> list[dict[str, Any]]:
        """The per-coverage summary, as ``report["coverages"]``: ``index``, ``n``,
        ``not_completed``, ``mean``, ``std``, ``median``, ``ci95`` (None where no trial
        completed a coverage)."""
        return list(self.report["coverages"])

    def summary(self) -> list[dict[str, Any]]:
        """The per-coverage summary (the same as ``coverages``)."""
        return self.coverages

    @classmethod
    def _from_native(cls: type[R], native: dict[str, Any]) -> R:
        native = dict(native)
        extra = {k: native.pop(k) for k in cls._extra_fields() if k in native}
        return cls(
            cover_times=native["cover_times"],
            report=native["report"],
            spec=native["spec"],
            _outcomes=native["outcomes"],
            **extra,
        )

    @classmethod
    def _extra_fields(cls) -> tuple[str, ...]:
        return ()


@dataclass(frozen=True)
class GridResult(RunResult):
    """Trials of an ant coverage rule on a grid; cover times in rounds."""


@dataclass(frozen=True)
class SimResult(RunResult):
    """Trials of the simulated robots in a world; cover times in simulated seconds.

    ``covered_fraction[i]`` is trial ``i``'s covered fraction of the coverage in progress
    every ``report["sample_every"]`` seconds from 0; ``stop[i]`` says why it ended
    (``time_cap``, ``coverages``).
    """

    covered_fraction: list[np.ndarray] = field(default_factory=list)
    stop: list[str] = field(default_factory=list)

    @classmethod
    def _extra_fields(cls) -> tuple[str, ...]:
        return ("covered_fraction", "stop")


def summarize(cover_times: np.ndarray, coverages: int | None = None) -> list[dict[str, Any]]:
    """The CLI's per-coverage summary of a ``(trials, coverages)`` cover-time array."""
    array = np.ascontiguousarray(cover_times, dtype=np.float64)
    if array.ndim != 2:
        raise ValueError(f"cover_times: {array.ndim}-D array: expected 2-D (trials, coverages)")
    return _native.summarize(array, coverages)


class _ExperimentReportFields(TypedDict):
    schema: int
    experiment: str
    title: str
    source: str
    claim: str
    settings: dict[str, Any]
    parameters: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    checks: list[dict[str, Any]]
    series: list[dict[str, Any]]
    figure: dict[str, Any]
    complete: bool
    missing: list[str]
    notes: list[str]


class ExperimentReport(_ExperimentReportFields, total=False):
    """The report of :func:`antcov.experiment`, the JSON ``antcov experiment NAME``
    writes to ``NAME.json``: schema version, name, title, where the claim is in the
    paper and what it says, settings (seed, trials, quick), every parameter with its
    value and reason, rows of paper value against measured value with 95 % CIs, checks
    of each claim's direction, the plotted series and how to draw them, whether every
    planned trial ran and what is missing if not, notes, and for some experiments
    typed ``findings``."""

    findings: dict[str, Any]
