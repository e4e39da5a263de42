"""Resumable, checked downloads and safe archive extraction.

A download goes to `NAME.part` beside its target and is renamed only when complete and checked:
an interrupted transfer resumes from the bytes it has (HTTP Range; a server that ignores the range
starts over), within one call up to `retries` times and across calls (run the same command again).
The size is checked against the server's Content-Length, the SHA-256 against the catalogue's or the
registry's value; a mismatch removes the file. Archives (.tgz/.tar.gz/.tar/.zip) are extracted into
a temporary folder beside the output, with no member allowed outside it, and renamed when complete.
"""

from __future__ import annotations

import hashlib
import http.client
import shutil
import tarfile
import time
import urllib.error
import urllib.request
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from stillpoint.errors import StillpointError
from stillpoint.io.atomic import atomic_directory

CHUNK_BYTES = 1 << 20
DEFAULT_TIMEOUT_S = 60.0
DEFAULT_RETRIES = 3
RETRY_DELAY_S = 2.0  # times the attempt number
USER_AGENT = "stillpoint-dataset-get"
DATASET_MARKERS = ("rgb.txt", "mav0", "dataset.yaml", "times.txt")  # a folder that is a dataset root


@dataclass
class Downloaded:
    path: Path
    size: int
    sha256: str
    resumed_from: int  # bytes already there when this call started (0: a fresh download)


class TransferInterruptedError(StillpointError):
    pass


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with Path(path).open("rb") as stream:
        while block := stream.read(CHUNK_BYTES):
            digest.update(block)
    return digest.hexdigest()


def _open(url: str, offset: int, timeout: float):
    headers = {"User-Agent": USER_AGENT}
    if offset:
        headers["Range"] = f"bytes={offset}-"
    try:
        return urllib.request.urlopen(urllib.request.Request(url, headers=headers), timeout=timeout)
    except urllib.error.HTTPError as error:
        if error.code == 416 and offset:  # the partial file is not a prefix of what is served now
            return None
        raise StillpointError(f"{url}: the server answered HTTP {error.code} {error.reason}") from None
    except (urllib.error.URLError, OSError) as error:
        reason = getattr(error, "reason", error)
        raise TransferInterruptedError(f"{url}: cannot connect ({reason})") from None


def _transfer(url: str, part: Path, timeout: float, progress: Callable[[int], object] | None) -> int:
    """Appends what the server sends to `part` (resuming from its size); returns the total size."""
    offset = part.stat().st_size if part.exists() else 0
    response = _open(url, offset, timeout)
    if response is None:
        part.unlink()
        offset = 0
        response = _open(url, 0, timeout)
    with response:
        if offset and response.status != 206:  # the server ignored the range: start over
            offset = 0
        length = response.headers.get("Content-Length")
        total = offset + int(length) if length is not None else 0
        if progress:
            progress(offset)
        received = offset
        with part.open("ab" if offset else "wb") as stream:
            try:
                while block := response.read(CHUNK_BYTES):
                    stream.write(block)
                    received += len(block)
                    if progress:
                        progress(len(block))
            except (OSError, http.client.HTTPException) as error:
                raise TransferInterruptedError(
                    f"{url}: the transfer stopped at {received} of {total or '?'} bytes ({error})"
                ) from None
    if total and received != total:
        raise TransferInterruptedError(f"{url}: the transfer stopped at {received} of {total} bytes")
    return received


def download(
    url: str,
    target: Path,
    sha256: str = "",
    size: int = 0,
    retries: int = DEFAULT_RETRIES,
    retry_delay_s: float = RETRY_DELAY_S,
    timeout: float = DEFAULT_TIMEOUT_S,
    progress: Callable[[int], object] | None = None,
) -> Downloaded:
    """`url` to `target`, resumable, then checked against `size` and `sha256` when given."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    part = target.with_name(target.name + ".part")
    resumed_from = part.stat().st_size if part.exists() else 0
    for attempt in range(retries + 1):
        try:
            received = _transfer(url, part, timeout, progress)
            break
        except TransferInterruptedError as error:
            if attempt == retries:
                kept = part.stat().st_size if part.exists() else 0
                if kept == 0:
                    part.unlink(missing_ok=True)
                    raise
                raise TransferInterruptedError(
                    f"{error}; the {kept} bytes received are kept in {part}: "
                    "run the same command again to resume"
                ) from None
            time.sleep(retry_delay_s * (attempt + 1))
    if size and received != size:
        part.unlink()
        raise StillpointError(
            f"{url}: {received} bytes received, {size} expected; the downloaded file was removed"
        )
    digest = sha256_of(part)
    if sha256 and digest != sha256.lower():
        part.unlink()
        raise StillpointError(
            f"{url}: SHA-256 {digest} does not match the expected {sha256}; the downloaded file was removed"
        )
    part.replace(target)
    return Downloaded(target, received, digest, resumed_from)


def _safe_members(names: list[str], archive: Path) -> None:
    for name in names:
        parts = Path(name).parts
        if Path(name).is_absolute() or ".." in parts:
            raise StillpointError(f"{archive}: member {name!r} would be written outside the output folder")


def extract(archive: Path, out: Path) -> Path:
    """Extracts `archive` into the folder `out` (whole or not at all); returns `out`."""
    archive = Path(archive)
    with atomic_directory(out) as folder:
        try:
            if zipfile.is_zipfile(archive):
                with zipfile.ZipFile(archive) as bundle:
                    _safe_members(bundle.namelist(), archive)
                    bundle.extractall(folder)
            elif tarfile.is_tarfile(archive):
                with tarfile.open(archive) as bundle:
                    _safe_members(bundle.getnames(), archive)
                    bundle.extractall(folder, filter="data")
            else:
                raise StillpointError(f"{archive}: not a zip or tar archive")
        except (zipfile.BadZipFile, tarfile.TarError, EOFError, OSError) as error:
            raise StillpointError(f"{archive}: the archive is damaged ({error})") from None
        shutil.rmtree(folder / "__MACOSX", ignore_errors=True)
    return Path(out)


def dataset_root(folder: Path, inside: str = "") -> Path:
    """The dataset folder in an extracted archive: `inside` when given, else the folder itself when
    it is one, else its single top-level folder."""
    folder = Path(folder)
    if inside:
        root = folder / inside
        if not root.is_dir():
            raise StillpointError(f"{folder}: the archive has no {inside}/")
        return root
    if any((folder / marker).exists() for marker in DATASET_MARKERS):
        return folder
    children = [child for child in folder.iterdir() if not child.name.startswith(".")]
    return children[0] if len(children) == 1 and children[0].is_dir() else folder
