"""Reading the JSON files the tools write and read back (run.json, metrics, retrieval reports)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from stillpoint.errors import StillpointError


def load_json(path: Path, what: str) -> Any:
    """The parsed contents of `path`; a StillpointError naming it as `what` (e.g. "run.json",
    "retrieval report") when it is missing or not JSON."""
    path = Path(path)
    if not path.is_file():
        raise StillpointError(f"{path}: no such {what}")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise StillpointError(f"{path}: not valid JSON ({what}): {error}") from None
