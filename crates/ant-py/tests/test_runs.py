"""grid() and sim(): shapes, NaN, the CLI's summary, argument errors, determinism."""

from __future__ import annotations

import _thread
import math
import threading
import time

import numpy as np
import pytest

import antcov
from conftest import rounds_beside, run_cli


def same(a: object, b: object) -> bool:
    """Equal, with NaN equal to None (JSON has no NaN) and floats compared exactly."""
    if isinstance(a, float) and math.isnan(a):
        return b is None or (isinstance(b, float) and math.isnan(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return a == b


def test_grid_cover_times_shape_and_dtype() -> None:
    r = antcov.grid(rule="node-counting", size=(15, 15), coverages=3, trials=50, seed=2)
    assert r.cover_times.dtype == np.float64
    assert r.cover_times.shape == (50, 3)
    assert not np.isnan(r.cover_times).any()
    assert (r.cover_times > 0).all()


def test_grid_marks_uncompleted_coverages_nan() -> None:
    r = antcov.grid(rule="random-walk", size=(30, 30), coverages=2, trials=4, seed=3, max_steps=900)
    assert np.isnan(r.cover_times).all()
    assert r.report["trials_hitting_step_cap"] == 4
    assert all(c["n"] == 0 and c["not_completed"] == 4 and c["mean"] is None for c in r.coverages)


GRID_CASES = [
    (dict(rule="node-counting", size=(15, 15), coverages=3, trials=50, seed=2),
     ["--rule", "node-counting", "--size", "15x15", "--coverages", "3", "--trials", "50", "--seed", "2"]),
    (dict(rule="modified-node-counting", size=(8, 6), robots=3, markings="private", connectivity=8,
          start="random", k=20, coverages=4, trials=30, seed=9),
     ["--rule", "modified-node-counting", "--size", "8x6", "--robots", "3", "--markings", "private",
      "--connectivity", "8", "--start", "random", "--k", "20", "--coverages", "4", "--trials", "30", "--seed", "9"]),
    (dict(rule="random-walk", size=(6, 6), coverages=5, trials=20, seed=3, start="2,4"),
     ["--rule", "random-walk", "--size", "6x6", "--coverages", "5", "--trials", "20", "--seed", "3", "--start", "2,4"]),
    (dict(rule="lrta", size=(9, 5), coverages=6, trials=15, first_trial=7, threads=1),
     ["--rule", "lrta", "--size", "9x5", "--coverages", "6", "--trials", "15", "--first-trial", "7", "--threads", "1"]),
    (dict(rule="edge-counting", size=(7, 7), robots=2, coverages=10, trials=10, max_steps=400),
     ["--rule", "edge-counting", "--size", "7x7", "--robots", "2", "--coverages", "10", "--trials", "10",
      "--max-steps", "400"]),
    (dict(rule="vertex-ant-walk", size=(5, 8), coverages=7, trials=12, seed=11),
     ["--rule", "vertex-ant-walk", "--size", "5x8", "--coverages", "7", "--trials", "12", "--seed", "11"]),
]

SIM_CASES = [
    (dict(robots=1, coverages=3, trials=4, seed=2),
     ["--robots", "1", "--coverages", "3", "--trials", "4", "--seed", "2"]),
    (dict(duration=60.0, trials=2, robots=3, trails="private", sample_every=2.0),
     ["--duration", "60", "--trials", "2", "--robots", "3", "--trails", "private", "--sample-every", "2"]),
    (dict(duration=80.0, trials=2, controller="no-trails", set={"robot.track_slip": 0.1}),
     ["--duration", "80", "--trials", "2", "--controller", "no-trails", "--set", "robot.track_slip=0.1"]),
    (dict(duration=50.0, trials=3, first_trial=2, seed=5, set=["run.trails=private"]),
     ["--duration", "50", "--trials", "3", "--first-trial", "2", "--seed", "5", "--set", "run.trails=private"]),
]


def test_there_are_at_least_ten_compared_input_sets() -> None:
    assert len(GRID_CASES) + len(SIM_CASES) >= 10


@pytest.mark.parametrize("kwargs, flags", GRID_CASES)
def test_the_grid_report_is_the_cli_json(cli, kwargs, flags) -> None:
    r = antcov.grid(**kwargs)
    report = run_cli(cli, "grid", *flags)
    assert same(antcov.without_timing(r.report), antcov.without_timing(report))
    assert r.report["timing"].keys() == report["timing"].keys()
    assert same(antcov.summarize(r.cover_times), report["coverages"])
    assert r.cover_times.shape == (kwargs["trials"], kwargs["coverages"])


@pytest.mark.parametrize("kwargs, flags", SIM_CASES)
def test_the_sim_report_is_the_cli_json(cli, kwargs, flags) -> None:
    r = antcov.sim("arena-2x2.5", **kwargs)
    report = run_cli(cli, "sim", "arena-2x2.5", *flags)
    assert same(antcov.without_timing(r.report), antcov.without_timing(report))
    assert len(r.covered_fraction) == len(r.stop) == kwargs["trials"]


def test_grid_defaults_are_the_cli_defaults(cli) -> None:
    r = antcov.grid(trials=20)
    report = run_cli(cli, "grid", "--trials", "20")
    assert same(antcov.without_timing(r.report), antcov.without_timing(report))


@pytest.mark.parametrize("run, kind", [(antcov.grid, "grid"), (antcov.sim, "sim")])
def test_the_keyword_defaults_are_the_engine_specs(run, kind) -> None:
    import inspect

    spec = antcov._native.defaults(kind)
    for name, p in inspect.signature(run).parameters.items():
        if name in spec and p.default is not inspect.Parameter.empty:
            want = tuple(spec[name]) if name == "size" else spec[name]
            # None for a list keyword means the spec's empty list.
            assert p.default == want or (p.default is None and want == []), name


def test_sim_with_settings_names_them_in_the_report(cli) -> None:
    r = antcov.sim("arena-2x2.5", coverages=1, trials=3, seed=4, duration=400.0,
                   set={"robot.track_slip": 0.1, "run.trails": "private"}, controller="no-trails")
    assert r.report["trails"] == "private" and r.report["controller"] == "no-trails"
    assert r.report["set"] == ["robot.track_slip=0.1", 'run.trails="private"']


def test_results_do_not_depend_on_threads_or_blocks() -> None:
    one = antcov.grid(rule="lrta", size=(10, 10), coverages=3, trials=12, seed=5, threads=1)
    many = antcov.grid(rule="lrta", size=(10, 10), coverages=3, trials=12, seed=5, threads=2)
    np.testing.assert_array_equal(one.cover_times, many.cover_times)
    parts = [antcov.grid(rule="lrta", size=(10, 10), coverages=3, trials=4, seed=5, first_trial=f) for f in (0, 4, 8)]
    np.testing.assert_array_equal(np.vstack([p.cover_times for p in parts]), one.cover_times)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(rule="nope"), "rule"),
        (dict(size=(0, 5)), "size"),
        (dict(size=(5, 100_000)), "size"),
        (dict(trials=0), "trials"),
        (dict(trials=-1), "trials"),
        (dict(coverages=0), "coverages"),
        (dict(connectivity=6), "connectivity"),
        (dict(markings="both"), "markings"),
        (dict(start="middle"), "start"),
        (dict(seed=-3), "seed"),
        (dict(robots=0), "robots"),
        (dict(k=0), "k"),
        (dict(threads=-1), "threads"),
        (dict(max_steps=0), "max_steps"),
    ],
)
def test_bad_grid_arguments_name_the_argument_and_what_is_valid(kwargs, name) -> None:
    with pytest.raises(ValueError, match=rf"^{name}: .*expected "):
        antcov.grid(**{"trials": 2, "coverages": 1, **kwargs})


