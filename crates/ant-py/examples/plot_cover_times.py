"""Cover times of node counting and modified node counting on a grid, plotted.

A notebook-style script: run trials, look at the arrays, plot the mean cover time of
each coverage with its 95 % interval. Writes ``cover_times.png`` to the directory given
as the first argument (default: a new temporary directory) and prints its path.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import antcov  # noqa: E402


def main(out_dir: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    for rule in ("node-counting", "modified-node-counting"):
        r = antcov.grid(rule=rule, size=(15, 15), coverages=8, trials=100, seed=2)
        # cover_times: (trials, coverages), NaN where a trial did not finish a coverage.
        mean = np.nanmean(r.cover_times, axis=0)
        low = np.array([c["ci95"][0] for c in r.coverages])
        high = np.array([c["ci95"][1] for c in r.coverages])
        x = np.arange(1, r.cover_times.shape[1] + 1)
        ax.plot(x, mean, marker="o", label=rule)
        ax.fill_between(x, low, high, alpha=0.3)
    ax.set_xlabel("coverage")
    ax.set_ylabel("cover time (rounds)")
    ax.set_title("15 x 15 grid, 100 trials")
    ax.legend()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "cover_times.png"
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="antcov-"))
    print(main(target))
