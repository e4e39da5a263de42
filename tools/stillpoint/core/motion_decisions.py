"""The motion check's decisions (run.json `frames[].motion_check`, dynamic.motion_check: instances)
scored against a simulated sequence's exact motion labels (instances.json).

A region's label names the source instance covering most of it; with the simulator's masks as the
folder source that is `mask <id>`, the instance id of instances.json. A decision is right when the
region is judged static and the instance does not move, or judged anything else (masked) and it
moves. Frames right after an instance appears or its label changes are left out: the check cannot
know yet (the confirmation window after it appears or stops, the moving window after it starts).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from stillpoint.errors import StillpointError

# dynamic.check defaults: static evidence needs static_baseline_frames (30) of history and then
# confirm_frames (10) of it; moving_frames (2) of moving evidence mask a used region again, the
# frame completing it still tracked with it.
CONFIRM_WINDOW = 40
MOVING_WINDOW = 3


@dataclass
class InstanceDecisions:
    judged: int = 0  # instance-frames outside the windows
    right: int = 0
    used_while_moving: list[int] = field(default_factory=list)  # frames its features were used while it moved


def _read(path: Path, what: str) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError as error:
        raise StillpointError(f"{path}: not found (expected {what})") from error
    except (OSError, json.JSONDecodeError) as error:
        raise StillpointError(f"{path}: cannot be read as {what}: {error}") from error


def motion_labels(instances_json: Path) -> dict[int, list[int]]:
    record = _read(instances_json, "the simulator's instances.json")
    if record.get("format") != "stillpoint-sim-instances":
        raise StillpointError(
            f"{instances_json}: not a stillpoint sim instances.json (format is {record.get('format')!r})"
        )
    return {int(instance["id"]): [int(m) for m in instance["moving"]] for instance in record["instances"]}


def regions_by_instance(run_json: Path) -> dict[int, dict[int, dict]]:
    """instance id -> frame -> the region the check labelled `mask <id>`."""
    frames = _read(run_json, "a stillpoint-slam run.json").get("frames", [])
    if not any(frame.get("motion_check") for frame in frames):
        raise StillpointError(
            f"{run_json}: no motion check records (run stillpoint-slam with "
            "--set dynamic.motion_check=instances and the simulator's masks: "
            "--set dynamic.source=folder --set dynamic.mask_folder=SEQ/mask)"
        )
    out: dict[int, dict[int, dict]] = {}
    for frame in frames:
        for region in (frame.get("motion_check") or {}).get("regions", []):
            label = region.get("label", "")
            if label.startswith("mask ") and label[5:].isdigit():
                out.setdefault(int(label[5:]), {})[frame["index"]] = region
    return out


def _settled(moving: list[int], index: int, first: int, confirm: int, start: int) -> bool:
    """Whether `index` is past the window after the instance appeared (`confirm` frames) and after
    its label last changed (`confirm` frames after it stopped, `start` after it started)."""
    if index - first < confirm:
        return False
    window = start if moving[index] else confirm
    return all(moving[j] == moving[index] for j in range(max(index - window, 0), index + 1))


def score_decisions(
    run_json: Path, instances_json: Path, confirm: int = CONFIRM_WINDOW, start: int = MOVING_WINDOW
) -> dict[int, InstanceDecisions]:
    labels = motion_labels(instances_json)
    out: dict[int, InstanceDecisions] = {}
    for instance, regions in regions_by_instance(run_json).items():
        if instance not in labels:
            raise StillpointError(
                f"{run_json}: region label 'mask {instance}' is no instance of {instances_json}"
            )
        moving = labels[instance]
        scores = out.setdefault(instance, InstanceDecisions())
        first = min(regions)
        for index in sorted(regions):
            if index >= len(moving):
                raise StillpointError(
                    f"{run_json}: frame {index} is past the {len(moving)} frames of {instances_json}"
                )
            region = regions[index]
            if region["used"] and moving[index]:
                scores.used_while_moving.append(index)
            if not _settled(moving, index, first, confirm, start):
                continue
            scores.judged += 1
            scores.right += (region["state"] == "static") != bool(moving[index])
    return out
