"""`stillpoint dataset get NAME --out DIR`: download, check, extract, check the layout.

The archive goes to DIR/.downloads/ (resumable there), is checked (size and SHA-256 from the
catalogue or the registry; recorded at the first download when the publisher gives none), and is
extracted into DIR/<name with '/' as '_'>; then `stillpoint-slam --dry-run` with the entry's config
must pass on the dataset folder in it. The archive is removed afterwards unless asked to keep it.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from stillpoint.download.catalogue import Entry
from stillpoint.download.fetch import (
    DEFAULT_RETRIES,
    RETRY_DELAY_S,
    dataset_root,
    download,
    extract,
    sha256_of,
)
from stillpoint.download.registry import Registry
from stillpoint.errors import StillpointError
from stillpoint.io.atomic import refuse_to_replace
from stillpoint.paths import repo_root, slam_binary

DOWNLOADS = ".downloads"


@dataclass
class GetOptions:
    force: bool = False  # replace an existing extracted folder
    keep_archive: bool = False
    retries: int = DEFAULT_RETRIES
    retry_delay_s: float = RETRY_DELAY_S
    check_layout: bool = True


@dataclass
class GetResult:
    entry: Entry
    folder: Path  # what the archive was extracted into
    dataset: Path  # the dataset folder in it
    size: int
    sha256: str
    checksum: str  # how the checksum was checked: "catalogue", "registry" or "recorded"
    resumed_from: int
    layout: str  # the dry run's verdict, or why it was skipped


def _expected(entry: Entry, registry: Registry) -> tuple[str, int, str]:
    if entry.sha256:
        return entry.sha256, entry.size, "catalogue"
    recorded = registry.expected(entry.name, entry.url)
    if recorded:
        return recorded["sha256"], int(recorded["size"]), "registry"
    return "", entry.size, "recorded"


def _archive(entry: Entry, out: Path, registry: Registry, options: GetOptions, progress) -> tuple:
    sha256, size, source = _expected(entry, registry)
    target = out / DOWNLOADS / entry.archive_name
    if target.is_file() and not target.with_name(target.name + ".part").exists():  # from an earlier call
        digest = sha256_of(target)
        if sha256 and digest != sha256:
            target.unlink()
        else:
            return target, target.stat().st_size, digest, source, 0
    got = download(
        entry.url,
        target,
        sha256,
        size,
        retries=options.retries,
        retry_delay_s=options.retry_delay_s,
        progress=progress,
    )
    if source == "recorded":
        registry.record(entry.name, entry.url, got.size, got.sha256)
    return got.path, got.size, got.sha256, source, got.resumed_from


def check_layout(dataset: Path, config: str) -> str:
    """`stillpoint-slam --dry-run` on the dataset with its config (masking off: a layout check)."""
    if not config:
        return "not checked (the entry is not a sequence)"
    binary = slam_binary(required=False)
    if binary is None:
        return "not checked (build/bin/stillpoint-slam is not built)"
    config_path = Path(config) if Path(config).is_absolute() else repo_root() / "configs" / config
    command = [
        str(binary),
        "--config",
        str(config_path),
        "--dataset",
        str(dataset),
        "--dry-run",
        "--set",
        "dynamic.enabled=false",
    ]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise StillpointError(
            f"{dataset}: the layout check failed (stillpoint-slam --config {config_path} --dry-run): "
            f"{result.stderr.strip()[-1000:]}; the extracted files are kept"
        )
    frames = next((line for line in result.stdout.splitlines() if line.startswith("frames:")), "")
    return f"passed ({frames.split(':', 1)[-1].strip()} frames)" if frames else "passed"


def get_dataset(
    entry: Entry,
    out: Path,
    registry: Registry,
    options: GetOptions | None = None,
    progress: Callable[[int], object] | None = None,
) -> GetResult:
    options = options or GetOptions()
    out = Path(out)
    folder = out / entry.name.replace("/", "_")
    refuse_to_replace(folder, options.force)
    archive, size, sha256, source, resumed_from = _archive(entry, out, registry, options, progress)
    extract(archive, folder)
    if not options.keep_archive:
        archive.unlink()
    dataset = dataset_root(folder, entry.dataset)
    layout = check_layout(dataset, entry.config) if options.check_layout else "not checked (--no-check)"
    return GetResult(entry, folder, dataset, size, sha256, source, resumed_from, layout)
