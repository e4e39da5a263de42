"""The instance motion check (dynamic.motion_check: instances) end to end on the simulator's
static_people scenario: exact per-instance masks (the folder source) and exact motion labels
(instances.json). Measured values and the table: docs/BENCHMARKS.md, "Motion check"."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from stillpoint.core.motion_decisions import (
    CONFIRM_WINDOW,
    MOVING_WINDOW,
    regions_by_instance,
    score_decisions,
)
from stillpoint.sim.generate import SimRequest, generate
from stillpoint.sim.scene import DEFAULT_SCENE
from test_slam_e2e import ate, simulated, slam

pytestmark = pytest.mark.slow

FRAMES = 200  # the walker (instance 3) stands until frame 150 and walks from there
WALKER = 3
STANDING = 1  # stands (in the packaged scene swaying 3 cm sideways; still in `still_people`)
WALK_STARTS = 150


@pytest.fixture(scope="module")
def people(tmp_path_factory) -> Path:
    return simulated(tmp_path_factory, "static_people", FRAMES)


@pytest.fixture(scope="module")
def still_people(tmp_path_factory) -> Path:
    """static_people with the standing and sitting people not swaying at all."""
    root = tmp_path_factory.mktemp("still")
    scene = yaml.safe_load(DEFAULT_SCENE.read_text())
    for agent in scene["casts"]["static_people"]["agents"]:
        agent["fidget_m"] = 0.0
    (root / "room.yaml").write_text(yaml.safe_dump(scene))
    out = root / "still_people"
    generate(SimRequest(out, "static_people", "tum", frames=FRAMES, scene=root / "room.yaml"))
    return out


def folder_masks(dataset: Path) -> list[str]:
    mask = dataset / "mask"
    return [
        "--set",
        "dynamic.enabled=true",
        "--set",
        "dynamic.source=folder",
        "--set",
        f"dynamic.mask_folder={mask}",
    ]


@pytest.fixture(scope="module")
def runs(binary, people, tmp_path_factory) -> dict[str, Path]:
    """No masking, every person masked (the check off), and the check on."""
    root = tmp_path_factory.mktemp("motion_check")
    config = people / "camera.yaml"
    folder = folder_masks(people)
    variants = {
        "unmasked": [],
        "masked": folder,
        "checked": [*folder, "--set", "dynamic.motion_check=instances"],
    }
    out = {}
    for name, extra in variants.items():
        out[name] = root / name
        slam(binary, config, people, out[name], *extra)
    return out


def test_the_check_is_recorded_per_frame_and_off_by_default(runs):
    checked = json.loads((runs["checked"] / "run.json").read_text())
    assert yaml.safe_load(checked["config"])["dynamic"]["motion_check"] == "instances"
    frame = checked["frames"][100]["motion_check"]
    assert frame["instances"] == len(frame["regions"]) >= 2
    assert frame["static"] + frame["moving"] <= frame["instances"]
    assert 0.0 < frame["background_found"] <= 1.0 and frame["ms"] >= 0.0
    assert checked["frames"][100]["times_ms"]["depth_masked"] > 0.0
    masked = json.loads((runs["masked"] / "run.json").read_text())
    assert yaml.safe_load(masked["config"])["dynamic"]["motion_check"] in (
        "off",
        False,
    )  # YAML 1.1 reads off as false
    assert all(f["motion_check"] is None for f in masked["frames"])


def test_the_walker_is_used_while_standing_and_masked_again_as_soon_as_he_walks(runs, people):
    walker = score_decisions(runs["checked"] / "run.json", people / "instances.json")[WALKER]
    assert walker.right >= 0.9 * walker.judged, (
        f"{walker.right} of {walker.judged} walker frames judged right"
    )
    late = [i for i in walker.used_while_moving if i >= WALK_STARTS + MOVING_WINDOW]
    assert not late, f"the walker's features were used while he walked: frames {late}"
    frames = json.loads((runs["checked"] / "run.json").read_text())["frames"]
    culled = sum(
        f["motion_check"]["culled_points"] for f in frames[WALK_STARTS : WALK_STARTS + MOVING_WINDOW + 1]
    )
    assert culled > 0, "the points made from the standing walker stayed in the map when he walked"


def test_no_moving_instance_is_used_for_longer_than_the_moving_window(runs, people):
    for instance, scores in score_decisions(runs["checked"] / "run.json", people / "instances.json").items():
        used = scores.used_while_moving
        streaks = [i for i in used if all(j in used for j in range(i - MOVING_WINDOW, i + 1))]
        assert not streaks, (
            f"instance {instance} used while moving for more than {MOVING_WINDOW} frames: {used}"
        )


def test_a_person_standing_still_is_used_once_confirmed(binary, still_people, tmp_path):
    out = tmp_path / "still"
    slam(
        binary,
        still_people / "camera.yaml",
        still_people,
        out,
        *folder_masks(still_people),
        "--set",
        "dynamic.motion_check=instances",
    )
    standing = regions_by_instance(out / "run.json")[STANDING]
    first = min(standing)
    judged = [i for i in standing if i >= first + CONFIRM_WINDOW]
    used = [i for i in judged if standing[i]["used"]]
    # Measured: 90 % on 300 frames (the misses: frames where too few of its points were projected
    # into view for evidence either way, and the confirmation after each).
    assert len(used) >= 0.7 * len(judged), f"used in {len(used)} of {len(judged)} frames"


def test_the_check_beats_no_masking_and_stays_with_masking_everyone(runs, people):
    truth = people / "groundtruth.txt"
    errors = {name: ate(truth, run / "CameraTrajectory.txt")[0] for name, run in runs.items()}
    # Measured: unmasked 7.4 mm, masked 6.1 mm, checked MEASURED mm.
    assert errors["checked"] < 0.9 * errors["unmasked"], errors
    assert errors["checked"] <= 1.1 * errors["masked"], errors
