"""`stillpoint sim`: generate scenario sequences, composite people into real ones, measure them.

stillpoint sim --scenario dynamic --camera tum --frames N --out DIR [--seed S] [--stereo | --monocular]
stillpoint sim augment --dataset DIR --out DIR [--people K]
stillpoint sim measure --out DIR            (speed, masker realism, ORB counts; docs/BENCHMARKS.md)
stillpoint sim sheet --out FILE.png         (a contact sheet of every scenario)
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from stillpoint.sim.motion import HANDHELD_EXPOSURE_MS
from stillpoint.sim.render import CAMERAS
from stillpoint.sim.scene import DEFAULT_SCENE

SCENARIO_NAMES = (
    "ideal",
    "low_light",
    "low_texture",
    "dynamic",
    "static_people",
    "pushed_object",
    "handheld",
)
ACTIONS = ("augment", "measure", "sheet")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "sim",
        help="simulated sequences with exact ground truth (ideal, low_light, low_texture, dynamic, "
        "static_people, pushed_object, handheld)",
        add_help=False,
        description=__doc__,
    )
    parser.set_defaults(handler=lambda args, extra: main(extra), accepts_extra=True)


def generate_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stillpoint sim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", choices=SCENARIO_NAMES, default="ideal")
    parser.add_argument(
        "--camera",
        choices=tuple(CAMERAS),
        default="reference",
        help="reference: 540x540 f=477.225 (the reference's Gazebo camera); tum: 640x480 f=525; "
        "kinect: TUM fr1's Kinect v1 (640x480 f=517, depth 0.5-5 m)",
    )
    parser.add_argument("--frames", type=int, default=300, help="frames at 30 Hz (300)")
    parser.add_argument("--out", type=Path, required=True, help="output dataset folder")
    parser.add_argument("--seed", type=int, default=0, help="noise seed (0); handheld: also the motion's")
    sensor = parser.add_mutually_exclusive_group()
    sensor.add_argument(
        "--stereo", action="store_true", help="rectified stereo in Stillpoint's layout (else RGB-D, TUM)"
    )
    sensor.add_argument(
        "--monocular",
        action="store_true",
        help="one camera in Stillpoint's layout (a monocular dataset: SLAM refuses it, --dry-run checks it)",
    )
    parser.add_argument(
        "--scene", type=Path, default=DEFAULT_SCENE, help="scene YAML (default: the packaged room)"
    )
    parser.add_argument(
        "--depth-noise",
        action="store_true",
        help="Kinect-like depth: noise growing with z^2, missing at edges and on grazing or dark surfaces "
        "(handheld: always)",
    )
    parser.add_argument(
        "--exposure-ms",
        type=float,
        help=f"motion blur over this exposure [ms] (default: handheld {HANDHELD_EXPOSURE_MS:g}, others 0)",
    )
    parser.add_argument(
        "--rolling-shutter-ms",
        type=float,
        default=0.0,
        help="rolling shutter: time from the first row's exposure to the last's [ms] (0: global shutter)",
    )
    parser.add_argument("--no-sensor-noise", action="store_true", help="no image noise (for exact tests)")
    parser.add_argument("--jobs", type=int, default=0, help="render processes (0: one per core)")
    parser.add_argument(
        "--reuse",
        action="store_true",
        help="keep OUT when it was generated with the same options, scene and generator (else replace it)",
    )
    parser.add_argument("--force", action="store_true", help="replace an existing OUT whole")
    return parser


def augment_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stillpoint sim augment",
        description="Composite walking people into a real RGB-D sequence (TUM layout).",
    )
    parser.add_argument(
        "--dataset", type=Path, required=True, help="TUM-layout RGB-D folder with groundtruth.txt"
    )
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--people", type=int, default=1, help="walkers to add (1)")
    parser.add_argument(
        "--config", type=Path, help="stillpoint-slam config with the camera (default: configs/tum_fr1.yaml)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--force", action="store_true", help="replace an existing OUT whole")
    return parser


def measure_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stillpoint sim measure",
        description="Generation speed, person-masker realism and ORB counts per scenario.",
    )
    parser.add_argument(
        "--out", type=Path, required=True, help="work folder (sequences and measurements.json)"
    )
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument(
        "--model", type=Path, help="YOLO11n-seg ONNX (default: ../shared/models/yolo11n-seg-640-dq.onnx)"
    )
    return parser


def sheet_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="stillpoint sim sheet",
        description="A PNG contact sheet: colour, depth and mask of each scenario.",
    )
    parser.add_argument("--out", type=Path, required=True, help="PNG file")
    parser.add_argument("--frame", type=int, default=75, help="frame index shown (75)")
    parser.add_argument("--augmented", type=Path, help="an augmented dataset to add as a last row")
    return parser


def main(argv: Sequence[str]) -> int:
    argv = list(argv)
    action = argv[0] if argv and argv[0] in ACTIONS else None
    if action == "augment":
        from stillpoint.sim.augment import AugmentRequest, augment

        args = augment_parser().parse_args(argv[1:])
        request = AugmentRequest(args.dataset, args.out, args.people, args.config, args.seed, args.force)
        return report(augment(request))
    if action == "measure":
        from stillpoint.sim.measure import measure

        args = measure_parser().parse_args(argv[1:])
        return report(measure(args.out, args.frames, args.model))
    if action == "sheet":
        from stillpoint.sim.sheet import contact_sheet

        args = sheet_parser().parse_args(argv[1:])
        contact_sheet(args.out, args.frame, args.augmented)
        print(f"wrote {args.out}")
        return 0
    from tqdm import tqdm

    from stillpoint.sim.generate import SimRequest, generate

    args = generate_parser().parse_args(argv)
    request = SimRequest(
        args.out,
        args.scenario,
        args.camera,
        args.frames,
        args.seed,
        args.stereo,
        args.scene,
        args.depth_noise,
        not args.no_sensor_noise,
        monocular=args.monocular,
        exposure_ms=args.exposure_ms,
        rolling_shutter_ms=args.rolling_shutter_ms,
        jobs=args.jobs,
        reuse=args.reuse,
        force=args.force,
    )
    with tqdm(total=args.frames, desc=f"sim {args.scenario}", unit="frame", file=sys.stderr) as bar:
        record = generate(request, progress=bar.update)
    return report(record, bar.format_dict.get("elapsed"))


def report(record: dict, seconds: float | None = None) -> int:
    lines = [f"{key}: {value}" for key, value in record.items() if key not in ("camera",)]
    if seconds:
        lines.append(f"generation: {seconds:.1f} s ({record.get('frames', 0) / seconds:.1f} frames/s)")
    print("\n".join(lines))
    return 0
