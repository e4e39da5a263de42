"""End-to-end: stillpoint-slam on generated sequences (exact ground truth) and on the real ones."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from stillpoint.core.evaluation import EvalOptions
from stillpoint.core.mask_quality import score_masks
from stillpoint.paths import segment_binary
from stillpoint.runner.evaluate import EvalRequest, run_evaluation
from stillpoint.sim.generate import SimRequest, generate

pytestmark = pytest.mark.slow  # every test here runs SLAM over a sequence

ROOT = Path(__file__).resolve().parents[2]
# Thresholds are the measured values (docs/BENCHMARKS.md, "SLAM core", from frame 0) with margin:
# RGB-D 6.6 mm, stereo 7.3 mm on these 150 frames (0.049-0.073 over three start frames); fr1/rpy
# 100 frames 23.2 mm (the documented target: 30 mm); EuRoC micro 0.77 mm.
SIM_RGBD_ATE_M = 0.012
SIM_STEREO_ATE_M = 0.015
TUM_FR1_ATE_M = 0.030
EUROC_ATE_M = 0.005


def config_model(config: Path) -> Path:
    """The YOLO model a config masks with (dynamic.model, relative to the config file); the test
    skips when it is absent, so a test is gated on the file its run really loads."""
    dynamic = (yaml.safe_load(config.read_text()) or {}).get("dynamic") or {}
    model = (config.parent / str(dynamic.get("model", ""))).resolve()
    if not model.is_file():
        pytest.skip(f"{model} (dynamic.model of {config.name}) not found")
    return model


def require(model: Path) -> Path:
    if not model.is_file():
        pytest.skip(f"{model} not found")
    return model


def slam(binary: Path, config: Path, dataset: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [
            str(binary),
            "--config",
            str(config),
            "--dataset",
            str(dataset),
            "--out",
            str(out),
            "--sequential",
            *extra,
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def ate(groundtruth: Path, estimate: Path, frames: Path | None = None):
    evaluation, record = run_evaluation(
        EvalRequest(groundtruth, estimate, options=EvalOptions(), frames=frames, allow_duplicates=True)
    )
    return evaluation.metrics["ape_trans"].stats["rmse"], record


def simulated(factory, scenario: str, frames: int, stereo: bool = False) -> Path:
    """A generated sequence in a module-scoped temporary folder."""
    out = factory.mktemp("sim") / f"{scenario}_{'stereo' if stereo else 'rgbd'}"
    generate(SimRequest(out, scenario, "tum", frames=frames, stereo=stereo))
    return out


@pytest.fixture(scope="module")
def sim_rgbd(tmp_path_factory) -> Path:
    return simulated(tmp_path_factory, "ideal", 150)


@pytest.fixture(scope="module")
def sim_stereo(tmp_path_factory) -> Path:
    return simulated(tmp_path_factory, "ideal", 150, stereo=True)


def test_simulated_rgbd_tracks_every_frame_within_the_ate_threshold(binary, sim_rgbd, tmp_path):
    out = tmp_path / "run"
    slam(binary, sim_rgbd / "camera.yaml", sim_rgbd, out)
    rmse, record = ate(sim_rgbd / "groundtruth.txt", out / "CameraTrajectory.txt", sim_rgbd)
    assert rmse < SIM_RGBD_ATE_M
    assert record["coverage"]["fraction"] == 1.0
    run = json.loads((out / "run.json").read_text())
    assert run["summary"]["maps"] == 1 and run["summary"]["losses"] == 0
    assert all(frame["state"] == "OK" for frame in run["frames"])
    assert {"extract", "track", "total"} <= set(run["frames"][10]["times_ms"])
    assert_time_accounting(run)
    keyframes = (out / "KeyFrameTrajectory.txt").read_text().splitlines()
    assert 3 <= len(keyframes) == run["summary"]["keyframes"]
    ply = (out / "map.ply").read_text().splitlines()
    assert ply[0] == "ply" and any(line.startswith("element vertex") for line in ply[:5])


TRACK_STEPS = ("track_motion", "track_reference", "track_local_map", "track_optimise", "track_update")


def assert_time_accounting(run: dict) -> None:
    """The instrumented times add up: the tracking steps lie inside `track`, lock waits inside the
    steps' wall time, CPU time per frame is positive, every thread reported its CPU time."""
    slack_ms = 0.5  # the steps are timed one by one; `track` also has the bookkeeping between them
    for frame in run["frames"][1:]:
        times = frame["times_ms"]
        assert sum(times[step] for step in TRACK_STEPS) <= times["track"] + slack_ms, frame["index"]
        assert 0.0 <= times["lock_wait"] <= times["track"] + slack_ms
        assert frame["cpu_ms"] > 0.0 and frame["local_map"]["points"] > 0
        assert set(frame["locks"]) == {"shared", "exclusive"}
        assert frame["locks"]["shared"]["hold_ms"] > 0.0  # every tracked frame estimates under it
        for lock in frame["locks"].values():
            assert 0.0 <= lock["longest_hold_ms"] <= lock["hold_ms"]
    mapping_steps = ("cull_points", "triangulate", "fuse", "connections", "ba", "cull_keyframes")
    for keyframe in run["keyframes"]:
        assert keyframe["cpu_ms"] > 0.0 and keyframe["times_ms"]["exclusive_hold"] > 0.0
        exclusive = keyframe["locks"]["exclusive"]
        assert 0.0 < exclusive["longest_hold_ms"] <= exclusive["hold_ms"]
        times = keyframe["times_ms"]
        assert all(times[step] >= 0.0 for step in mapping_steps)
        assert sum(times[step] for step in mapping_steps) <= times["total"] + slack_ms
    # local BA's size: the window and what it solved (the first keyframe has no BA to run)
    sizes = [keyframe["ba"] for keyframe in run["keyframes"][1:]]
    assert all(size["keyframes"] >= 1 and size["points"] > 0 for size in sizes)
    assert all(size["observations"] >= size["points"] and size["iterations"] >= 1 for size in sizes)
    cpu = run["summary"]["cpu_seconds"]
    assert {"main", "process"} <= set(cpu) and cpu["process"] >= cpu["main"] > 0.0
    assert sum(v for k, v in cpu.items() if k != "process") <= cpu["process"] * 1.01


