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


def masked_slam(binary: Path, dataset: Path, out: Path, *extra: str) -> dict:
    """stillpoint-slam on a simulated sequence masked with its exact masks; its run.json."""
    settings = ["dynamic.enabled=true", "dynamic.source=folder", f"dynamic.mask_folder={dataset / 'mask'}"]
    command = [str(binary), "--config", str(dataset / "camera.yaml"), "--dataset", str(dataset)]
    command += ["--out", str(out), *extra, *[a for s in settings for a in ("--set", s)]]
    result = subprocess.run(command, capture_output=True, text=True, check=False, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads((out / "run.json").read_text())


@pytest.fixture(scope="module")
def masked_run(binary, tmp_path_factory) -> tuple[Path, Path]:
    """A short simulated dynamic run masked with the simulator's exact masks, saving masks and
    features: (dataset, run folder)."""
    root = tmp_path_factory.mktemp("view")
    dataset = root / "sim"
    generate(SimRequest(dataset, "dynamic", "tum", frames=FRAMES))
    out = root / "run"
    masked_slam(binary, dataset, out, "--sequential", "--save-masks", "--save-features")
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
    assert logged(rows, "/world/camera/image/mask", "EncodedImage:blob") == FRAMES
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


def stream_run(binary: Path, dataset: Path, out: Path, socket_path: Path) -> dict:
    """A threaded (not --sequential) masked run streaming to `socket_path`; its run.json."""
    return masked_slam(binary, dataset, out, "--stream", str(socket_path))


def test_a_live_viewer_that_keeps_up_receives_every_frame(binary, masked_run, tmp_path):
    dataset, _ = masked_run
    socket_path, rrd = tmp_path / "live.sock", tmp_path / "live.rrd"
    stillpoint = Path(sys.executable).with_name("stillpoint")
    viewer = subprocess.Popen(
        [str(stillpoint), "view", "--live", str(socket_path), "--save", str(rrd)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        assert viewer.stdout.readline().startswith(f"listening on {socket_path}")
        run = stream_run(binary, dataset, tmp_path / "run", socket_path)
        out, err = viewer.communicate(timeout=120)  # the end record ends it
    finally:
        viewer.kill()
    assert viewer.returncode == 0, err
    assert run["summary"]["stream"] == {"socket": str(socket_path), "sent": FRAMES + 1, "dropped": 0}
    assert f"the run ended: {FRAMES} frames received, 0 missing, 0 dropped by the sender" in out
    rows = entity_rows(rrd)
    assert logged(rows, "/world/camera", "Transform3D:translation") == run["summary"]["tracked"]
    assert logged(rows, "/world/camera/image/keypoints", "Points2D:positions") == FRAMES
    assert logged(rows, "/world/camera/image/mask", "EncodedImage:blob") > 0  # people in view
    keyframes = [name for name in rows if name.startswith("/world/keyframes/")]
    assert len(keyframes) == run["summary"]["keyframes"]
    assert not socket_path.exists()


def test_a_receiver_that_stops_reading_or_is_absent_loses_records_but_not_the_run(
    binary, masked_run, tmp_path
):
    import socket as sockets

    dataset, _ = masked_run
    idle = sockets.socket(sockets.AF_UNIX, sockets.SOCK_DGRAM)
    idle.bind(str(tmp_path / "idle.sock"))  # bound, never read: its queue fills, then records drop
    try:
        run = stream_run(binary, dataset, tmp_path / "idle", tmp_path / "idle.sock")
    finally:
        idle.close()
    stream = run["summary"]["stream"]
    assert stream["dropped"] > 0 and stream["sent"] > 0 and stream["sent"] + stream["dropped"] == FRAMES + 1
    assert run["summary"]["tracked"] == FRAMES and run["complete"] is True
    absent = stream_run(binary, dataset, tmp_path / "absent", tmp_path / "nobody.sock")["summary"]["stream"]
    assert absent == {"socket": str(tmp_path / "nobody.sock"), "sent": 0, "dropped": FRAMES + 1}


def test_stream_masks_come_back_from_their_row_runs_and_other_versions_are_refused(tmp_path):
    import socket as sockets

    from stillpoint.view.live import bind_socket, mask_from_runs, records

    mask = mask_from_runs([8, 3], [1, 2, 3, 2, 7, 1])
    assert mask.shape == (3, 8) and mask.sum() == 4 and mask[1, 2:5].all() and mask[2, 7]
    receiver = bind_socket(tmp_path / "v.sock")
    sender = sockets.socket(sockets.AF_UNIX, sockets.SOCK_DGRAM)
    sender.sendto(b'{"format": "stillpoint-stream", "version": 9, "type": "frame"}', str(tmp_path / "v.sock"))
    with pytest.raises(StillpointError, match="version 9"):
        next(records(receiver))
    (tmp_path / "file").write_text("not a socket")
    with pytest.raises(StillpointError, match="is not a socket"):
        bind_socket(tmp_path / "file")
