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