def test_simulated_stereo_within_the_ate_threshold(binary, sim_stereo, tmp_path):
    out = tmp_path / "run"
    slam(binary, sim_stereo / "camera.yaml", sim_stereo, out)
    rmse, record = ate(sim_stereo / "groundtruth.txt", out / "CameraTrajectory.txt", sim_stereo)
    assert rmse < SIM_STEREO_ATE_M
    assert record["coverage"]["fraction"] == 1.0


def test_sequential_runs_are_byte_identical(binary, sim_rgbd, tmp_path):
    for name in ("a", "b"):
        slam(binary, sim_rgbd / "camera.yaml", sim_rgbd, tmp_path / name, "--max-frames", "80")
    for output in ("CameraTrajectory.txt", "KeyFrameTrajectory.txt", "map.ply"):
        assert (tmp_path / "a" / output).read_bytes() == (tmp_path / "b" / output).read_bytes(), output


# The handheld scenario's seed 4 turns at up to 187 deg/s from its fourth frame (tools/stillpoint/sim/
# motion.py): the shortest generated sequence that shows the fast-handheld weakness (issue #21).
HANDHELD_SEED, HANDHELD_FRAMES = 4, 120
HANDHELD_MIN_TRACKED = 0.7  # measured 90 of 120 frames (lost at frame 3, a new map from 33), one map
HANDHELD_TARGET_ATE_M = 0.02  # the target on the handheld scenario


