"""Shared fixtures: paths to the repository, the built binary and the shared data."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from stillpoint.paths import repo_root, shared_dir, slam_binary

ROOT = repo_root()


@pytest.fixture(scope="session")
def binary() -> Path:
    found = slam_binary(required=False)
    if found is None:
        pytest.fail("build/bin/stillpoint-slam is missing: tools/test.sh builds it before pytest runs")
    return found


@pytest.fixture(scope="session")
def shared_datasets() -> Path:
    root = shared_dir()
    if root is None or not (root / "datasets").is_dir():
        pytest.skip("real sequences not found: ../shared/datasets (or $STILLPOINT_SHARED) is absent")
    return root / "datasets"


def run_binary(binary: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), *args], capture_output=True, text=True, check=False, cwd=ROOT)
