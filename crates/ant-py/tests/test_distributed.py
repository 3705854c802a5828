"""antcov.distributed on a real local Ray: the same results as a local run."""

from __future__ import annotations

import signal

import numpy as np
import pytest

import antcov
from conftest import require

ray = require("ray")


@pytest.fixture(scope="module")
def local_ray():
    # Ray installs its own SIGINT handler in the driver; later tests need Python's.
    handler = signal.getsignal(signal.SIGINT)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()
    signal.signal(signal.SIGINT, handler)


def test_a_sweep_on_ray_equals_the_local_runs(local_ray) -> None:
    from antcov import distributed

    params = [{"rule": "node-counting"}, {"rule": "modified-node-counting", "k": 30}]
    common = {"size": (9, 9), "coverages": 4, "trials": 23, "seed": 6}
    remote = distributed.sweep(antcov.grid, params, chunk=5, **common)
    for p, r in zip(params, remote):
        local = antcov.grid(**common, **p)
        np.testing.assert_array_equal(r.cover_times, local.cover_times)
        assert r.coverages == local.coverages
        assert antcov.without_timing(r.report) == antcov.without_timing(local.report)


def test_sim_trials_on_ray_equal_the_local_run(local_ray) -> None:
    from antcov import distributed

    remote = distributed.sim("arena-2x2.5", trials=4, chunk=1, coverages=2, seed=3)
    local = antcov.sim("arena-2x2.5", trials=4, coverages=2, seed=3)
    np.testing.assert_array_equal(remote.cover_times, local.cover_times)
    assert remote.coverages == local.coverages
    assert antcov.without_timing(remote.report) == antcov.without_timing(local.report)
    assert remote.stop == local.stop
    for a, b in zip(remote.covered_fraction, local.covered_fraction):
        np.testing.assert_array_equal(a, b)


def test_grid_trials_on_ray_equal_the_local_run(local_ray) -> None:
    from antcov import distributed

    args = {"rule": "lrta", "size": (8, 8), "coverages": 3, "seed": 4}
    remote = distributed.grid(trials=11, chunk=4, **args)
    local = antcov.grid(trials=11, **args)
    np.testing.assert_array_equal(remote.cover_times, local.cover_times)
    assert remote.coverages == local.coverages
    assert antcov.without_timing(remote.report) == antcov.without_timing(local.report)
    assert remote.report["timing"]["robot_steps"] == local.report["timing"]["robot_steps"]
    with pytest.raises(ValueError, match="chunk"):
        distributed.grid(trials=3, chunk=0, **args)


def test_an_experiment_on_ray_equals_the_local_report(local_ray) -> None:
    from antcov import distributed

    args = {"trials": 3, "seed": 5, "quick": True}
    for name, chunk in [("kidnap", 2), ("node-counting", 1)]:
        remote = distributed.experiment(name, chunk=chunk, **args)
        local = antcov.experiment(name, **args)
        assert antcov.without_timing(remote) == antcov.without_timing(local), name
        assert remote["settings"] == local["settings"]
    # Settings reach every task; the experiment's own trial count is found by a first task.
    set_ = {"robot.track_slip": 0.15}
    remote = distributed.experiment("faint-pen", quick=True, seed=2, set=set_, chunk=3)
    local = antcov.experiment("faint-pen", quick=True, seed=2, set=set_)
    assert antcov.without_timing(remote) == antcov.without_timing(local)


def test_bad_distributed_experiment_arguments(local_ray) -> None:
    from antcov import distributed

    with pytest.raises(ValueError, match="chunk: 0: expected an int >= 1"):
        distributed.experiment("kidnap", trials=2, chunk=0)
    with pytest.raises(ValueError, match="trials: 0: expected an int >= 1"):
        distributed.experiment("kidnap", trials=0)
    with pytest.raises(ValueError, match="trials: True"):
        distributed.experiment("kidnap", trials=True)
    with pytest.raises(ValueError, match="unknown experiment 'nope': expected one of regular, "):
        distributed.experiment("nope")
    # Its k curve is planned from what the slips measured: refused, not a wrong report.
    with pytest.raises(ValueError, match="saturation-sensitivity cannot be split into blocks"):
        distributed.experiment("saturation-sensitivity", trials=1, quick=True, chunk=1)
