"""Outputs that appear complete or not at all."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from stillpoint.errors import StillpointError


@contextlib.contextmanager
def atomic_directory(target: Path) -> Iterator[Path]:
    """Yields a fresh temporary folder beside `target`; on success it replaces `target`, on error it
    is removed, so an interrupted run never leaves a folder that looks finished."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    try:
        yield work
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    if target.exists():
        shutil.rmtree(target)
    os.replace(work, target)


def refuse_to_replace(target: Path, force: bool, hint: str = "") -> None:
    """An existing, non-empty `target` is replaced only when asked (`force`): never silently, and
    never as a mix of old and new files (atomic_directory replaces the folder whole)."""
    target = Path(target)
    if force or not target.exists() or (target.is_dir() and not any(target.iterdir())):
        return
    raise StillpointError(f"{target} already exists; --force replaces it whole{hint}")


def write_text_atomically(path: Path, text: str) -> None:
    """Writes `path` through a temporary file in the same folder and renames it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
