"""Parts of the stillpoint-slam configs that the tools generate (simulator, bag converter).

Masking is on by default in stillpoint-slam (`dynamic.enabled: true`), and a config that turns it
on must name a model, so every generated config says what it does about masking.
"""

from __future__ import annotations

import os
from pathlib import Path

from stillpoint.paths import repo_root, shared_dir

#: The model the configs in configs/ use (docs/BENCHMARKS.md, "Dynamic masking").
DEFAULT_MODEL = "yolo11n-seg-320-dq.onnx"
DEFAULT_INPUT = 320
#: The place-recognition vocabulary the configs in configs/ use (docs/BENCHMARKS.md, "Place recognition").
DEFAULT_VOCABULARY = Path("configs") / "vocabulary" / "stillpoint_k10L4.spvoc"


def default_model() -> Path | None:
    """The default YOLO11n-seg model in the shared models folder, when it is there."""
    root = shared_dir()
    candidate = root / "models" / DEFAULT_MODEL if root else None
    return candidate if candidate and candidate.is_file() else None


def dynamic_section(config_folder: Path, model: Path | None, off_reason: str) -> str:
    """The `dynamic:` section: masking with `model` (its path relative to the config's folder),
    or masking off with `off_reason` as the comment when there is no model."""
    if model is None:
        return (
            "dynamic:\n"
            f"  enabled: false              # {off_reason}\n"
            "  # to mask people with YOLO11n-seg: --set dynamic.enabled=true --set dynamic.model=MODEL.onnx\n"
        )
    relative = os.path.relpath(Path(model).resolve(), Path(config_folder).resolve())
    return (
        "dynamic:\n"
        "  enabled: true               # mask people; run unmasked with --set dynamic.enabled=false\n"
        f"  model: {relative}  # relative to this file\n"
        f"  input_width: {DEFAULT_INPUT}\n"
        f"  input_height: {DEFAULT_INPUT}\n"
    )


def place_section(config_folder: Path) -> str:
    """The `place:` section: the repository's default vocabulary (its path relative to the config's
    folder), or place recognition off, said why, when the vocabulary is not there."""
    vocabulary = repo_root() / DEFAULT_VOCABULARY
    if not vocabulary.is_file():
        return (
            "place:\n"
            f"  vocabulary: ''               # off: {vocabulary} not found; ORB-SLAM's ORBvoc.txt works too\n"
        )
    relative = os.path.relpath(vocabulary.resolve(), Path(config_folder).resolve())
    return f"place:\n  vocabulary: {relative}  # place recognition (relocalisation), relative to this file\n"


#: The config keys that hold paths (the C++ options of type ConfigPath): a relative value is relative
#: to the config file's folder, so a config written to another folder must have them rebased.
#: tests/python/test_bag.py checks this list against the C++ headers.
CONFIG_PATH_KEYS = (("dynamic", "model"), ("dynamic", "mask_folder"), ("place", "vocabulary"))


def rebase_config_paths(config: dict, source_folder: Path, target_folder: Path) -> list[str]:
    """Rewrites the relative paths of `config` (read from a file in `source_folder`) so that they
    name the same files from a config written in `target_folder`; returns the keys it changed."""
    changed = []
    for section, key in CONFIG_PATH_KEYS:
        value = (config.get(section) or {}).get(key) if isinstance(config.get(section), dict) else None
        if not isinstance(value, str) or not value or Path(value).is_absolute():
            continue
        rebased = os.path.relpath((Path(source_folder) / value).resolve(), Path(target_folder).resolve())
        if rebased != value:
            config[section][key] = rebased
            changed.append(f"{section}.{key}")
    return changed


def dump_config(sections: dict) -> str:
    """Config sections as YAML the way configs/ write them: nested blocks, lists on one line."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    Dumper.add_representer(
        list, lambda dumper, value: dumper.represent_sequence("tag:yaml.org,2002:seq", value, flow_style=True)
    )
    return yaml.dump(sections, Dumper=Dumper, sort_keys=False, default_flow_style=False, width=110)
