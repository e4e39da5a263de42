"""`stillpoint config import SETTINGS.yaml --out my.yaml`: ORB-SLAM settings to a stillpoint-slam config."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from pathlib import Path

from stillpoint.errors import StillpointError
from stillpoint.io.atomic import write_text_atomically
from stillpoint.io.orbslam_settings import SENSORS, config_text, import_settings

LAYOUTS = ("auto", "tum", "euroc", "kitti", "stillpoint")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("config", help="configs from other systems' settings (ORB-SLAM2/3)")
    actions = parser.add_subparsers(dest="config_command", required=True, metavar="ACTION")
    importer = actions.add_parser(
        "import",
        help="an ORB-SLAM2/3 settings file (both formats) to a commented stillpoint-slam config",
        description="Reads ORB-SLAM's pre-1.0 (Camera.fx, Camera.bf, ThDepth, DepthMapFactor, LEFT.K ...) "
        'and 1.0 (File.version "1.0", Camera1.*, Stereo.T_c1_c2, Stereo.b ...) settings. Every key is '
        "mapped, kept as a comment (IMU) or listed as not mapped, with the reason.",
    )
    importer.add_argument("settings", type=Path, help="ORB-SLAM settings file (%%YAML:1.0)")
    importer.add_argument("--out", type=Path, required=True, help="the stillpoint-slam config to write")
    importer.add_argument(
        "--sensor", choices=SENSORS, help="which sensor the settings are for (default: from the keys)"
    )
    importer.add_argument("--size", help="WIDTHxHEIGHT, for files without Camera.width/height")
    importer.add_argument("--layout", choices=LAYOUTS, default="auto", help="dataset.layout to write (auto)")
    importer.add_argument("--force", action="store_true", help="replace --out if it exists")
    importer.set_defaults(handler=lambda args, extra: run_import(args))


def parse_size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match or 0 in (int(match[1]), int(match[2])):
        raise StillpointError(f"--size {text}: expected WIDTHxHEIGHT in pixels, e.g. 640x480")
    return int(match[1]), int(match[2])


def run_import(args: argparse.Namespace) -> int:
    if args.out.exists() and not args.force:
        raise StillpointError(f"{args.out} already exists; --force replaces it")
    imported = import_settings(args.settings, args.sensor, parse_size(args.size))
    write_text_atomically(args.out, config_text(imported, args.settings, args.out, args.layout))
    print(f"{args.out}: {imported.sensor} config from {imported.format} settings")
    print(f"  mapped {len(imported.mapped)} keys, kept {len(imported.kept)} as comments (IMU)")
    if imported.unmapped:
        print(f"  not mapped ({len(imported.unmapped)}):")
        for key, why in imported.unmapped.items():
            print(f"    {key}: {why}")
    print(f"check it: stillpoint-slam --config {args.out} --dataset DATASET --dry-run")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint config ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["config", *(argv or [])])
