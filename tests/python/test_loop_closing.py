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


# People at the places loop closing looks at: the route's start (and so its revisit) looks at the
# far wall with two people standing either side of its poster, and the same person (one texture,
# one size) stands at two other places of the lap, seen from as close at frames ~330 and ~750.
# Masked with the simulator's exact masks, their features never reach a keyframe, so the revisit
# is still recognised from the background around them and the person seen twice proposes nothing.
PERSON = {"texture": "person:astronaut", "width": 0.9, "bottom": 0.85, "top": 1.75, "speed": 0.0}
PEOPLE_AT_THE_START = ((8.6, 1.1), (8.6, 2.9))
THE_SAME_PERSON_ELSEWHERE = ((8.1, 7.2), (2.0, 0.8))
PEOPLE_FRAMES_AFTER_THE_LAP = 90  # the revisit is at ~0.97 lap; its confirmations follow it


@pytest.fixture(scope="module")
def people_lap(tmp_path_factory) -> tuple[Path, int]:
    folder = tmp_path_factory.mktemp("people_loop")
    scene = yaml.safe_load(route_scene(folder).read_text())
    places = PEOPLE_AT_THE_START + THE_SAME_PERSON_ELSEWHERE
    scene["casts"]["static_people"] = {"agents": [{**PERSON, "path": [list(place)]} for place in places]}
    path = folder / "people_route.yaml"
    path.write_text(yaml.safe_dump(scene))
    lap = lap_frames(path)
    out = folder / "people_lap"
    generate(SimRequest(out, "static_people", "tum", frames=lap + PEOPLE_FRAMES_AFTER_THE_LAP, scene=path))
    return out, lap


def keyframe_keypoints_on_people(dataset: Path, out: Path, run: dict) -> int:
    """How many keypoints of the frames that became keyframes lie on a person (exact masks)."""
    import cv2

    keyframe_frames = {keyframe["frame"] for keyframe in run["keyframes"]}
    masks = [
        dataset / "mask" / Path(line.split()[1]).name
        for line in (dataset / "rgb.txt").read_text().splitlines()
        if line.strip() and line[0] != "#"
    ]
    on_people = 0
    for line in (out / "features.jsonl").read_text().splitlines()[1:]:
        record = json.loads(line)
        if record["frame"] not in keyframe_frames:
            continue
        mask = cv2.imread(str(masks[record["frame"]]), cv2.IMREAD_UNCHANGED)
        columns = np.clip(np.round(record["x"]).astype(int), 0, mask.shape[1] - 1)
        rows = np.clip(np.round(record["y"]).astype(int), 0, mask.shape[0] - 1)
        on_people += int(np.count_nonzero(mask[rows, columns]))
    return on_people


def test_a_place_revisited_with_people_standing_in_it_closes_its_loop_and_no_person_makes_one(
    binary, people_lap, tmp_path
):
    dataset, lap = people_lap
    masks = ["--set", "dynamic.enabled=true", "--set", "dynamic.source=folder"]
    masks += ["--set", f"dynamic.mask_folder={dataset / 'mask'}"]
    run = slam(binary, dataset, tmp_path / "out", "--sequential", "--save-features", *masks)
    assert run["summary"]["losses"] == 0 and run["summary"]["maps"] == 1, run_summary(run)
    # No feature on a person reached a keyframe, so none is in the database.
    assert keyframe_keypoints_on_people(dataset, tmp_path / "out", run) == 0
    loops = run["loops"]
    assert loops, "the revisit of the start, with its people, closed no loop: " + run_summary(run)
    centres = true_centres(dataset)
    for loop in loops:
        distance = np.linalg.norm(centres[loop["frame"]] - centres[loop["candidate_frame"]])
        assert distance < TRUE_LOOP_DISTANCE_M, f"false loop: {loop['frame']} -> {loop['candidate_frame']}"
    assert 0.8 * lap <= loops[0]["frame"] and loops[0]["candidate_frame"] < 0.2 * lap, run_summary(run)
    assert ate(dataset, tmp_path / "out") < ATE_WITH_LOOPS_M, run_summary(run)


# Perceptual aliasing, rendered: tools/stillpoint/sim/scenes/twin_rooms.yaml is two identical
# rooms side by side; the route drives room A's first leg, crosses to room B and drives B's copy of
# it (the same images 10 m away), then returns to its start. Measured (docs/BENCHMARKS.md, "Loop
# closing"): with the drift check 0 false loops and the revisit closed at frame 1689 (0.033 m);
# without it the first false loop closes at frame 711 (B's leg taken for A's, 9.8 m correction).
TWIN_ROOMS = ROOT / "tools" / "stillpoint" / "sim" / "scenes" / "twin_rooms.yaml"
TWIN_FRAMES_AFTER_THE_LAP = 90
TWIN_ATE_M = 0.06
TWIN_DIVIDER_X_M = 10.0  # room A is x < 10 m, room B x > 10 m
NO_DRIFT_CHECK = 10.0  # loop.max_drift_ratio: any correction passes
TWIN_CONTROL_FRAMES = 800  # the control run stops once B's leg has been driven


@pytest.fixture(scope="module")
def twin_rooms(tmp_path_factory) -> tuple[Path, int]:
    lap = lap_frames(TWIN_ROOMS)
    out = tmp_path_factory.mktemp("twin_rooms") / "twin_rooms"
    generate(SimRequest(out, "ideal", "tum", frames=lap + TWIN_FRAMES_AFTER_THE_LAP, scene=TWIN_ROOMS))
    return out, lap


def test_the_twin_room_closes_no_loop_and_the_true_revisit_does(binary, twin_rooms, tmp_path):
    dataset, lap = twin_rooms
    centres = true_centres(dataset)
    run = slam(binary, dataset, tmp_path / "out", "--sequential")
    assert run["summary"]["losses"] == 0 and run["summary"]["maps"] == 1, run_summary(run)
    false = [
        loop
        for loop in run["loops"]
        if np.linalg.norm(centres[loop["frame"]] - centres[loop["candidate_frame"]]) >= TRUE_LOOP_DISTANCE_M
    ]
    assert not false, run_summary(run)
    assert run["loops"] and run["loops"][0]["frame"] >= 0.9 * lap, run_summary(run)
    assert ate(dataset, tmp_path / "out") < TWIN_ATE_M, run_summary(run)

    # The control: the same images without the drift check make room B's leg a loop with room A's
    # (so the rooms do alias, and the check is what keeps them apart).
    control = slam(
        binary,
        dataset,
        tmp_path / "control",
        "--sequential",
        "--max-frames",
        str(TWIN_CONTROL_FRAMES),
        "--set",
        f"loop.max_drift_ratio={NO_DRIFT_CHECK}",
    )
    room_b_for_a = [
        loop
        for loop in control["loops"]
        if centres[loop["frame"]][0] > TWIN_DIVIDER_X_M > centres[loop["candidate_frame"]][0]
    ]
    assert room_b_for_a, run_summary(control)
