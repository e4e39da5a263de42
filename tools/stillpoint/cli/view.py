"""`stillpoint view RUN [--dataset DIR] [--reference GT] [--save FILE.rrd | --serve]`: look at a
finished run in rerun (tools/stillpoint/view/recording.py lists what is shown)."""

from __future__ import annotations

import argparse
import signal
import threading
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.corrections import CORRECTIONS
from stillpoint.errors import StillpointError
from stillpoint.view.recording import (
    DEFAULT_JPEG_QUALITY,
    RecordingSink,
    ViewRequest,
    ViewSummary,
    build_recording,
)

DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "view",
        help="look at a finished run in the rerun viewer (trajectories, map, keyframes, images, masks)",
        description="Builds a rerun recording of a stillpoint-slam output folder: the estimated "
        "trajectory of each map and the ground truth (aligned as `stillpoint eval` aligns), keyframes "
        "as camera frusta, map.ply's points coloured by height, each frame's image with its dynamic "
        "mask (runs with --save-masks) and keypoints (runs with --save-features: tracked green, "
        "untracked orange), per-frame time series from run.json and events (losses, new maps, "
        "relocalisations, loops). Without --save or --serve it opens rerun's native viewer, which "
        "needs a display.",
    )
    parser.add_argument(
        "run", type=Path, nargs="?", help="the --out folder of a finished stillpoint-slam run"
    )
    parser.add_argument(
        "--live",
        type=Path,
        metavar="SOCKET",
        help="instead of a finished run: bind this Unix socket and show the records of "
        "`stillpoint-slam ... --stream SOCKET` as they come (start the viewer first)",
    )
    parser.add_argument("--dataset", type=Path, help="the run's dataset folder: its images and ground truth")
    parser.add_argument(
        "--reference", type=Path, help="ground truth (default: the dataset's, when it has one)"
    )
    parser.add_argument(
        "--reference-correction",
        choices=sorted(CORRECTIONS),
        default="none",
        help="correct the reference first, as in `stillpoint eval` (bonn: Bonn marker -> camera)",
    )
    parser.add_argument("--image-every", type=int, default=1, help="log every Nth frame's image (1: all)")
    images = parser.add_mutually_exclusive_group()
    images.add_argument(
        "--jpeg-quality",
        type=int,
        default=DEFAULT_JPEG_QUALITY,
        help=f"images that are not JPEG are stored as JPEG of this quality ({DEFAULT_JPEG_QUALITY})",
    )
    images.add_argument(
        "--lossless-images", action="store_true", help="store the dataset's image files as they are"
    )
    output = parser.add_mutually_exclusive_group()
    output.add_argument("--save", type=Path, metavar="FILE.rrd", help="write the recording to this file")
    output.add_argument(
        "--serve",
        action="store_true",
        help="serve rerun's web viewer on 127.0.0.1 (for a machine without a display); Ctrl-C stops it",
    )
    parser.add_argument(
        "--web-port", type=int, default=DEFAULT_WEB_PORT, help="--serve: the web viewer's port"
    )
    parser.add_argument(
        "--grpc-port", type=int, default=DEFAULT_GRPC_PORT, help="--serve: the data server's port"
    )
    parser.set_defaults(handler=lambda args, extra: view(args))


def request_from_args(args: argparse.Namespace) -> ViewRequest:
    quality = None if args.lossless_images else args.jpeg_quality
    return ViewRequest(
        args.run, args.dataset, args.reference, args.reference_correction, args.image_every, quality
    )


def describe(summary: ViewSummary) -> str:
    parts = [
        f"{summary.frames} frames",
        f"{summary.keyframes} keyframes",
        f"{summary.map_points} map points",
        f"{summary.images} images",
        f"{summary.masks} masks",
        f"{summary.features} frames with keypoints",
    ]
    if summary.reference is not None:
        ate = "" if summary.ate_rmse is None else f" (ATE RMSE {summary.ate_rmse:.4f} m)"
        parts.append(f"reference {summary.reference}{ate}")
    return ", ".join(parts)


def _wait_for_interrupt() -> None:
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    stop.wait()


def sink_from_args(args: argparse.Namespace, name: str) -> RecordingSink:
    return RecordingSink(name, args.save, (args.web_port, args.grpc_port) if args.serve else None)


def finished(args: argparse.Namespace) -> int:
    request = request_from_args(args)
    with sink_from_args(args, str(request.run)) as sink:
        summary = build_recording(request, sink.stream)
    if args.save is not None:
        print(f"{args.save}: {describe(summary)}")
        return 0
    if sink.url is None:
        print(f"sent to the rerun viewer: {describe(summary)}")
        return 0
    print(f"serving {describe(summary)}")
    print(f"open {sink.url} (Ctrl-C stops)", flush=True)
    _wait_for_interrupt()
    return 0


def live(args: argparse.Namespace) -> int:
    from stillpoint.view.live import receive

    def bound() -> None:
        print(
            f"listening on {args.live}: run stillpoint-slam ... --stream {args.live} (Ctrl-C stops)",
            flush=True,
        )

    with sink_from_args(args, f"live {args.live}") as sink:
        if sink.url is not None:
            print(f"open {sink.url}", flush=True)
        counts = receive(args.live, sink.stream, on_bound=bound)
    ending = "the run ended" if counts.ended else "stopped before the run's end record"
    dropped = "" if counts.sender_dropped is None else f", {counts.sender_dropped} dropped by the sender"
    print(f"{ending}: {counts.frames} frames received, {counts.frames_missing} missing{dropped}", flush=True)
    if sink.url is not None:
        _wait_for_interrupt()
    return 0


def view(args: argparse.Namespace) -> int:
    if (args.run is None) == (args.live is None):
        raise StillpointError("give either a finished run's folder or --live SOCKET")
    return live(args) if args.live is not None else finished(args)


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint view ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["view", *(argv or [])])
