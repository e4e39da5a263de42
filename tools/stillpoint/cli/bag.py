"""`stillpoint bag info BAG` and `stillpoint bag convert BAG --out DIR ...`."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from stillpoint.bag.convert import PRESETS, Conversion, ConvertRequest
from stillpoint.bag.info import bag_info, format_info


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "bag", help="ROS 1 / ROS 2 bags (.bag, .db3, .mcap) to datasets, no ROS needed"
    )
    actions = parser.add_subparsers(dest="bag_command", required=True, metavar="ACTION")
    info = actions.add_parser("info", help="topics, types, counts, rates, time span, image sizes")
    info.add_argument("bag", type=Path)
    info.add_argument("--json", action="store_true")
    info.set_defaults(handler=lambda args, extra: show_info(args.bag, args.json))
    conv = actions.add_parser(
        "convert",
        help="write a dataset (TUM layout for RGB-D, Stillpoint layout for stereo and one camera)",
        description="Give --rgb/--depth (RGB-D), --left/--right (stereo) or --rgb alone (one camera: a "
        f"monocular dataset), or a --preset ({', '.join(PRESETS)}); explicit topics override the preset's. "
        "Topic types are checked against each role before any message is read.",
    )
    conv.add_argument("bag", type=Path)
    conv.add_argument("--out", type=Path, required=True)
    conv.add_argument("--preset", choices=tuple(PRESETS))
    for name, text in (
        ("rgb", "colour image topic (alone: a monocular dataset)"),
        ("depth", "depth image topic (registered to colour)"),
        ("camera-info", "colour camera_info topic"),
        ("left", "left image topic"),
        ("right", "right image topic"),
        ("left-info", "left camera_info"),
        ("right-info", "right camera_info"),
        ("gt", "ground truth: PoseStamped, TransformStamped, Odometry, or /tf with --gt-frames"),
        ("imu", "sensor_msgs/Imu topic, saved as imu.csv"),
    ):
        conv.add_argument(f"--{name}", help=text)
    conv.add_argument(
        "--gt-frames", nargs=2, metavar=("PARENT", "CHILD"), help="the /tf edge used as ground truth"
    )
    conv.add_argument(
        "--config",
        type=Path,
        help="a stillpoint-slam config to use instead of camera_info; the written camera.yaml keeps its "
        "camera and sets the layout, depth unit and paths for the written dataset",
    )
    conv.add_argument("--receive-time", action="store_true", help="stamp frames with the bag's record time")
    conv.set_defaults(handler=lambda args, extra: run_convert(args))
    bench = actions.add_parser(
        "bench", help="conversion throughput and peak memory on a generated >= 2 GB bag"
    )
    bench.add_argument("--out", type=Path, required=True, help="work folder (the bag is deleted afterwards)")
    bench.add_argument("--gigabytes", type=float, default=2.0)
    bench.set_defaults(handler=lambda args, extra: run_bench(args.out, args.gigabytes))


def run_bench(out: Path, gigabytes: float) -> int:
    from stillpoint.bag.bench import run

    for key, value in run(out, gigabytes).items():
        print(f"{key}: {value}")
    return 0


def show_info(bag: Path, as_json: bool) -> int:
    info = bag_info(bag)
    print(json.dumps(info, indent=2) if as_json else format_info(info), end="" if not as_json else "\n")
    return 0


def run_convert(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    request = ConvertRequest(
        args.bag,
        args.out,
        args.rgb,
        args.depth,
        args.camera_info,
        args.left,
        args.right,
        args.left_info,
        args.right_info,
        args.gt,
        tuple(args.gt_frames) if args.gt_frames else None,
        args.imu,
        args.config,
        args.receive_time,
        args.preset,
    )
    # Conversion() makes every check that needs no message, so errors come before the progress bar.
    with (
        Conversion(request) as conversion,
        tqdm(
            desc=f"convert {args.bag.name}", total=conversion.message_count, unit="msg", file=sys.stderr
        ) as bar,
    ):
        record = conversion.run(progress=bar.update)
    for key, value in record.items():
        print(f"{key}: {value}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint bag ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["bag", *(argv or [])])
