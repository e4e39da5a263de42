"""Relocalisation end to end (stillpoint-slam --sequential with the default vocabulary): a kidnapped
camera on a generated route (exact ground truth), a second of frames dropped from the real
excerpts, and a loss that starts a new map and then returns to the old one."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from stillpoint.core.evaluation import EvalOptions
from stillpoint.runner.evaluate import EvalRequest, run_evaluation
from stillpoint.sim.generate import SimRequest, generate

pytestmark = pytest.mark.slow  # every test here runs SLAM over a sequence

ROOT = Path(__file__).resolve().parents[2]
FRAME_S = 1.0 / 30.0
RELOCALISED_WITHIN = 3  # frames after the images return (the target)
POSE_ERROR_M = 0.02


def read_list(path: Path) -> list[tuple[str, str]]:
    rows = []
    for line in path.read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            stamp, name = line.split()[:2]
            rows.append((stamp, name))
    return rows


def splice(source: Path, out: Path, pieces: list[tuple[int, int] | int]) -> list[int | None]:
    """A TUM-layout sequence made of pieces of `source`: (first, end) frame ranges and counts of
    black frames (no features, no depth), restamped at 30 Hz. Returns, per new frame, the source
    frame it shows (None for black ones); the ground truth follows the source frames."""
    rgb, depth = read_list(source / "rgb.txt"), read_list(source / "depth.txt")
    truth = {
        line.split()[0]: line.split()[1:]
        for line in (source / "groundtruth.txt").read_text().splitlines()
        if line.strip() and not line.startswith("#")
    }
    (out / "rgb").mkdir(parents=True)
    (out / "depth").mkdir()
    shown: list[int | None] = []
    for piece in pieces:
        shown += list(range(*piece)) if isinstance(piece, tuple) else [None] * piece
    size = cv2.imread(str(source / rgb[0][1])).shape
    rgb_lines, depth_lines, gt_lines = [], [], []
    for i, frame in enumerate(shown):
        stamp = f"{i * FRAME_S:.6f}"
        if frame is None:
            cv2.imwrite(str(out / f"rgb/{stamp}.png"), np.zeros(size, np.uint8))
            cv2.imwrite(str(out / f"depth/{stamp}.png"), np.zeros(size[:2], np.uint16))
        else:
            shutil.copyfile(source / rgb[frame][1], out / f"rgb/{stamp}.png")
            shutil.copyfile(source / depth[frame][1], out / f"depth/{stamp}.png")
            gt_lines.append(" ".join([stamp, *truth[rgb[frame][0]]]))
        rgb_lines.append(f"{stamp} rgb/{stamp}.png")
        depth_lines.append(f"{stamp} depth/{stamp}.png")
    (out / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (out / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    (out / "groundtruth.txt").write_text("\n".join(gt_lines) + "\n")
    if (source / "camera.yaml").is_file():
        shutil.copyfile(source / "camera.yaml", out / "camera.yaml")
    return shown


def run_slam(binary: Path, config: Path, dataset: Path, out: Path, *extra: str) -> dict:
    """A --sequential run (test_slam_e2e.slam: fails the test on a non-zero exit); its run.json."""
    from test_slam_e2e import slam

    slam(binary, config, dataset, out, *extra)
    return json.loads((out / "run.json").read_text())


def position_errors(dataset: Path, out: Path) -> dict[float, float]:
    """APE per estimated pose by time from the first (SE(3)-aligned over the whole trajectory)."""
    evaluation, _ = run_evaluation(
        EvalRequest(
            dataset / "groundtruth.txt", out / "CameraTrajectory.txt", options=EvalOptions(), plots=False
        )
    )
    ape = evaluation.metrics["ape_trans"]
    return dict(zip(np.round(ape.times, 6).tolist(), ape.errors.tolist()))  # the splice starts at t = 0


@pytest.fixture(scope="module")
def route(tmp_path_factory) -> Path:
    """700 frames of the simulated room at 30 Hz (a little over half a lap), exact ground truth."""
    out = tmp_path_factory.mktemp("route") / "ideal"
    generate(SimRequest(out, "ideal", "tum", frames=700, seed=5))
    return out


def returned_at(run: dict, first_frame: int) -> int:
    """The first frame from `first_frame` on that is tracked."""
    return next(f["index"] for f in run["frames"] if f["index"] >= first_frame and f["state"] == "OK")


def test_a_kidnapped_camera_relocalises_within_three_frames_in_one_map(binary, route, tmp_path):
    # mapped: frames 0-299; then 30 black frames; then the camera is back where it was at frame 40,
    # far from its last reference keyframe (so it is the keyframe database that finds the place)
    shown = splice(route, tmp_path / "kidnap", [(0, 300), 30, (40, 120)])
    back = 330
    run = run_slam(binary, route / "camera.yaml", tmp_path / "kidnap", tmp_path / "out")
    assert run["summary"]["maps"] == 1
    assert returned_at(run, back) < back + RELOCALISED_WITHIN
    first = next(f for f in run["frames"] if f["index"] >= back and f["relocalised"])
    assert first["relocalised"]["success"] and first["relocalised"]["map"] == 0
    assert run["summary"]["relocalisations"] >= 1
    tracked_after = [f for f in run["frames"] if f["index"] >= back + RELOCALISED_WITHIN]
    assert all(f["state"] == "OK" for f in tracked_after)
    errors = position_errors(tmp_path / "kidnap", tmp_path / "out")
    after = [e for t, e in errors.items() if t >= back * FRAME_S - 1e-6]
    assert len(after) >= len(shown) - back - RELOCALISED_WITHIN
    assert float(np.sqrt(np.mean(np.square(after)))) <= POSE_ERROR_M


def test_a_loss_that_started_a_new_map_returns_to_the_old_one(binary, route, tmp_path):
    # map 0: frames 0-99; 40 black frames (lost for good); the far side of the room (frames
    # 560-640: no map knows it, so map 1 starts); then back where map 0 began (frames 20-100)
    splice(route, tmp_path / "return", [(0, 100), 40, (560, 640), (20, 100)])
    back = 100 + 40 + 80
    run = run_slam(binary, route / "camera.yaml", tmp_path / "return", tmp_path / "out")
    assert run["summary"]["maps"] == 2
    frames = {f["index"]: f for f in run["frames"]}
    assert all(frames[i]["map"] == 1 for i in range(150, back) if frames[i]["state"] == "OK")
    after = [frames[i] for i in range(back + RELOCALISED_WITHIN, back + 80)]
    assert all(f["state"] == "OK" and f["map"] == 0 for f in after)
    assert run["map_links"] and run["map_links"][0]["from"] == 1 and run["map_links"][0]["to"] == 0
    assert run["summary"]["returns"] == 1


REAL_EXCERPTS = pytest.mark.parametrize(
    "sequence, config, masked",
    [("tum_fr1_rpy_first100", "tum_fr1.yaml", False), ("bonn_crowd_busy100", "bonn.yaml", True)],
)


def excerpt_options(config: str, masked: bool) -> list[str]:
    """The options a real excerpt runs with; a masked one needs its config's model (else the test
    skips), an unmasked one turns masking off."""
    from test_slam_e2e import config_model

    if masked:
        config_model(ROOT / "configs" / config)
        return []
    return ["--set", "dynamic.enabled=false"]


def drop_second(source: Path, out: Path, start: int) -> None:
    """`source` (TUM layout) without the 30 frames (1 s) from `start`: the camera jumps."""
    out.mkdir(parents=True)
    for name in ("rgb", "depth"):
        (out / name).symlink_to((source / name).resolve())
    stamps = sorted(float(stamp) for stamp, _ in read_list(source / "rgb.txt"))
    gap = (stamps[start] - 1e-4, stamps[start + 30] - 1e-4)
    for name in ("rgb.txt", "depth.txt"):
        rows = [line for line in (source / name).read_text().splitlines() if line.strip() and line[0] != "#"]
        kept = [r for r in rows if not gap[0] <= float(r.split()[0]) < gap[1]]
        (out / name).write_text("\n".join(kept) + "\n")
    shutil.copyfile(source / "groundtruth.txt", out / "groundtruth.txt")


@REAL_EXCERPTS
def test_a_second_dropped_from_a_real_excerpt_is_bridged_by_relocalisation(
    binary, shared_datasets, tmp_path, sequence, config, masked
):
    extra = excerpt_options(config, masked)
    drop_second(shared_datasets / sequence, tmp_path / "gap", start=40)
    run = run_slam(binary, ROOT / "configs" / config, tmp_path / "gap", tmp_path / "out", *extra)
    assert run["summary"]["maps"] == 1
    after_gap = [f for f in run["frames"] if f["index"] >= 40]
    assert next(i for i, f in enumerate(after_gap) if f["state"] == "OK") < RELOCALISED_WITHIN
    assert sum(f["state"] == "OK" for f in after_gap) >= len(after_gap) - RELOCALISED_WITHIN


def black_out(source: Path, out: Path, start: int, count: int) -> None:
    """`source` (TUM layout) with its frames start .. start + count - 1 shown as black images (the
    stamps and the ground truth kept): the camera is blind for a while and goes on moving."""
    out.mkdir(parents=True)
    for name in ("rgb", "depth"):
        (out / name).symlink_to((source / name).resolve())
    (out / "black").mkdir()
    for name, dtype in (("rgb", np.uint8), ("depth", np.uint16)):
        rows = [r for r in (source / f"{name}.txt").read_text().splitlines() if r.strip() and r[0] != "#"]
        shape = cv2.imread(str(source / rows[0].split()[1]), cv2.IMREAD_UNCHANGED).shape
        cv2.imwrite(str(out / "black" / f"{name}.png"), np.zeros(shape, dtype))
        shown = [
            f"{row.split()[0]} black/{name}.png" if start <= i < start + count else row
            for i, row in enumerate(rows)
        ]
        (out / f"{name}.txt").write_text("\n".join(shown) + "\n")
    shutil.copyfile(source / "groundtruth.txt", out / "groundtruth.txt")


# Frames 10-44 black (over a second: lost for good). Relocalisation is turned off
# (place.min_inliers above any frame's features) so that the loss starts a new map, as it does
# when the place after a loss is one relocalisation cannot match; the new map sees what the first
# one saw and the two are merged. (Later blackouts leave too little of the 100 frames for the new
# map to reach loop.merge_min_keyframes and see the first map's places: docs/BENCHMARKS.md.)
BLACKOUT_START, BLACKOUT_FRAMES = 10, 35
MERGED_ATE_RATIO = 1.5  # of the run on the whole excerpt (the bound)


@REAL_EXCERPTS
def test_a_map_started_after_a_blackout_in_a_real_excerpt_is_merged_back(
    binary, shared_datasets, tmp_path, sequence, config, masked
):
    extra = excerpt_options(config, masked)
    black_out(shared_datasets / sequence, tmp_path / "blind", BLACKOUT_START, BLACKOUT_FRAMES)
    run = run_slam(
        binary,
        ROOT / "configs" / config,
        tmp_path / "blind",
        tmp_path / "out",
        "--set",
        "place.min_inliers=10000",
        *extra,
    )
    assert any(f["map"] == 1 for f in run["frames"]), run["summary"]
    assert run["summary"]["maps"] == 1 and run["summary"]["merges"] == 1, run["summary"]
    assert run["merges"][0]["from_map"] == 0
    whole = run_slam(
        binary, ROOT / "configs" / config, shared_datasets / sequence, tmp_path / "whole", *extra
    )
    assert whole["summary"]["maps"] == 1
    merged = position_errors(tmp_path / "blind", tmp_path / "out")
    reference = position_errors(shared_datasets / sequence, tmp_path / "whole")
    assert len(merged) == run["summary"]["tracked"]
    rmse = {
        name: float(np.sqrt(np.mean(np.square(list(e.values())))))
        for name, e in (("merged", merged), ("whole", reference))
    }
    assert rmse["merged"] <= MERGED_ATE_RATIO * rmse["whole"], rmse


def test_retrieval_finds_a_frame_of_the_same_place_for_nearly_every_query(binary, route, tmp_path):
    from stillpoint.core.retrieval import read_camera, score_retrieval

    report = tmp_path / "retrieval.json"
    command = [str(binary.with_name("stillpoint-vocab")), "retrieval", "--config", str(route / "camera.yaml")]
    command += [
        "--vocabulary",
        str(ROOT / "configs/vocabulary/stillpoint_k10L4.spvoc"),
        "--database",
        str(route),
    ]
    command += ["--keyframe-every", "10", "--query-every", "3", "--out", str(report)]
    result = subprocess.run(command, capture_output=True, text=True, check=False, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    scores = score_retrieval(json.loads(report.read_text()), route, route, read_camera(route / "camera.yaml"))
    assert scores["queries"] >= 200
    assert scores["precision"] >= 0.95, scores  # the target: >= 95 % of queries


def test_a_saved_map_loads_and_localises_a_second_pass_without_changing(binary, route, tmp_path):
    """Map the first 300 frames, save; a second pass over them (rendered with other sensor noise)
    localises in the loaded map: every frame, within 2 cm, no keyframe added, the map unchanged."""
    mapped = run_slam(
        binary,
        route / "camera.yaml",
        route,
        tmp_path / "map",
        "--max-frames",
        "300",
        "--save-map",
        str(tmp_path / "lap1.spmap"),
    )
    assert mapped["summary"]["tracked"] == 300
    second = tmp_path / "lap2"
    generate(SimRequest(second, "ideal", "tum", frames=300, seed=6))
    run = run_slam(
        binary,
        second / "camera.yaml",
        second,
        tmp_path / "localised",
        "--load-map",
        str(tmp_path / "lap1.spmap"),
        "--localize",
        "--save-map",
        str(tmp_path / "after.spmap"),
    )
    assert run["summary"]["tracked"] == 300 and run["summary"]["maps"] == 1
    assert not any(f["keyframe"] for f in run["frames"])
    assert run["summary"]["keyframes"] == mapped["summary"]["keyframes"]
    assert (tmp_path / "after.spmap").read_bytes() == (tmp_path / "lap1.spmap").read_bytes()
    errors = position_errors(second, tmp_path / "localised")
    assert float(np.sqrt(np.mean(np.square(list(errors.values()))))) <= POSE_ERROR_M

    refused = subprocess.run(
        [
            str(binary),
            "--config",
            str(second / "camera.yaml"),
            "--dataset",
            str(second),
            "--out",
            str(tmp_path / "x"),
            "--load-map",
            str(tmp_path / "lap1.spmap"),
            "--set",
            "place.vocabulary=''",
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    assert (
        refused.returncode == 1
        and "made with vocabulary e86133463d0f91ce, this run's is none" in refused.stderr
    )
