"""Shared fixtures: the workspace, and the command line (`xtask`) the bindings are held to."""

from __future__ import annotations

import functools
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "crates" / "plants" / "tests" / "data"


@functools.cache
def _xtask() -> Path:
    given = os.environ.get("FQI_XTASK")
    if given:
        return Path(given)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    built = target / "debug" / "xtask"
    if not built.exists():
        subprocess.run(["cargo", "build", "-p", "xtask"], cwd=ROOT, check=True)
    return built


@pytest.fixture(scope="module")
def xtask() -> Path:
    """The built xtask binary: $FQI_XTASK, else the workspace's target/debug/xtask (what
    `cargo test --workspace` builds), else built with `cargo build -p xtask`; looked up once
    per test process."""
    return _xtask()
