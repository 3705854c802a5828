"""Results of Monte Carlo runs: cover times as numpy arrays and their summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypeVar, TypedDict

import numpy as np

from . import _native


R = TypeVar("R", bound="RunResult")


@dataclass(frozen=True)
class RunResult:
    """Trials of one run.

    ``cover_times`` is a float64 array of shape ``(trials, coverages)``: row ``i`` is
    trial ``first_trial + i``, column ``j`` coverage ``j + 1``, NaN where the trial did
    not complete that coverage. ``coverages`` is the per-coverage summary exactly as the
    CLI's ``--json`` prints it (``index``, ``n``, ``not_completed``, ``mean``, ``std``,
    ``median``, ``ci95``; None where no trial completed a coverage). ``info`` holds the
    rest of the report.
    """

    cover_times: np.ndarray
    coverages: list[dict[str, Any]]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def trials(self) -> int:
        """Number of trials."""
        return int(self.cover_times.shape[0])

    def summary(self) -> list[dict[str, Any]]:
        """The per-coverage summary (the same as ``coverages``)."""
        return self.coverages

    @classmethod
    def _from_native(cls: type[R], report: dict[str, Any]) -> R:
        report = dict(report)
        cover_times = report.pop("cover_times")
        coverages = report.pop("coverages")
        return cls(cover_times=cover_times, coverages=coverages, info=report)


class GridResult(RunResult):
    """Trials of an ant coverage rule on a grid; cover times in rounds."""


class SimResult(RunResult):
    """Trials of the simulated robots in a world; cover times in simulated seconds."""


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
