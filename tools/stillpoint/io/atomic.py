"""Outputs that appear complete or not at all."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from stillpoint.errors import StillpointError

FILE_MODE = 0o666  # before the umask, as open() creates files
FOLDER_MODE = 0o777  # before the umask, as mkdir() creates folders


def _with_umask(mode: int) -> int:
    """`mode` less the process's umask: what a plain open()/mkdir() would have made (tempfile's
    own 0600/0700 would leave reports unreadable to anyone else)."""
    umask = os.umask(0)
    os.umask(umask)
    return mode & ~umask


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
    work.chmod(_with_umask(FOLDER_MODE))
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
        os.chmod(temporary, _with_umask(FILE_MODE))
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
