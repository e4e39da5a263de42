"""Checksums recorded at first download, for datasets whose publisher gives none.

A JSON file (default `$XDG_DATA_HOME/stillpoint/dataset_checksums.json`, else
`~/.local/share/stillpoint/...`; `--checksums FILE` to keep one per project and commit it) maps
each entry name to the URL, size and SHA-256 of its first complete download. Later downloads of the
same name and URL must match, so a changed or corrupted file on the server is noticed.
"""

from __future__ import annotations

import json
import os
from datetime import datetime, timezone
from pathlib import Path

from stillpoint.errors import StillpointError
from stillpoint.io.atomic import write_text_atomically


def default_registry() -> Path:
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "stillpoint" / "dataset_checksums.json"


class Registry:
    def __init__(self, path: Path | None = None):
        self.path = Path(path) if path else default_registry()
        self.records: dict[str, dict] = {}
        if self.path.is_file():
            try:
                self.records = json.loads(self.path.read_text())
            except json.JSONDecodeError as error:
                raise StillpointError(f"{self.path}: the checksum registry is not JSON ({error})") from None

    def expected(self, name: str, url: str) -> dict:
        """The recorded size and sha256 for this name and URL ({} when none was recorded)."""
        record = self.records.get(name, {})
        return record if record.get("url") == url else {}

    def record(self, name: str, url: str, size: int, sha256: str) -> None:
        self.records[name] = {
            "url": url,
            "size": size,
            "sha256": sha256,
            "recorded": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        }
        write_text_atomically(self.path, json.dumps(self.records, indent=2, sort_keys=True) + "\n")
