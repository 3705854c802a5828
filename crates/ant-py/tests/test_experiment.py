"""antcov.experiment: the paper's experiments, the same report as the CLI writes."""

from __future__ import annotations

import json
import subprocess

import pytest

import antcov


def test_experiments_are_listed() -> None:
    names = [e["name"] for e in antcov.experiments()]
    assert names[0] == "regular" and "kidnap" in names
    assert all(e["claim"] and e["source"] for e in antcov.experiments())


def test_regular_quick_equals_the_cli_report(cli, tmp_path) -> None:
    report = antcov.experiment("regular", trials=2, seed=3, quick=True)
    subprocess.run(
        [str(cli), "experiment", "regular", "--trials", "2", "--seed", "3", "--quick", "--out", str(tmp_path)],
        check=True, capture_output=True, text=True,
    )
    written = json.loads((tmp_path / "regular.json").read_text())
    assert report == written
    assert report["experiment"] == "regular" and report["complete"] is True
    assert report["settings"]["trials"] == 2 and report["settings"]["seed"] == 3
    assert report["rows"] and report["checks"]


def test_bad_experiment_arguments() -> None:
    with pytest.raises(ValueError, match="unknown experiment"):
        antcov.experiment("nope")
    with pytest.raises(ValueError, match="trials"):
        antcov.experiment("regular", trials=0)
    with pytest.raises(antcov.WorldError):
        antcov.experiment("regular", quick=True, trials=1, set={"robot.track_slipp": 1})
    # node-counting runs the grid model and loads no world: a setting would change nothing.
    with pytest.raises(ValueError, match="set: robot.track_slip=0.1: experiment node-counting runs the grid model"):
        antcov.experiment("node-counting", quick=True, set={"robot.track_slip": 0.1})


def test_calibrate_equals_the_cli_fit(cli, tmp_path) -> None:
    subprocess.run([str(cli), "experiment", "saturation", "--quick", "--out", str(tmp_path)],
                   check=True, capture_output=True)
    report = tmp_path / "saturation.json"
    fit = antcov.calibrate(report, trials=6, seed=3)
    out = subprocess.run([str(cli), "calibrate", "--from", str(report), "--trials", "6", "--seed", "3", "--json"],
                         check=True, capture_output=True, text=True)
    assert fit == json.loads(out.stdout)
    # The k grid is walked from 2 until a k's peak index passes the physics target's upper
    # bound: every k before the last is below it, the last above it (or the grid ran out).
    ks, peaks = zip(*fit["curve"])
    assert ks[0] == 2 and list(ks) == sorted(ks)
    goal = max(fit["target"]["ci95"][1], fit["target"]["value"])
    assert all(p <= goal for p in peaks[:-1]) and (peaks[-1] > goal or len(ks) == 15), fit["curve"]
    with pytest.raises(ValueError, match="path: .*not a report"):
        bad = tmp_path / "bad.json"
        bad.write_text("[]")
        antcov.calibrate(bad)
    with pytest.raises(ValueError, match="trials"):
        antcov.calibrate(report, trials=1)
