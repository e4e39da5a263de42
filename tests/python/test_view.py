"""`stillpoint view`: the rerun recording of a finished run, read back with rerun's own reader."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from stillpoint.cli import main
from stillpoint.errors import StillpointError
from stillpoint.sim.generate import SimRequest, generate
from stillpoint.view.recording import ViewRequest, reference_in_slam_frame, save_recording
from stillpoint.view.run_data import load_run, read_features

pytestmark = pytest.mark.slow
FRAMES = 40
SERVE_TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def masked_run(binary, tmp_path_factory) -> tuple[Path, Path]:
    """A short simulated dynamic run masked with the simulator's exact masks, saving masks and
    features: (dataset, run folder)."""
    root = tmp_path_factory.mktemp("view")
    dataset = root / "sim"
    generate(SimRequest(dataset, "dynamic", "tum", frames=FRAMES))
    out = root / "run"
    settings = ["dynamic.enabled=true", "dynamic.source=folder", f"dynamic.mask_folder={dataset / 'mask'}"]
    command = [
        str(binary),
        "--config",
        str(dataset / "camera.yaml"),
        "--dataset",
        str(dataset),
        "--out",
        str(out),
    ]
    command += [
        "--sequential",
        "--save-masks",
        "--save-features",
        *[a for s in settings for a in ("--set", s)],
    ]
    result = subprocess.run(command, capture_output=True, text=True, check=False, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    return dataset, out


def entity_rows(rrd: Path) -> dict[str, dict[str, int]]:
    """Per entity path, per component column, the rows logged (rerun's own RRD reader)."""
    from rerun.chunk import RrdReader

    rows: dict[str, dict[str, int]] = {}
    for chunk in RrdReader(rrd).stream():
        entity = rows.setdefault(str(chunk.entity_path), {})
        for name in chunk.to_record_batch().schema.names:
            entity[name] = entity.get(name, 0) + chunk.num_rows
    return rows


def logged(rows: dict[str, dict[str, int]], entity: str, column: str) -> int:
    return max((count for name, count in rows[entity].items() if name.endswith(column)), default=0)


def test_the_recording_holds_the_run_as_run_json_counts_it(masked_run, tmp_path):
    dataset, run = masked_run
    rrd = tmp_path / "run.rrd"
    summary = save_recording(ViewRequest(run, dataset), rrd)
    record = json.loads((run / "run.json").read_text())
    frames, tracked = record["summary"]["frames"], record["summary"]["tracked"]
    assert (summary.frames, summary.images, summary.masks, summary.features) == (
        FRAMES,
        FRAMES,
        FRAMES,
        FRAMES,
    )
    rows = entity_rows(rrd)
    assert frames == FRAMES and tracked == FRAMES
    assert logged(rows, "/world/camera", "Transform3D:translation") == tracked
    keyframe_entities = [name for name in rows if name.startswith("/world/keyframes/")]
    assert len(keyframe_entities) == record["summary"]["keyframes"] == summary.keyframes
    assert logged(rows, "/world/camera/image", "EncodedImage:blob") == FRAMES
    assert logged(rows, "/world/camera/image/mask", "SegmentationImage:buffer") == FRAMES
    assert logged(rows, "/world/camera/image/keypoints", "Points2D:positions") == FRAMES
    assert logged(rows, "/series/tracking/inliers", "Scalars:scalars") == FRAMES
    assert "/world/reference" in rows and "/world/map" in rows and "/world/estimate/main" in rows
    assert not rrd.with_name("run.rrd.partial").exists()


def test_the_tracked_keypoints_are_those_run_json_counts(masked_run):
    _, run = masked_run
    features = read_features(run / "features.jsonl")
    frames = json.loads((run / "run.json").read_text())["frames"]
    assert sorted(features) == [frame["index"] for frame in frames]
    for frame in frames:
        kept = features[frame["index"]]
        assert len(kept.x) == frame["features"]
        tracked = int(kept.tracked.sum())
        # the inliers of the final pose are the keypoints with a map point (the first frame: all
        # points of the first keyframe)
        assert tracked == (frame["inliers"] if frame["index"] > 0 else tracked)
        assert kept.x.min() >= 0 and kept.x.max() < 640 and kept.y.min() >= 0 and kept.y.max() < 480


def test_the_reference_is_brought_into_the_slam_frame_exactly(masked_run):
    dataset, run = masked_run
    data = load_run(run)
    reference, ate = reference_in_slam_frame(data, dataset / "groundtruth.txt", "none")
    estimate = data.trajectories["main"].positions_xyz
    # the simulator's frames and the run's are the same stamps: the aligned reference lies on the
    # estimate to within the ATE
    error = np.linalg.norm(reference[: len(estimate)] - estimate, axis=1)
    assert ate is not None and ate < 0.02
    assert np.sqrt(np.mean(error**2)) == pytest.approx(ate, rel=1e-6)


def test_view_refuses_what_is_not_a_run_and_a_dataset_of_another_run(masked_run, tmp_path, capsys):
    _, run = masked_run
    assert main.main(["view", str(tmp_path), "--save", str(tmp_path / "x.rrd")]) == 1
    assert "no run.json here" in capsys.readouterr().err
    other = tmp_path / "other"
    generate(SimRequest(other, "ideal", "tum", frames=3))
    shifted = other / "rgb.txt"  # the same images 100 s later: not this run's
    shifted.write_text(
        "\n".join(
            f"{float(line.split()[0]) + 100:.6f} {' '.join(line.split()[1:])}"
            if not line.startswith("#")
            else line
            for line in shifted.read_text().splitlines()
        )
    )
    code = main.main(["view", str(run), "--dataset", str(other), "--save", str(tmp_path / "y.rrd")])
    assert code == 1
    assert "none of its image stamps matches" in capsys.readouterr().err
    assert not (tmp_path / "y.rrd").exists() and not (tmp_path / "y.rrd.partial").exists()


def test_a_features_file_of_another_version_is_refused_by_name(tmp_path):
    path = tmp_path / "features.jsonl"
    path.write_text('{"format": "stillpoint-features", "version": 99}\n')
    with pytest.raises(StillpointError, match="version 99"):
        read_features(path)
    path.write_text('{"format": "stillpoint-features", "version": 1}\n{"frame": 0, "x": [1]}\n')
    with pytest.raises(StillpointError, match=":2: not a frame's features"):
        read_features(path)


def test_without_a_display_view_says_to_save_or_serve(masked_run, monkeypatch, capsys):
    _, run = masked_run
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main.main(["view", str(run)]) == 1
    assert "--save FILE.rrd" in capsys.readouterr().err


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_starts_the_web_viewer_on_localhost_and_stops_on_ctrl_c(masked_run):
    dataset, run = masked_run
    web, grpc = free_port(), free_port()
    stillpoint = Path(sys.executable).with_name("stillpoint")
    command = [str(stillpoint), "view", str(run), "--dataset", str(dataset), "--serve"]
    server = subprocess.Popen(
        [*command, "--web-port", str(web), "--grpc-port", str(grpc)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        ready = server.stdout.readline()  # "serving ...": the recording is complete
        assert ready.startswith("serving 40 frames"), ready + server.stderr.read()
        assert f"http://127.0.0.1:{web}/" in server.stdout.readline()
        deadline = time.monotonic() + SERVE_TIMEOUT_S
        page = None
        while page is None and time.monotonic() < deadline and server.poll() is None:
            try:
                page = urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=2).read()
            except OSError:
                time.sleep(0.5)
        assert page is not None, server.stderr.read() if server.poll() is not None else "no answer"
        assert b"<html" in page.lower() or b"rerun" in page.lower()
    finally:
        server.send_signal(signal.SIGINT)
        out, err = server.communicate(timeout=30)
    assert server.returncode == 0, out + err
