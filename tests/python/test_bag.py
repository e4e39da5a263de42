"""Bags to datasets with real bag libraries: round trips in all three formats, presets, bad input."""

from __future__ import annotations

import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest

from fixtures import write_tum
from stillpoint.bag.convert import ConvertRequest, convert
from stillpoint.bag.info import bag_info
from stillpoint.bag.write import KINDS, BagWriter
from stillpoint.cli import main as cli
from stillpoint.errors import StillpointError

FX, FY, CX, CY = 50.0, 50.0, 32.0, 24.0
SUFFIX = {"ros1": "rec.bag", "ros2-sqlite3": "rec_ros2", "mcap": "rec.mcap"}


def ns(stamp_text: str) -> int:
    whole, fraction = stamp_text.split(".")
    return int(whole) * 1_000_000_000 + int(fraction.ljust(9, "0"))


def tum_bag(dataset: Path, path: Path, kind: str) -> Path:
    """The fixture's frames as TUM's bags publish them: rgb8 colour, 32FC1 depth in metres,
    camera_info, and the ground truth on /tf (/world -> /kinect)."""
    rgb = [
        line.split() for line in (dataset / "rgb.txt").read_text().splitlines() if not line.startswith("#")
    ]
    depth = [
        line.split() for line in (dataset / "depth.txt").read_text().splitlines() if not line.startswith("#")
    ]
    gt = [line.split() for line in (dataset / "groundtruth.txt").read_text().splitlines()]
    with BagWriter(path, kind) as bag:
        for (t, name), (td, dname), pose in zip(rgb, depth, gt):
            colour = cv2.cvtColor(cv2.imread(str(dataset / name)), cv2.COLOR_BGR2RGB)
            bag.write("/camera/rgb/image_color", bag.image(ns(t), colour, "rgb8"), ns(t))
            metres = cv2.imread(str(dataset / dname), cv2.IMREAD_UNCHANGED).astype(np.float32) / 5000.0
            bag.write("/camera/depth/image", bag.image(ns(td), metres, "32FC1"), ns(td))
            bag.write("/camera/rgb/camera_info", bag.camera_info(ns(t), 64, 48, [FX, FY, CX, CY]), ns(t))
            values = [float(v) for v in pose[1:]]
            bag.write(
                "/tf",
                bag.tf([bag.transform(ns(pose[0]), "/world", "/kinect", values[:3], values[3:])]),
                ns(pose[0]),
            )
    return path


@pytest.fixture
def dataset(tmp_path) -> Path:
    return write_tum(tmp_path / "source", frames=6)


