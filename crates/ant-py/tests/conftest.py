"""Shared fixtures: the CLI binary the results are compared with, and the optional
test dependencies."""

from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The ``antcov`` binary: $ANTCOV_BIN, or the workspace's release or debug build."""
    env = os.environ.get("ANTCOV_BIN")
    candidates = [Path(env)] if env else [ROOT / "target/release/antcov", ROOT / "target/debug/antcov"]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(f"no antcov binary at {candidates}: build it with cargo build -p antcov (scripts/test-python does)")


def run_cli(cli: Path, *args: str) -> dict:
    out = subprocess.run([str(cli), *args, "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def require(module: str) -> ModuleType:
    """``module`` imported. Without it the test is skipped, except under
    ``ANTCOV_TEST_EXTRAS=1`` (scripts/test-python sets it), where it fails: there every
    extra is installed and a skip would hide a test that did not run."""
    if os.environ.get("ANTCOV_TEST_EXTRAS") == "1":
        return importlib.import_module(module)
    return pytest.importorskip(module)


@pytest.fixture()
def python_sigint() -> Iterator[None]:
    """Python's own SIGINT handler (raising KeyboardInterrupt) for the test."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def rounds_beside(call: Callable[[], object]) -> int:
    """How many rounds a Python loop on another thread makes while ``call()`` runs: many
    only if ``call`` releases the GIL."""
    rounds = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal rounds
        while not stop.is_set():
            rounds += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        call()
    finally:
        stop.set()
        t.join()
    return rounds
