"""Reading the YAML files users give the tools (matrices, scenes, configs, catalogues)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from stillpoint.errors import StillpointError


class _Loader(yaml.SafeLoader):
    """YAML with the booleans stillpoint-slam (yaml-cpp) reads as booleans: true and false. PyYAML
    follows YAML 1.1, where on/off/yes/no are booleans too, so `dynamic.motion_check: off` would
    come back as False and be written out as `false`, which the config loader refuses."""


_Loader.yaml_implicit_resolvers = {
    first: [resolver for resolver in resolvers if resolver[0] != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)


def parse_yaml(text: str) -> Any:
    """YAML text parsed the way stillpoint-slam reads it (see _Loader); raises yaml.YAMLError."""
    return yaml.load(text, Loader=_Loader)


def load_yaml(path: Path, what: str) -> Any:
    """The parsed contents of `path`; a StillpointError naming it as `what` (e.g. "matrix file",
    "--config") when it is missing or not YAML."""
    path = Path(path)
    if not path.is_file():
        raise StillpointError(f"{path}: no such {what}")
    try:
        return parse_yaml(path.read_text())
    except yaml.YAMLError as error:
        raise StillpointError(f"{path}: not valid YAML ({what}): {error}") from None
