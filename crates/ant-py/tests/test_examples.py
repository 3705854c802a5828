"""The examples run as scripts."""

from __future__ import annotations

import subprocess
import sys

from conftest import EXAMPLES


def test_plot_example_writes_a_png(tmp_path) -> None:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / "plot_cover_times.py"), str(tmp_path)],
        check=True, capture_output=True, text=True,
    )
    png = tmp_path / "cover_times.png"
    assert out.stdout.strip() == str(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pebbles_example_reports_identical_runs() -> None:
    out = subprocess.run([sys.executable, str(EXAMPLES / "pebbles.py")], check=True, capture_output=True, text=True)
    assert "identical" in out.stdout and "DIFFERENT" not in out.stdout


def test_random_rollout_prints_its_throughput() -> None:
    out = subprocess.run([sys.executable, str(EXAMPLES / "random_rollout.py"), "4", "350"],
                         check=True, capture_output=True, text=True)
    assert "robot-control-steps/s" in out.stdout and "episodes ended" in out.stdout


def test_pebbles_baseline_covers_more_than_a_random_policy() -> None:
    out = subprocess.run([sys.executable, str(EXAMPLES / "pebbles_baseline.py"), "2", "400"],
                         check=True, capture_output=True, text=True)
    lines = {line.split(":")[0].strip(): line for line in out.stdout.splitlines()}
    assert set(lines) == {"pebbles", "random"}, out.stdout

    def mean_return(line: str) -> float:
        return float(line.split("mean return ")[1].split(" ")[0])

    assert mean_return(lines["pebbles"]) > mean_return(lines["random"]), out.stdout