@pytest.mark.parametrize("kind", KINDS)
def test_rgbd_round_trip_is_exact(dataset, tmp_path, kind, binary):
    bag = tum_bag(dataset, tmp_path / SUFFIX[kind], kind)
    out = tmp_path / "converted"
    record = convert(ConvertRequest(bag, out, preset="tum"))
    assert record["frames"] == 6 and record["poses"] == 6 and record["dropped"] == {}
    source_rgb = sorted((dataset / "rgb").glob("*.png"))
    converted_rgb = sorted((out / "rgb").glob("*.png"))
    assert [ns(p.stem) for p in converted_rgb] == [ns(p.stem) for p in source_rgb]  # stamps exact
    for a, b in zip(source_rgb, converted_rgb):
        assert np.array_equal(cv2.imread(str(a)), cv2.imread(str(b)))
    for a, b in zip(sorted((dataset / "depth").glob("*.png")), sorted((out / "depth").glob("*.png"))):
        assert ns(a.stem) == ns(b.stem)
        assert np.array_equal(
            cv2.imread(str(a), cv2.IMREAD_UNCHANGED), cv2.imread(str(b), cv2.IMREAD_UNCHANGED)
        )
    source_gt = [line.split() for line in (dataset / "groundtruth.txt").read_text().splitlines()]
    converted_gt = [line.split() for line in (out / "groundtruth.txt").read_text().splitlines()[1:]]
    assert [ns(row[0]) for row in converted_gt] == [ns(row[0]) for row in source_gt]
    assert np.allclose(
        [[float(v) for v in r[1:]] for r in converted_gt], [[float(v) for v in r[1:]] for r in source_gt]
    )
    config = (out / "camera.yaml").read_text()
    for key, value in (("fx", FX), ("fy", FY), ("cx", CX), ("cy", CY), ("width", 64), ("height", 48)):
        assert f"  {key}: {value!r}" in config
    assert "depth_factor: 5000.0" in config
    result = subprocess.run(
        [str(binary), "--config", str(out / "camera.yaml"), "--dataset", str(out), "--dry-run"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "frames:       6" in result.stdout and "ground truth: yes" in result.stdout


def stereo_bag(path: Path, kind: str, frames: int = 4, unpaired: bool = False) -> Path:
    rng = np.random.default_rng(3)
    baseline = 0.12
    topics = ("/zed2i/zed_node/left/image_rect_color", "/zed2i/zed_node/right/image_rect_color")
    with BagWriter(path, kind) as bag:
        for i in range(frames):
            t = 2_000_000_000 + i * 100_000_000
            for topic in topics:
                image = rng.integers(0, 256, (48, 64, 4), dtype=np.uint8)
                bag.write(topic, bag.image(t, image, "bgra8"), t)
            if unpaired:
                bag.write(
                    topics[0],
                    bag.image(t + 50_000_000, rng.integers(0, 256, (48, 64, 4), dtype=np.uint8), "bgra8"),
                    t + 50_000_000,
                )
            for side, tx in (("left", 0.0), ("right", -FX * baseline)):
                p = [FX, 0.0, CX, tx, 0.0, FY, CY, 0.0, 0.0, 0.0, 1.0, 0.0]
                bag.write(
                    f"/zed2i/zed_node/{side}/camera_info",
                    bag.camera_info(t, 64, 48, [FX, FY, CX, CY], p=p),
                    t,
                )
            bag.write("/zed2i/zed_node/odom", bag.odometry(t, (0.1 * i, 0.0, 0.0), (0, 0, 0, 1)), t)
            bag.write("/zed2i/zed_node/imu/data", bag.imu(t, (0.0, 0.1, 0.0), (0.0, 0.0, 9.81)), t)
    return path


@pytest.mark.parametrize("kind", KINDS)
def test_zed2i_stereo_preset(tmp_path, kind, binary):
    out = tmp_path / "stereo"
    record = convert(
        ConvertRequest(stereo_bag(tmp_path / SUFFIX[kind], kind, unpaired=True), out, preset="zed2i")
    )
    assert record["frames"] == 4 and record["poses"] == 4 and record["imu_samples"] == 4
    assert sum(record["dropped"].values()) == 4  # the unpaired left images, reported
    config = (out / "camera.yaml").read_text()
    assert "rectified: true" in config and "baseline: 0.12" in config
    assert len((out / "imu.csv").read_text().splitlines()) == 5
    result = subprocess.run(
        [str(binary), "--config", str(out / "camera.yaml"), "--dataset", str(out), "--dry-run"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert "4 stereo pairs" in result.stdout and "baseline 0.1200 m" in result.stdout


def test_realsense_preset_keeps_millimetre_depth_and_compressed_images(tmp_path):
    rng = np.random.default_rng(5)
    path = tmp_path / "rs.mcap"
    depths, colours = [], []
    with BagWriter(path, "mcap") as bag:
        for i in range(3):
            t = 5_000_000_000 + i * 33_000_000
            colour = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
            colours.append(colour)
            _, png = cv2.imencode(".png", colour)
            bag.write("/camera/color/image_raw", bag.compressed(t, png.tobytes(), "bgr8; png compressed"), t)
            depth = rng.integers(0, 10000, (48, 64), dtype=np.uint16)
            depths.append(depth)
            _, dpng = cv2.imencode(".png", depth)
            header = np.array([0], np.int32).tobytes() + np.array([0.0, 0.0], np.float32).tobytes()
            payload = header + dpng.tobytes()
            bag.write(
                "/camera/aligned_depth_to_color/image_raw",
                bag.compressed(t, payload, "16UC1; compressedDepth png"),
                t,
            )
            bag.write("/camera/color/camera_info", bag.camera_info(t, 64, 48, [FX, FY, CX, CY]), t)
    out = tmp_path / "rs"
    record = convert(ConvertRequest(path, out, preset="realsense"))
    assert record["frames"] == 3 and record["depth_factor"] == 1000.0
    for original, written in zip(depths, sorted((out / "depth").glob("*.png"))):
        assert np.array_equal(original, cv2.imread(str(written), cv2.IMREAD_UNCHANGED))
    for original, written in zip(colours, sorted((out / "rgb").glob("*.png"))):
        assert np.array_equal(original, cv2.imread(str(written)))
    assert "depth_factor: 1000.0" in (out / "camera.yaml").read_text()


def test_bag_info_lists_topics_rates_and_images(dataset, tmp_path, capsys):
    bag = tum_bag(dataset, tmp_path / "rec.mcap", "mcap")
    info = bag_info(bag)
    rows = {row["topic"]: row for row in info["topics"]}
    assert rows["/camera/rgb/image_color"]["count"] == 6
    assert rows["/camera/rgb/image_color"]["image"] == "64x48 rgb8"
    assert rows["/camera/rgb/image_color"]["rate_hz"] == pytest.approx(30.0, rel=0.01)
    assert info["duration_s"] == pytest.approx(5 / 30 + 0.005, abs=1e-3)
    assert cli.main(["bag", "info", str(bag)]) == 0
    assert "/camera/depth/image" in capsys.readouterr().out


def test_wrong_topic_lists_the_available_ones(dataset, tmp_path):
    bag = tum_bag(dataset, tmp_path / "rec.bag", "ros1")
    with pytest.raises(StillpointError) as raised:
        convert(
            ConvertRequest(
                bag,
                tmp_path / "out",
                rgb="/camera/rgb/image",
                depth="/camera/depth/image",
                camera_info="/camera/rgb/camera_info",
            )
        )
    message = str(raised.value)
    assert (
        "--rgb /camera/rgb/image: no such topic" in message
        and "/camera/rgb/image_color (sensor_msgs/msg/Image, 6)" in message
    )
    assert not (tmp_path / "out").exists()


def test_depth_without_camera_info_needs_a_config(dataset, tmp_path):
    bag = tum_bag(dataset, tmp_path / "rec.bag", "ros1")
    with pytest.raises(StillpointError, match="depth without camera_info"):
        convert(
            ConvertRequest(bag, tmp_path / "out", rgb="/camera/rgb/image_color", depth="/camera/depth/image")
        )
    config = tmp_path / "cam.yaml"
    config.write_text("camera:\n  type: rgbd\n")
    record = convert(
        ConvertRequest(
            bag, tmp_path / "out", rgb="/camera/rgb/image_color", depth="/camera/depth/image", config=config
        )
    )
    assert record["frames"] == 6 and (tmp_path / "out" / "camera.yaml").read_text() == config.read_text()


def test_unknown_encoding_fails_and_leaves_no_dataset(tmp_path):
    path = tmp_path / "odd.mcap"
    with BagWriter(path, "mcap") as bag:
        for i in range(4):
            t = 1_000_000_000 + i * 10_000_000
            encoding = "yuv422" if i == 2 else "rgb8"  # breaks in the middle of the conversion
            bag.write("/rgb", bag.image(t, np.zeros((4, 4, 3 if i != 2 else 2), np.uint8), encoding), t)
            bag.write("/depth", bag.image(t, np.ones((4, 4), np.float32), "32FC1"), t)
            bag.write("/info", bag.camera_info(t, 4, 4, [2.0, 2.0, 2.0, 2.0]), t)
    with pytest.raises(
        StillpointError, match=r"unsupported image encoding 'yuv422'|not a colour or grey encoding"
    ):
        convert(ConvertRequest(path, tmp_path / "out", rgb="/rgb", depth="/depth", camera_info="/info"))
    assert not (tmp_path / "out").exists()
    assert list(tmp_path.glob(".out.partial*")) == []


def test_truncated_and_missing_bags_and_empty_topics(dataset, tmp_path):
    bag = tum_bag(dataset, tmp_path / "rec.mcap", "mcap")
    data = bag.read_bytes()
    truncated = tmp_path / "cut.mcap"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(StillpointError, match=r"cut\.mcap"):
        convert(ConvertRequest(truncated, tmp_path / "out", preset="tum"))
    ros1 = tum_bag(dataset, tmp_path / "rec.bag", "ros1")
    cut_ros1 = tmp_path / "cut.bag"
    cut_ros1.write_bytes(ros1.read_bytes()[: len(ros1.read_bytes()) // 2])
    with pytest.raises(StillpointError, match=r"cut\.bag"):
        convert(ConvertRequest(cut_ros1, tmp_path / "out", preset="tum"))
    with pytest.raises(StillpointError, match="no such bag"):
        convert(ConvertRequest(tmp_path / "nothing.bag", tmp_path / "out", preset="tum"))
    from rosbags.rosbag2 import StoragePlugin, Writer

    from stillpoint.bag.write import typestore_for

    empty = tmp_path / "empty_ros2"
    writer = Writer(empty, version=9, storage_plugin=StoragePlugin.SQLITE3)
    writer.open()
    store = typestore_for("ros2-sqlite3")
    for topic in ("/camera/rgb/image_color", "/camera/depth/image"):
        writer.add_connection(topic, "sensor_msgs/msg/Image", typestore=store)
    writer.close()
    with pytest.raises(StillpointError, match="the topic has no messages"):
        convert(ConvertRequest(empty, tmp_path / "out", preset="tum"))
    assert not (tmp_path / "out").exists()


def test_real_tum_frames_through_an_mcap_bag(shared_datasets, tmp_path, binary):
    source = shared_datasets / "tum_fr1_rpy_first100"
    subset = tmp_path / "subset"
    (subset / "rgb").mkdir(parents=True)
    (subset / "depth").mkdir()
    rgb_lines = [ln for ln in (source / "rgb.txt").read_text().splitlines() if not ln.startswith("#")][:8]
    depth_lines = [ln for ln in (source / "depth.txt").read_text().splitlines() if not ln.startswith("#")][:8]
    for line in rgb_lines + depth_lines:
        name = line.split()[1]
        (subset / name).write_bytes((source / name).read_bytes())
    (subset / "rgb.txt").write_text("\n".join(rgb_lines) + "\n")
    (subset / "depth.txt").write_text("\n".join(depth_lines) + "\n")
    gt = [ln for ln in (source / "groundtruth.txt").read_text().splitlines() if not ln.startswith("#")]
    (subset / "groundtruth.txt").write_text("\n".join(gt[:40]) + "\n")
    bag = tum_bag(subset, tmp_path / "fr1.mcap", "mcap")
    out = tmp_path / "converted"
    record = convert(ConvertRequest(bag, out, preset="tum"))
    assert record["frames"] == 8
    for line in rgb_lines:
        stamp, name = line.split()
        written = out / "rgb" / f"{stamp}000.png"  # 9 decimals: the same nanoseconds
        assert np.array_equal(cv2.imread(str(source / name)), cv2.imread(str(written)))
    result = subprocess.run(
        [str(binary), "--config", "configs/tum_fr1.yaml", "--dataset", str(out), "--dry-run"],
        capture_output=True,
        text=True,
        check=False,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert result.returncode == 0, result.stderr
    assert "frames:       8" in result.stdout
