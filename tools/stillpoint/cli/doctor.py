"""`stillpoint doctor`: what is installed and where the shared data and models are."""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import platform
import subprocess
from collections.abc import Sequence
from typing import Any

from stillpoint import __version__
from stillpoint.paths import shared_dir, slam_binary

PYTHON_PACKAGES = (
    "numpy",
    "pyyaml",
    "matplotlib",
    "evo",
    "rosbags",
    "mcap",
    "pillow",
    "distributed",
    "pytest",
    "ruff",
)
SHARED_DATASETS = ("tum_fr1_rpy_first100", "euroc_V1_01_easy_micro", "bonn_crowd_busy100")
SHARED_MODELS = ("yolo11n-seg-640-dq.onnx", "yolo11n-seg-320-dq.onnx", "yolo11n-seg-480x640-dq.onnx")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("doctor", help="report versions and where data and models are found")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(handler=lambda args, extra: report(as_json=args.json))


def binary_report() -> dict[str, Any]:
    binary = slam_binary(required=False)
    if binary is None:
        return {"path": None, "ok": False, "version": "not built (run tools/setup.sh)"}
    result = subprocess.run([str(binary), "--version"], capture_output=True, text=True, check=False)
    lines = result.stdout.strip().splitlines()
    info: dict[str, Any] = {"path": str(binary), "ok": result.returncode == 0}
    for line in lines:
        name, _, version = line.partition(" ")
        if name == "stillpoint-slam":  # "stillpoint-slam 0.1.0 (COMMIT)"
            version, _, commit = version.partition(" ")
            info["version"], info["commit"] = version, commit.strip("()") or "unknown"
        else:
            info[name.lower()] = version
    return info


def package_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in PYTHON_PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def shared_report() -> dict[str, Any]:
    root = shared_dir()
    if root is None:
        return {"path": None, "datasets": {}, "models": {}}
    return {
        "path": str(root),
        "datasets": {name: (root / "datasets" / name).is_dir() for name in SHARED_DATASETS},
        "models": {name: (root / "models" / name).is_file() for name in SHARED_MODELS},
    }


def collect() -> dict[str, Any]:
    return {
        "stillpoint": __version__,
        "python": platform.python_version(),
        "binary": binary_report(),
        "packages": package_versions(),
        "shared": shared_report(),
    }


def format_report(report: dict[str, Any]) -> str:
    binary = report["binary"]
    lines = [
        f"stillpoint tools  {report['stillpoint']} (Python {report['python']})",
        f"stillpoint-slam   {binary.get('version')} ({binary.get('commit', 'unknown')})  "
        f"[{binary.get('path') or 'missing'}]",
        f"OpenCV (binary)   {binary.get('opencv', 'unknown')}",
        "Python packages:",
    ]
    lines += [f"  {name:<11} {version or 'MISSING'}" for name, version in report["packages"].items()]
    shared = report["shared"]
    where = shared["path"] or "not found (expected ../shared or $STILLPOINT_SHARED)"
    lines.append(f"shared data       {where}")
    for kind in ("datasets", "models"):
        for name, present in shared[kind].items():
            lines.append(f"  {kind[:-1]:<8} {name:<32} {'found' if present else 'missing'}")
    return "\n".join(lines)


def report(as_json: bool = False) -> int:
    """Prints the report; returns 1 when the binary or a required package is missing."""
    report = collect()
    print(json.dumps(report, indent=2) if as_json else format_report(report))
    missing = [name for name, version in report["packages"].items() if version is None]
    return 0 if report["binary"]["ok"] and not missing else 1


__all__ = ["collect", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint doctor ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["doctor", *(argv or [])])
