"""Loop closing end to end (stillpoint-slam --sequential with the default vocabulary) on a generated
multi-lap route with exact ground truth: the first revisit closes a loop, every loop closed joins
two views of the same place, and the corrected trajectory beats the uncorrected one."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from stillpoint.core.evaluation import EvalOptions
from stillpoint.runner.evaluate import EvalRequest, run_evaluation
from stillpoint.sim.generate import SimRequest, generate
from stillpoint.sim.motion import CameraPath
from stillpoint.sim.scene import DEFAULT_SCENE, parse_scene

pytestmark = pytest.mark.slow  # every test here runs SLAM over a sequence

ROOT = Path(__file__).resolve().parents[2]
FPS = 30.0
ROUTE_SPEED_M_S = 0.75  # the packaged room's route, driven faster: one lap in ~29 s
LAPS = 1.25
# A loop joins two keyframes whose true camera centres are this close (a revisit of the same
# place: the route passes the same corner within centimetres; anything farther is a false loop).
TRUE_LOOP_DISTANCE_M = 1.0
# Measured on this sequence (docs/BENCHMARKS.md, "Loop closing"): sequential with loops 0.0118 m,
# without 0.0411 m; the bound leaves margin for the platform.
ATE_WITH_LOOPS_M = 0.020
# Threaded runs depend on how far local mapping keeps up (local BA yields to newer keyframes), and so
# on the machine's load: 0.012-0.016 m on a quiet machine, 0.012-0.018 m with four runs and a busy
# loop sharing the 2 cores (docs/BENCHMARKS.md, "Loop closing"). Before keyframe culling kept the
# only link between its neighbours, loaded runs split the map at a fast turn and global BA broke it
# there (0.03-0.05 m, once 0.166 m in CI).
THREADED_ATE_M = 0.03


def run_summary(run: dict) -> str:
    """What a failed assertion shows of a run: enough to tell a lost track from a bad loop or merge."""
    keys = ("frame", "candidate_frame", "correction", "global_ba", "from_map")
    loops = [{k: loop.get(k) for k in keys} for loop in run["loops"] + run.get("merges", [])]
    return json.dumps({"summary": run["summary"], "loops": loops})


def route_scene(folder: Path) -> Path:
    scene = yaml.safe_load(DEFAULT_SCENE.read_text())
    scene["route"]["speed"] = ROUTE_SPEED_M_S
    path = folder / "fast_route.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def lap_frames(scene: Path) -> int:
    return round(CameraPath(parse_scene(yaml.safe_load(scene.read_text()), scene).route).duration * FPS)


@pytest.fixture(scope="module")
def multi_lap(tmp_path_factory) -> tuple[Path, int]:
    folder = tmp_path_factory.mktemp("loop")
    scene = route_scene(folder)
    lap = lap_frames(scene)
    out = folder / "multi_lap"
    generate(SimRequest(out, "ideal", "tum", frames=round(LAPS * lap), scene=scene))
    return out, lap


def slam(binary: Path, dataset: Path, out: Path, *extra: str) -> dict:
    command = [
        str(binary),
        "--config",
        str(dataset / "camera.yaml"),
        "--dataset",
        str(dataset),
        "--out",
        str(out),
    ]
    result = subprocess.run([*command, *extra], capture_output=True, text=True, check=False, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads((out / "run.json").read_text())


def ate(dataset: Path, out: Path) -> float:
    evaluation, _ = run_evaluation(
        EvalRequest(
            dataset / "groundtruth.txt", out / "CameraTrajectory.txt", options=EvalOptions(), frames=dataset
        )
    )
    return evaluation.metrics["ape_trans"].stats["rmse"]


def true_centres(dataset: Path) -> list[np.ndarray]:
    """Per frame of rgb.txt, the true camera centre (the generator writes one pose per frame)."""
    poses = {}
    for line in (dataset / "groundtruth.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            values = line.split()
            poses[values[0]] = np.array([float(v) for v in values[1:4]])
    stamps = [
        line.split()[0]
        for line in (dataset / "rgb.txt").read_text().splitlines()
        if line.strip() and line[0] != "#"
    ]
    return [poses[stamp] for stamp in stamps]


@pytest.fixture(scope="module")
def runs(binary, multi_lap, tmp_path_factory) -> dict[str, tuple[Path, dict]]:
    dataset, _ = multi_lap
    folder = tmp_path_factory.mktemp("loop_runs")
    out = {}
    for name, extra in (("loops", ()), ("no_loops", ("--set", "loop.enabled=false"))):
        out[name] = (folder / name, slam(binary, dataset, folder / name, "--sequential", *extra))
    return out


def test_the_first_revisit_closes_a_loop_and_every_loop_is_true(multi_lap, runs):
    dataset, lap = multi_lap
    _, run = runs["loops"]
    assert run["summary"]["losses"] == 0 and run["summary"]["maps"] == 1
    loops = run["loops"]
    assert loops, "no loop closed on a route that returns to its start"
    assert run["summary"]["loops"] == len(loops)
    centres = true_centres(dataset)
    for loop in loops:
        distance = np.linalg.norm(centres[loop["frame"]] - centres[loop["candidate_frame"]])
        assert distance < TRUE_LOOP_DISTANCE_M, f"false loop: {loop}"
        assert loop["global_ba"]["applied"], loop
    # The first loop comes with the first revisit: within the last fifth of the first lap (the
    # route's start is in view before the lap ends) or just after it.
    assert 0.8 * lap <= loops[0]["frame"] <= 1.1 * lap, (loops[0]["frame"], lap)
    assert loops[0]["candidate_frame"] < 0.2 * lap


def test_loop_closing_corrects_the_drift(multi_lap, runs):
    dataset, _ = multi_lap
    with_loops = ate(dataset, runs["loops"][0])
    without = ate(dataset, runs["no_loops"][0])
    assert with_loops < ATE_WITH_LOOPS_M
    assert with_loops < 0.75 * without, (with_loops, without)
    # Revisited places are fused, not mapped again.
    assert runs["loops"][1]["summary"]["keyframes"] < runs["no_loops"][1]["summary"]["keyframes"]
    assert runs["no_loops"][1]["loops"] == []


def test_sequential_runs_with_a_loop_repeat_byte_for_byte(binary, multi_lap, runs, tmp_path):
    dataset, _ = multi_lap
    first, _ = runs["loops"]
    slam(binary, dataset, tmp_path / "again", "--sequential")
    for output in ("CameraTrajectory.txt", "KeyFrameTrajectory.txt", "map.ply"):
        assert (first / output).read_bytes() == (tmp_path / "again" / output).read_bytes(), output


def test_threaded_runs_close_the_loop_with_global_ba_beside_tracking(binary, multi_lap, tmp_path):
    dataset, _ = multi_lap
    run = slam(binary, dataset, tmp_path / "threaded")
    assert run["mode"] == "threaded" and run["complete"]
    assert run["summary"]["losses"] == 0 and run["summary"]["maps"] == 1, run_summary(run)
    assert run["loops"], "the threaded run closed no loop"
    assert all(loop["global_ba"] is not None for loop in run["loops"])
    assert ate(dataset, tmp_path / "threaded") < THREADED_ATE_M, run_summary(run)


# Map merging: 2 s of black frames in the middle of the first lap (tracking lost for good; the
# place after them is new to map 0, so map 1 starts), then the route goes on and returns to its
# start, which map 0 knows: the two maps are merged there.
BLACKOUT_FIRST, BLACKOUT_FRAMES = 300, 60
# The merged run is compared with the run without the blackout and without loop closing: the
# blackout removes the only constraint across its 2 s (nothing sees both sides), so what a merge
# can give back is one map with odometry-level drift; the run with loop closing, which keeps that
# constraint, reaches 0.012 m (docs/BENCHMARKS.md, "Map merging").
MERGED_ATE_RATIO = 1.5
# Threaded runs differ in when local mapping gets to a keyframe, and so in which keyframe the merge
# is taken on: 0.018-0.036 m over 11 runs on a quiet machine since merge confirmations must agree
# with the correction (before: 3 of 13 runs at 0.16-0.46 m; docs/BENCHMARKS.md, "Map merging").
# The bound leaves room for a loaded machine.
THREADED_MERGED_ATE_M = 0.08


@pytest.fixture(scope="module")
def blackout(multi_lap, tmp_path_factory) -> Path:
    from test_relocalisation import splice

    dataset, _ = multi_lap
    frames = len(true_centres(dataset))
    out = tmp_path_factory.mktemp("blackout") / "blackout"
    splice(dataset, out, [(0, BLACKOUT_FIRST), BLACKOUT_FRAMES, (BLACKOUT_FIRST + BLACKOUT_FRAMES, frames)])
    return out


@pytest.mark.parametrize("mode", ["sequential", "threaded"])
def test_a_map_started_after_a_blackout_is_merged_into_the_first_one(
    binary, multi_lap, blackout, runs, tmp_path, mode
):
    extra = ["--sequential"] if mode == "sequential" else []
    run = slam(binary, blackout, tmp_path / "out", *extra)
    frames = run["frames"]
    new_map = [f for f in frames if f["map"] == 1]
    assert new_map and new_map[0]["index"] >= BLACKOUT_FIRST + BLACKOUT_FRAMES, run_summary(run)
    assert run["summary"]["maps"] == 1 and run["summary"]["merges"] == 1, run_summary(run)
    merge = run["merges"][0]
    assert (merge["from_map"], merge["map"], merge["frame_kept"]) == (0, 1, "from_map"), merge
    assert merge["moved"]["keyframes"] > 0 and merge["welding"]["keyframes"] > 0, merge
    # Every tracked frame, before the blackout and after it, is in the one trajectory.
    tracked = sum(f["state"] == "OK" for f in frames)
    assert all(f["state"] == "OK" for f in new_map)
    trajectory = (tmp_path / "out" / "CameraTrajectory.txt").read_text().splitlines()
    assert len([line for line in trajectory if line and line[0] != "#"]) == tracked
    assert not list((tmp_path / "out").glob("CameraTrajectory_map*.txt"))
    merged = ate(blackout, tmp_path / "out")
    if mode == "threaded":
        assert merged < THREADED_MERGED_ATE_M, (merged, run_summary(run))
        return
    odometry = ate(multi_lap[0], runs["no_loops"][0])
    assert merged <= MERGED_ATE_RATIO * odometry, (merged, odometry, run_summary(run))