@pytest.fixture(scope="module")
def sim_handheld(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "handheld"
    generate(SimRequest(out, "handheld", "kinect", frames=HANDHELD_FRAMES, seed=HANDHELD_SEED))
    return out


def test_a_fast_handheld_burst_is_survived_in_one_map(binary, sim_handheld, tmp_path):
    out = tmp_path / "run"
    slam(binary, sim_handheld / "camera.yaml", sim_handheld, out, "--set", "loop.enabled=false")
    summary = json.loads((out / "run.json").read_text())["summary"]
    assert summary["maps"] == 1
    assert summary["tracked"] >= HANDHELD_MIN_TRACKED * HANDHELD_FRAMES


@pytest.mark.xfail(
    strict=True, reason="issue #21: frames of the burst are lost or accepted off (docs/BENCHMARKS.md)"
)
def test_a_fast_handheld_burst_is_tracked_whole_within_the_target(binary, sim_handheld, tmp_path):
    out = tmp_path / "run"
    slam(binary, sim_handheld / "camera.yaml", sim_handheld, out, "--set", "loop.enabled=false")
    rmse, _ = ate(sim_handheld / "groundtruth.txt", out / "CameraTrajectory.txt", sim_handheld)
    summary = json.loads((out / "run.json").read_text())["summary"]
    assert summary["tracked"] == HANDHELD_FRAMES and rmse <= HANDHELD_TARGET_ATE_M


def test_threaded_mode_runs_and_writes_every_output(binary, sim_rgbd, tmp_path):
    out = tmp_path / "threaded"
    result = subprocess.run(
        [
            str(binary),
            "--config",
            str(sim_rgbd / "camera.yaml"),
            "--dataset",
            str(sim_rgbd),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    rmse, _ = ate(sim_rgbd / "groundtruth.txt", out / "CameraTrajectory.txt")
    assert rmse < 2 * SIM_RGBD_ATE_M
    run = json.loads((out / "run.json").read_text())
    assert run["mode"] == "threaded"
    assert_time_accounting(run)
    assert {"reader", "mapping", "loop"} <= set(run["summary"]["cpu_seconds"])  # the threads' own


def build_hard_sequence(source: Path, out: Path) -> dict[str, float]:
    """Good frames, black frames, a frame without depth, a jump of about 90 degrees, 200
    textureless frames, then good frames again: a TUM-layout sequence with continuous stamps."""
    rgb = sorted((source / "rgb").glob("*.png"))
    depth = sorted((source / "depth").glob("*.png"))
    (out / "rgb").mkdir(parents=True)
    (out / "depth").mkdir()
    plan = [("frame", i) for i in range(40)] + [("black", 40)] * 5 + [("nodepth", 45)]
    plan += [("frame", i) for i in range(46, 60)]
    plan += [("frame", i) for i in range(300, 330)]  # after the route's first corner: ~90 deg away
    plan += [("plain", 0)] * 200 + [("frame", i) for i in range(330, 360)]
    grey = np.full(cv2.imread(str(rgb[0])).shape, 128, np.uint8)
    rgb_lines, depth_lines, marks = [], [], {}
    for n, (kind, i) in enumerate(plan):
        stamp = f"{n / 30:.6f}"
        colour = cv2.imread(str(rgb[i]))
        raw = cv2.imread(str(depth[i]), cv2.IMREAD_UNCHANGED)
        if kind == "black":
            colour = np.zeros_like(colour)
        elif kind == "nodepth":
            raw = np.zeros_like(raw)
        elif kind == "plain":
            colour, raw = grey, np.full_like(raw, 15000)  # a flat grey wall 3 m away
            marks.setdefault("plain_start", float(stamp))
            marks["plain_end"] = float(stamp)
        cv2.imwrite(str(out / "rgb" / f"{stamp}.png"), colour)
        cv2.imwrite(str(out / "depth" / f"{stamp}.png"), raw)
        rgb_lines.append(f"{stamp} rgb/{stamp}.png")
        depth_lines.append(f"{stamp} depth/{stamp}.png")
    (out / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (out / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    shutil.copyfile(source / "camera.yaml", out / "camera.yaml")
    return marks


def test_black_frames_missing_depth_a_jump_and_no_texture_do_not_stop_a_run(binary, tmp_path):
    source = tmp_path / "source"
    generate(SimRequest(source, "ideal", "tum", frames=360, jobs=0))
    hard = tmp_path / "hard"
    marks = build_hard_sequence(source, hard)
    out = tmp_path / "run"
    slam(binary, hard / "camera.yaml", hard, out)
    run = json.loads((out / "run.json").read_text())
    states = [frame["state"] for frame in run["frames"]]
    assert len(states) == 320
    assert "RECENTLY_LOST" in states and "LOST" in states
    assert run["summary"]["maps"] >= 2 and run["summary"]["losses"] >= 1
    after = [f for f in run["frames"] if f["t"] > marks["plain_end"]]
    assert sum(f["state"] == "OK" for f in after) >= 20  # a new map tracks the last part
    files = [p.name for p in out.glob("CameraTrajectory*.txt")]
    assert "CameraTrajectory.txt" in files and len(files) >= 2


def test_real_tum_fr1_rpy(binary, shared_datasets, tmp_path):
    config_model(ROOT / "configs" / "tum_fr1.yaml")  # the config's defaults: masking on
    dataset = shared_datasets / "tum_fr1_rpy_first100"
    out = tmp_path / "fr1"
    slam(binary, ROOT / "configs" / "tum_fr1.yaml", dataset, out)
    rmse, record = ate(dataset / "groundtruth.txt", out / "CameraTrajectory.txt", dataset)
    assert rmse < TUM_FR1_ATE_M
    assert record["coverage"]["fraction"] == 1.0


def test_real_euroc_stereo_tracks_all_pairs(binary, shared_datasets, tmp_path):
    config_model(ROOT / "configs" / "euroc.yaml")
    dataset = shared_datasets / "euroc_V1_01_easy_micro"
    out = tmp_path / "euroc"
    slam(binary, ROOT / "configs" / "euroc.yaml", dataset, out)
    rmse, record = ate(dataset / "gt" / "V101_gt_tum_evo.txt", out / "CameraTrajectory.txt", dataset)
    assert rmse < EUROC_ATE_M
    assert record["coverage"]["fraction"] == 1.0


@pytest.fixture(scope="module")
def sim_dynamic(tmp_path_factory) -> Path:
    return simulated(tmp_path_factory, "dynamic", 60)


@pytest.fixture(scope="module")
def sim_dynamic_stereo(tmp_path_factory) -> Path:
    return simulated(tmp_path_factory, "dynamic", 60, stereo=True)


def test_folder_masks_remove_the_people_and_missing_masks_are_named(binary, sim_dynamic, tmp_path):
    sequence = tmp_path / "dynamic"
    shutil.copytree(sim_dynamic, sequence)
    masked = [
        "--set",
        "dynamic.enabled=true",
        "--set",
        "dynamic.source=folder",
        "--set",
        f"dynamic.mask_folder={sequence / 'mask'}",
        "--set",
        "dynamic.dilation_px=0",
    ]
    out = tmp_path / "masked"
    slam(binary, sequence / "camera.yaml", sequence, out, *masked)
    frames = json.loads((out / "run.json").read_text())["frames"]
    masks = sorted((sequence / "mask").glob("*.png"))
    for frame, mask in zip(frames, masks):
        expected = float((cv2.imread(str(mask), cv2.IMREAD_GRAYSCALE) > 0).mean())
        assert frame["masked_area"] == pytest.approx(expected, abs=1e-6)
    assert sum(frame["masked_corners"] for frame in frames) > 0
    masks[10].unlink()
    result = subprocess.run(
        [
            str(binary),
            "--config",
            str(sequence / "camera.yaml"),
            "--dataset",
            str(sequence),
            "--out",
            str(tmp_path / "broken"),
            "--sequential",
            *masked,
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 1
    assert f"{masks[10].name}: no mask for frame" in result.stderr
    # what was tracked before the error is kept, and marked as the incomplete run it is
    broken = json.loads((tmp_path / "broken" / "run.json").read_text())
    assert broken["complete"] is False and "no mask for frame" in broken["reason"]
    assert broken["summary"]["frames"] == 10
    assert len((tmp_path / "broken" / "CameraTrajectory.txt").read_text().splitlines()) == 10


@pytest.fixture(scope="module")
def bonn_runs(binary, shared_datasets, tmp_path_factory) -> dict[str, Path]:
    """Bonn crowd with the config's defaults (masking on, sync), unmasked, and async (the
    deterministic --sequential stand-in): each run once, shared by the tests below."""
    config = ROOT / "configs" / "bonn.yaml"
    config_model(config)
    dataset = shared_datasets / "bonn_crowd_busy100"
    root = tmp_path_factory.mktemp("bonn")
    runs = {"sync": [], "plain": ["--set", "dynamic.enabled=false"]}
    runs["async"] = ["--set", "dynamic.policy=async"]
    for name, extra in runs.items():
        slam(binary, config, dataset, root / name, *extra)
    return {name: root / name for name in runs} | {"dataset": dataset, "config": config}


def test_yolo_masking_beats_unmasked_on_the_real_bonn_crowd(bonn_runs):
    dataset = bonn_runs["dataset"]
    plain, _ = ate(dataset / "groundtruth.txt", bonn_runs["plain"] / "CameraTrajectory.txt", dataset)
    masked, record = ate(dataset / "groundtruth.txt", bonn_runs["sync"] / "CameraTrajectory.txt", dataset)
    # measured: 0.155 m unmasked, 0.0129 m masked (raw marker ground truth); bounds with ~50 % margin
    assert masked < 0.2 * plain
    assert masked < 0.02
    assert record["coverage"]["fraction"] == 1.0
    frames = json.loads((bonn_runs["sync"] / "run.json").read_text())["frames"]
    assert min(frame["masked_area"] for frame in frames) > 0.0  # people in every frame


def test_masked_sequential_runs_repeat_byte_for_byte_on_bonn(binary, bonn_runs, tmp_path):
    for name, extra in (("sync", []), ("async", ["--set", "dynamic.policy=async"])):
        slam(binary, bonn_runs["config"], bonn_runs["dataset"], tmp_path / name, *extra)
        for output in ("CameraTrajectory.txt", "KeyFrameTrajectory.txt", "map.ply"):
            again = (tmp_path / name / output).read_bytes()
            assert again == (bonn_runs[name] / output).read_bytes(), (name, output)


def test_async_masks_stay_within_ten_percent_of_sync_on_the_same_frames(bonn_runs):
    dataset = bonn_runs["dataset"]
    sync, _ = ate(dataset / "groundtruth.txt", bonn_runs["sync"] / "CameraTrajectory.txt", dataset)
    lagged, _ = ate(dataset / "groundtruth.txt", bonn_runs["async"] / "CameraTrajectory.txt", dataset)
    frames = json.loads((bonn_runs["async"] / "run.json").read_text())["frames"]
    assert sum(frame["mask_frame"] < frame["index"] for frame in frames) > len(frames) / 2  # masks came late
    assert lagged <= 1.1 * sync  # measured 0.0138 vs 0.0129 m (1.07x)


def test_holding_late_points_keeps_a_person_filling_the_view_out_of_tracking(binary, bonn_runs, tmp_path):
    # Segmentations 6 frames late (the lagged stand-in): at the end of the excerpt one person fills
    # 80 % of the view. Without dynamic.hold_late_points (the default: its effect elsewhere is mixed,
    # docs/BENCHMARKS.md) tracking follows the person there (0.042 m, the last frames 12-13 cm
    # off); with it the points of keyframes made under carried masks wait for their own
    # segmentation: 0.0145 m.
    dataset = bonn_runs["dataset"]
    runs = {}
    for hold in ("false", "true"):
        runs[hold] = tmp_path / hold
        settings = [
            "dynamic.policy=async",
            "dynamic.sequential_lag_frames=6",
            f"dynamic.hold_late_points={hold}",
        ]
        slam(binary, bonn_runs["config"], dataset, runs[hold], *[a for s in settings for a in ("--set", s)])
    sync, _ = ate(dataset / "groundtruth.txt", bonn_runs["sync"] / "CameraTrajectory.txt", dataset)
    held, _ = ate(dataset / "groundtruth.txt", runs["true"] / "CameraTrajectory.txt", dataset)
    plain, _ = ate(dataset / "groundtruth.txt", runs["false"] / "CameraTrajectory.txt", dataset)
    assert held <= 1.3 * sync  # measured 0.0145 vs 0.0129 m (1.12x)
    assert plain > 2 * sync  # measured 0.042 m (3.2x): the failure the option is for


def mask_scores(truth_folder: Path, mask_folder: Path) -> tuple[list[float], list[float]]:
    """Per frame with people covering >= 2 % of the image: IoU and recall of the masks."""
    scores = score_masks(truth_folder, mask_folder, min_area=0.02)
    return list(scores.iou), list(scores.recall)


@pytest.mark.parametrize("camera", ["rgbd", "stereo"])
def test_async_masks_arrive_late_are_carried_to_each_frame_and_clean_the_map(
    binary, sim_dynamic, sim_dynamic_stereo, tmp_path, camera
):
    sequence = sim_dynamic if camera == "rgbd" else sim_dynamic_stereo
    out = tmp_path / "async"
    settings = ["dynamic.enabled=true", "dynamic.source=folder", f"dynamic.mask_folder={sequence / 'mask'}"]
    settings += ["dynamic.policy=async", "dynamic.sequential_lag_frames=4"]
    slam(
        binary,
        sequence / "camera.yaml",
        sequence,
        out,
        "--save-masks",
        *[a for s in settings for a in ("--set", s)],
    )
    frames = json.loads((out / "run.json").read_text())["frames"]
    sources = [frame["mask_frame"] for frame in frames]
    assert sources[:7] == [0, 0, 0, 0, 0, 1, 1]  # start-up frame at once, then a worker 4 frames behind
    # at most a lag while the worker is busy, plus a lag for a kept (keyframe) frame, plus the wait
    assert all(0 <= index - source <= 3 * 4 for index, source in enumerate(sources))
    assert sum(frame["times_ms"]["segment"] > 0 for frame in frames) < len(frames) / 3
    ious, recalls = mask_scores(sequence / "mask", out / "masks")
    assert len(ious) > 10
    assert np.median(recalls) > 0.9  # dense flow carries the masks onto the walking people
    assert all(frame["state"] == "OK" for frame in frames)


def test_yolo_masks_match_the_simulators_people(binary, sim_dynamic, shared_datasets, tmp_path):
    model = require(shared_datasets.parent / "models" / "yolo11n-seg-480x640-dq.onnx")
    settings = ["dynamic.enabled=true", f"dynamic.model={model}", "dynamic.input_width=640"]
    settings += ["dynamic.input_height=480"]
    result = subprocess.run(
        [
            str(segment_binary()),
            "--config",
            str(sim_dynamic / "camera.yaml"),
            *[a for s in settings for a in ("--set", s)],
            "--dataset",
            str(sim_dynamic),
            "--out",
            str(tmp_path / "seg"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    ious, _ = mask_scores(sim_dynamic / "mask", tmp_path / "seg" / "masks")
    assert len(ious) > 10
    assert np.median(ious) >= 0.7  # the target for people covering >= 2 % of the image


def test_yolo_masks_on_raw_stereo_come_from_the_rectified_left_image(binary, shared_datasets, tmp_path):
    config_model(ROOT / "configs" / "euroc.yaml")
    dataset = shared_datasets / "euroc_V1_01_easy_micro"
    out = tmp_path / "euroc"
    slam(
        binary,
        ROOT / "configs" / "euroc.yaml",
        dataset,
        out,
        "--max-frames",
        "12",
        "--set",
        "dynamic.enabled=true",
        "--save-masks",
    )
    frames = json.loads((out / "run.json").read_text())["frames"]
    assert [frame["mask_frame"] for frame in frames] == list(range(12))  # sync: each frame its own
    assert all(frame["times_ms"]["segment"] > 0 for frame in frames)
    first = cv2.imread(str(sorted((out / "masks").glob("*.png"))[0]), cv2.IMREAD_GRAYSCALE)
    assert first.shape == (480, 752)  # the rectified left image's size


def test_live_async_yolo_masking_on_the_real_bonn_crowd(binary, bonn_runs, tmp_path):
    dataset = bonn_runs["dataset"]
    config = bonn_runs["config"]
    # Threaded and paced like the live camera: segmentation lags, tracking never waits for it.
    result = subprocess.run(
        [
            str(binary),
            "--config",
            str(config),
            "--dataset",
            str(dataset),
            "--out",
            str(tmp_path / "async"),
            "--realtime",
            "--set",
            "dynamic.enabled=true",
            "--set",
            "dynamic.policy=async",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    error, _ = ate(dataset / "groundtruth.txt", tmp_path / "async" / "CameraTrajectory.txt", dataset)
    plain, _ = ate(dataset / "groundtruth.txt", bonn_runs["plain"] / "CameraTrajectory.txt", dataset)
    # Live runs differ: which frames the segmentation thread gets to decides how stale the masks of
    # the last frames are, where a person fills 80 % of the view (measured 0.014-0.045 m over
    # repeats, 0.0417 m on a CI machine; unmasked 0.146-0.168 m). The accuracy bound on async
    # masking itself is the deterministic test above (<= 1.1x sync); here: live masking removes
    # most of the people's damage.
    assert error < 0.5 * plain
    frames = json.loads((tmp_path / "async" / "run.json").read_text())["frames"]
    late = [frame for frame in frames if frame["mask_frame"] < frame["index"]]
    assert len(late) > len(frames) / 2  # most frames used an older, propagated mask
