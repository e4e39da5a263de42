"""Reading the YAML files users give the tools (matrices, scenes, configs, catalogues)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from stillpoint.errors import StillpointError


def load_yaml(path: Path, what: str) -> Any:
    """The parsed contents of `path`; a StillpointError naming it as `what` (e.g. "matrix file",
    "--config") when it is missing or not YAML."""
    path = Path(path)
    if not path.is_file():
        raise StillpointError(f"{path}: no such {what}")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise StillpointError(f"{path}: not valid YAML ({what}): {error}") from None
