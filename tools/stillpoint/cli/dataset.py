"""`stillpoint dataset list` and `stillpoint dataset get NAME --out DIR`."""

from __future__ import annotations

import argparse
import difflib
import sys
from collections.abc import Sequence
from pathlib import Path

from stillpoint.core.tables import format_table
from stillpoint.download.catalogue import load_catalogue
from stillpoint.download.fetch import DEFAULT_RETRIES
from stillpoint.download.get import GetOptions, get_dataset
from stillpoint.download.registry import Registry, default_registry
from stillpoint.errors import StillpointError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("dataset", help="the public sequences: list them, download and check one")
    actions = parser.add_subparsers(dest="dataset_command", required=True, metavar="ACTION")
    listing = actions.add_parser("list", help="the catalogue: names, configs, URLs")
    listing.add_argument("--catalogue", type=Path, help="a catalogue file instead of the built-in one")
    listing.add_argument("filter", nargs="?", default="", help="only names containing this (e.g. bonn/)")
    listing.set_defaults(handler=lambda args, extra: show_list(args.catalogue, args.filter))
    getter = actions.add_parser(
        "get",
        help="download (resumable), check the checksum, extract, check the layout with --dry-run",
        description="Downloads NAME's archive into OUT/.downloads (an interrupted download resumes when "
        "run again), checks its size and SHA-256 (recorded at the first download when the publisher "
        "gives none), extracts it into OUT/NAME and runs stillpoint-slam --dry-run on it.",
    )
    getter.add_argument("name", help="a catalogue name (stillpoint dataset list)")
    getter.add_argument("--out", type=Path, required=True, help="the folder to put datasets in")
    getter.add_argument("--catalogue", type=Path, help="a catalogue file (e.g. a lab mirror)")
    getter.add_argument(
        "--checksums", type=Path, help=f"the checksum registry (default {default_registry()})"
    )
    getter.add_argument("--retries", type=int, default=DEFAULT_RETRIES, help="resumes within this call")
    getter.add_argument("--keep-archive", action="store_true", help="keep the archive after extraction")
    getter.add_argument("--force", action="store_true", help="replace an extracted folder that exists")
    getter.add_argument("--no-check", action="store_true", help="skip the stillpoint-slam --dry-run check")
    getter.set_defaults(handler=lambda args, extra: run_get(args))


def show_list(catalogue: Path | None, text: str) -> int:
    entries = [e for e in load_catalogue(catalogue).values() if text in e.name]
    rows = [[e.name, e.config or "-", e.note or "", e.url] for e in entries]
    print(format_table(["name", "config", "note", "url"], rows), end="")
    return 0


def run_get(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    catalogue = load_catalogue(args.catalogue)
    entry = catalogue.get(args.name)
    if entry is None:
        close = difflib.get_close_matches(args.name, list(catalogue), n=5, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else "; see stillpoint dataset list"
        raise StillpointError(f"unknown dataset '{args.name}'{hint}")
    if args.retries < 0:
        raise StillpointError(f"--retries must be >= 0, got {args.retries}")
    registry = Registry(args.checksums)
    options = GetOptions(args.force, args.keep_archive, args.retries, check_layout=not args.no_check)
    with tqdm(desc=entry.archive_name, unit="B", unit_scale=True, file=sys.stderr) as bar:
        result = get_dataset(entry, args.out, registry, options, progress=bar.update)
    print(f"dataset:  {result.dataset}")
    print(f"archive:  {result.size} bytes, sha256 {result.sha256} ({result.checksum})")
    if result.resumed_from:
        print(f"resumed:  from byte {result.resumed_from}")
    print(f"layout:   {result.layout}")
    if entry.config:
        print(f"config:   configs/{entry.config}")
        print(
            f"run:      build/bin/stillpoint-slam --config configs/{entry.config} "
            f"--dataset {result.dataset} --out OUT"
        )
    if entry.note:
        print(f"note:     {entry.note}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`stillpoint dataset ARGS` (the one entry-point signature of every cli module)."""
    from stillpoint.cli.main import main as stillpoint_main

    return stillpoint_main(["dataset", *(argv or [])])