def test_bad_types_raise_type_error() -> None:
    with pytest.raises(TypeError, match="size"):
        antcov.grid(size="15x15")
    with pytest.raises(TypeError, match="size"):
        antcov.grid(size=(1, 2, 3))
    with pytest.raises(TypeError):
        antcov.grid(trials="many")
    with pytest.raises(TypeError, match="world"):
        antcov.sim(3.5)


def test_bad_sim_arguments() -> None:
    with pytest.raises(antcov.WorldError, match="nowhere"):
        antcov.sim("nowhere-world")
    with pytest.raises(ValueError, match="duration"):
        antcov.sim("arena-2x2.5", duration=-1.0)
    with pytest.raises(ValueError, match="robots"):
        antcov.sim("arena-2x2.5", robots=0)
    with pytest.raises(ValueError, match="controller"):
        antcov.sim("arena-2x2.5", controller="smart")
    with pytest.raises(antcov.WorldError, match="robot.track_slipp"):
        antcov.sim("arena-2x2.5", set={"robot.track_slipp": 0.1})
    with pytest.raises(ValueError, match="sample_every"):
        antcov.sim("arena-2x2.5", sample_every=0.0)


@pytest.mark.parametrize(
    "rule, part",
    # Node counting with one robot runs batched and looks at the stop flag every 256
    # trials on this grid, LRTA* one trial at a time and after each.
    [("node-counting", 256), ("lrta", 1)],
)
def test_ctrl_c_interrupts_a_long_grid_monte_carlo(python_sigint, rule: str, part: int) -> None:
    args = dict(rule=rule, size=(15, 15), coverages=120, threads=1, seed=1)
    t = time.perf_counter()
    antcov.grid(trials=part, **args)
    between_checks = time.perf_counter() - t
    timer = threading.Timer(0.2, _thread.interrupt_main)
    t = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        antcov.grid(trials=100_000, **args)
    waited = time.perf_counter() - t
    timer.join()
    assert waited < 0.2 + 2 * between_checks + 1.0, (waited, between_checks)


def test_the_gil_is_released_during_a_grid_run() -> None:
    args = dict(rule="node-counting", size=(15, 15), coverages=120, trials=100, seed=1, threads=1)
    assert rounds_beside(lambda: antcov.grid(**args)) > 1000
