"""The package surface: version, exports, typing files, the exception tree."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import antcov
from antcov import _native
from conftest import EXAMPLES, require

ROOT = Path(__file__).resolve().parents[3]


def test_version_is_the_workspace_version() -> None:
    cargo = (ROOT / "Cargo.toml").read_text()
    m = re.search(r'\[workspace\.package\][^\[]*?version = "([^"]+)"', cargo, re.S)
    assert m is not None
    assert antcov.__version__ == m.group(1)


def test_all_names_exist() -> None:
    for name in antcov.__all__:
        assert hasattr(antcov, name), name


def test_stubs_and_marker_ship_with_the_package() -> None:
    pkg = Path(antcov.__file__).parent
    assert (pkg / "py.typed").is_file()
    stubs = (pkg / "_native.pyi").read_text()
    for name in ("class Simulation", "class World", "class Scenario", "class Controller", "def grid", "def sim"):
        assert name in stubs, name


def test_stubs_name_every_public_native_method() -> None:
    stubs = (Path(antcov.__file__).parent / "_native.pyi").read_text()
    for cls in (_native.Simulation, _native.World, _native.Scenario, _native.Controller, _native.VectorEnv):
        for attr in dir(cls):
            if not attr.startswith("_"):
                assert re.search(rf"\b{attr}\b", stubs), f"{cls.__name__}.{attr}"


def test_errors_form_one_tree() -> None:
    for e in (antcov.WorldError, antcov.ScenarioError, antcov.CommandError, antcov.SimError):
        assert issubclass(e, antcov.AntcovError)
    assert issubclass(antcov.AntcovError, Exception)


def test_docstrings() -> None:
    assert antcov.__doc__
    for obj in (antcov.grid, antcov.sim, antcov.Simulation, antcov.World, antcov.Scenario, antcov.Controller, antcov.ParallelEnv, antcov.VectorEnv):
        assert obj.__doc__, obj


@pytest.fixture(scope="module")
def mypy_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where mypy runs, so both checks share one cache outside the source tree."""
    require("mypy")
    return tmp_path_factory.mktemp("mypy")


def test_stubs_match_the_native_module(mypy_dir: Path) -> None:
    # Also type-checks the package's Python modules against the stubs.
    out = subprocess.run([sys.executable, "-m", "mypy.stubtest", "antcov"], cwd=mypy_dir, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_examples_type_check_against_the_stubs(mypy_dir: Path) -> None:
    examples = sorted(str(p) for p in EXAMPLES.glob("*.py"))
    out = subprocess.run([sys.executable, "-m", "mypy", "--strict", *examples], cwd=mypy_dir, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
