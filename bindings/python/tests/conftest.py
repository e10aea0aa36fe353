"""Shared fixtures of the Python package's tests: the repository, the `tread` binary the suite
built (for the command-line parity tests) and the shipped policy cards."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


def _missing(what: str) -> None:
    """A missing prerequisite fails in CI (where `scripts/test` provides it) and skips with the
    reason elsewhere."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"{what} is missing; scripts/test provides it")
    pytest.skip(f"{what} is missing (scripts/test builds it)")


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def tread_bin() -> Path:
    """The command line, built by `scripts/test` (`TREAD_BIN` overrides it)."""
    p = Path(os.environ.get("TREAD_BIN", REPO / "target" / "debug" / "tread"))
    if not p.is_file():
        _missing(f"the tread binary ({p})")
    return p


@pytest.fixture(scope="session")
def rerun_cli() -> Path:
    """The rerun CLI of the venv (`TREAD_RERUN`), to compare recordings."""
    p = os.environ.get("TREAD_RERUN") or shutil.which("rerun")
    if not p or not Path(p).is_file():
        _missing("the rerun CLI (scripts/bootstrap installs rerun-sdk)")
    return Path(p)


@pytest.fixture(scope="session")
def policies(repo: Path) -> Path:
    return repo / "training" / "policies"
