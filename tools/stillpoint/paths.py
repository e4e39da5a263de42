"""Where the repository, the SLAM binary and the shared data/models are found."""

from __future__ import annotations

import os
from pathlib import Path

from stillpoint.errors import StillpointError

#: Environment variables that override the defaults below.
BINARY_ENV = "STILLPOINT_SLAM"
SHARED_ENV = "STILLPOINT_SHARED"
BUILD_ENV = "STILLPOINT_BUILD_DIR"


def repo_root() -> Path:
    """The repository checkout this package was installed from (editable install)."""
    return Path(__file__).resolve().parents[2]


def build_dir() -> Path:
    return Path(os.environ.get(BUILD_ENV, repo_root() / "build"))


def segment_binary(required: bool = True) -> Path | None:
    """The `stillpoint-segment` executable, beside stillpoint-slam."""
    slam = slam_binary(required)
    if slam is None:
        return None
    candidate = slam.with_name("stillpoint-segment")
    if candidate.is_file() and os.access(candidate, os.X_OK):
        return candidate
    if required:
        raise StillpointError(f"stillpoint-segment was not found at {candidate}; build it (tools/setup.sh)")
    return None


def slam_binary(required: bool = True) -> Path | None:
    """The `stillpoint-slam` executable: $STILLPOINT_SLAM, else build/bin/stillpoint-slam."""
    candidate = Path(os.environ.get(BINARY_ENV, build_dir() / "bin" / "stillpoint-slam"))
    if candidate.is_file() and os.access(candidate, os.X_OK):
        return candidate
    if required:
        raise StillpointError(
            f"the SLAM binary was not found at {candidate}; build it with tools/setup.sh "
            f"or point ${BINARY_ENV} at it"
        )
    return None


def shared_dir() -> Path | None:
    """The shared data/model folder: $STILLPOINT_SHARED, else ../shared beside the repository."""
    candidate = Path(os.environ.get(SHARED_ENV, repo_root().parent / "shared"))
    return candidate if candidate.is_dir() else None
