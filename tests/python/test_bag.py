"""Bags to datasets with real bag libraries: round trips in all three formats, presets, bad input."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from conftest import run_binary
from fixtures import write_tum
from stillpoint.bag.convert import ConvertRequest, convert
from stillpoint.bag.info import bag_info, format_info
from stillpoint.bag.write import KINDS, BagWriter
from stillpoint.cli import main as cli
from stillpoint.errors import StillpointError
from stillpoint.io.camera_configs import CONFIG_PATH_KEYS
from stillpoint.io.datasets import find_groundtruth, frame_timestamps
from stillpoint.paths import repo_root

FX, FY, CX, CY = 50.0, 50.0, 32.0, 24.0
SUFFIX = {"ros1": "rec.bag", "ros1-bz2": "rec_bz2.bag", "ros2-sqlite3": "rec_ros2", "mcap": "rec.mcap"}


def dry_run(binary: Path, out: Path, config: Path | None = None, *extra: str) -> str:
    """`stillpoint-slam --dry-run` on a converter output with the config written beside it (every
    converter output must pass it); returns its summary."""
    config = config or out / "camera.yaml"
    result = run_binary(binary, "--config", str(config), "--dataset", str(out), "--dry-run", *extra)
    assert result.returncode == 0, result.stderr
    return result.stdout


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
            height, width = colour.shape[:2]
            info = bag.camera_info(ns(t), width, height, [FX, FY, CX, CY])
            bag.write("/camera/rgb/camera_info", info, ns(t))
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
    summary = dry_run(binary, out)
    assert "frames:       6" in summary and "ground truth: yes" in summary


def stereo_bag(
    path: Path, kind: str, frames: int = 4, unpaired: bool = False, size: tuple[int, int] = (64, 48)
) -> Path:
    rng = np.random.default_rng(3)
    width, height = size
    baseline = 0.12
    topics = ("/zed2i/zed_node/left/image_rect_color", "/zed2i/zed_node/right/image_rect_color")
    with BagWriter(path, kind) as bag:
        for i in range(frames):
            t = 2_000_000_000 + i * 100_000_000
            for topic in topics:
                image = rng.integers(0, 256, (height, width, 4), dtype=np.uint8)
                bag.write(topic, bag.image(t, image, "bgra8"), t)
            if unpaired:
                extra = rng.integers(0, 256, (height, width, 4), dtype=np.uint8)
                bag.write(topics[0], bag.image(t + 50_000_000, extra, "bgra8"), t + 50_000_000)
            for side, tx in (("left", 0.0), ("right", -FX * baseline)):
                p = [FX, 0.0, CX, tx, 0.0, FY, CY, 0.0, 0.0, 0.0, 1.0, 0.0]
                bag.write(
                    f"/zed2i/zed_node/{side}/camera_info",
                    bag.camera_info(t, width, height, [FX, FY, CX, CY], p=p),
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
    summary = dry_run(binary, out)
    assert "4 stereo pairs" in summary and "baseline 0.1200 m" in summary


def test_realsense_preset_keeps_millimetre_depth_and_compressed_images(tmp_path, binary):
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
    assert "frames:       3" in dry_run(binary, out)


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


FIXTURE_CONFIG = f"""camera:
  type: rgbd
  fx: {FX}
  fy: {FY}
  cx: {CX}
  cy: {CY}
  depth_factor: 1000.0
dynamic:
  enabled: false
"""


def test_depth_without_camera_info_needs_a_config(dataset, tmp_path, binary):
    bag = tum_bag(dataset, tmp_path / "rec.bag", "ros1")
    with pytest.raises(StillpointError, match="depth without camera_info"):
        convert(
            ConvertRequest(bag, tmp_path / "out", rgb="/camera/rgb/image_color", depth="/camera/depth/image")
        )
    config = tmp_path / "cam.yaml"
    config.write_text(FIXTURE_CONFIG)
    out = tmp_path / "out"
    request = ConvertRequest(
        bag, out, rgb="/camera/rgb/image_color", depth="/camera/depth/image", config=config
    )
    assert convert(request)["frames"] == 6
    written = yaml.safe_load((out / "camera.yaml").read_text())
    # The config describes the written dataset: its layout, its size, the unit of its depth PNGs
    # (32FC1 metres are written in TUM's 1/5000 m, not the config's millimetres).
    assert written["dataset"]["layout"] == "tum"
    assert (written["camera"]["width"], written["camera"]["height"]) == (64, 48)
    assert written["camera"]["depth_factor"] == 5000.0 and written["camera"]["fx"] == FX
    assert "place" in written  # added like a camera_info config's
    assert "frames:       6" in dry_run(binary, out)


def _euroc_model_available() -> bool:
    config = yaml.safe_load((repo_root() / "configs" / "euroc.yaml").read_text())
    return (repo_root() / "configs" / config["dynamic"]["model"]).resolve().is_file()


def test_a_config_of_another_layout_is_rewritten_for_the_written_dataset(tmp_path, binary):
    """configs/euroc.yaml on a stereo bag: the written config names the Stillpoint layout and keeps
    the model and vocabulary (relative paths rebased from configs/ to the output folder)."""
    source = repo_root() / "configs" / "euroc.yaml"
    out = tmp_path / "nested" / "euroc_bag"
    bag = stereo_bag(tmp_path / "rec.mcap", "mcap", frames=2, size=(752, 480))
    convert(ConvertRequest(bag, out, preset="zed2i", config=source))
    original, written = (yaml.safe_load(p.read_text()) for p in (source, out / "camera.yaml"))
    assert written["dataset"]["layout"] == "stillpoint" and original["dataset"]["layout"] == "euroc"
    assert written["camera"] == original["camera"]  # the calibration is the config's, unchanged
    for section, key in (("dynamic", "model"), ("place", "vocabulary")):
        assert (out / written[section][key]).resolve() == (source.parent / original[section][key]).resolve()
    extra = () if _euroc_model_available() else ("--set", "dynamic.enabled=false")
    summary = dry_run(binary, out, None, *extra)
    assert "2 stereo pairs" in summary and "raw pair, rectified at start-up" in summary


def test_image_size_is_checked_against_the_config_before_anything_is_written(tmp_path):
    bag = stereo_bag(tmp_path / "rec.bag", "ros1", frames=2, size=(64, 48))
    with pytest.raises(StillpointError) as raised:
        convert(
            ConvertRequest(
                bag, tmp_path / "out", preset="zed2i", config=repo_root() / "configs" / "euroc.yaml"
            )
        )
    assert "are 64x48 but --config" in str(raised.value) and "752x480" in str(raised.value)
    assert not (tmp_path / "out").exists()
    rgbd = tmp_path / "stereo_type.yaml"
    rgbd.write_text(FIXTURE_CONFIG)
    with pytest.raises(
        StillpointError, match=r"camera\.type is 'rgbd' but the topics given make a stereo dataset"
    ):
        convert(ConvertRequest(bag, tmp_path / "out", preset="zed2i", config=rgbd))


def test_camera_info_size_must_match_the_images(tmp_path):
    path = tmp_path / "info.mcap"
    with BagWriter(path, "mcap") as bag:
        for i in range(2):
            t = 1_000_000_000 + i * 33_000_000
            bag.write("/rgb", bag.image(t, np.zeros((124, 123, 3), np.uint8), "bgr8"), t)
            bag.write("/info", bag.camera_info(t, 540, 540, [FX, FY, CX, CY]), t)
    with pytest.raises(StillpointError, match=r"camera_info on /info is for 540x540 images but .* 123x124"):
        convert(ConvertRequest(path, tmp_path / "out", rgb="/rgb", camera_info="/info"))
    assert not (tmp_path / "out").exists()


def test_config_path_keys_are_the_cpp_config_paths():
    """CONFIG_PATH_KEYS must list every ConfigPath option of the C++ config (relative paths in it
    are rebased when the converter writes a config elsewhere)."""
    headers = (repo_root() / "libslam").rglob("*.h")
    declared = {m for h in headers for m in re.findall(r"^\s*ConfigPath\s+(\w+)\s*;", h.read_text(), re.M)}
    assert declared == {key for _, key in CONFIG_PATH_KEYS}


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
    assert "frames:       8" in dry_run(binary, out)  # and with the config written beside it


# Each role given a topic of the wrong type: (role, topic in tum_bag / stereo_bag, its type).
WRONG_TYPES = [
    ("rgb", "/tf", "tf2_msgs/msg/TFMessage"),
    ("depth", "/camera/rgb/camera_info", "sensor_msgs/msg/CameraInfo"),
    ("camera_info", "/camera/rgb/image_color", "sensor_msgs/msg/Image"),
    ("gt", "/camera/depth/image", "sensor_msgs/msg/Image"),
    ("imu", "/camera/rgb/camera_info", "sensor_msgs/msg/CameraInfo"),
    ("left", "/zed2i/zed_node/odom", "nav_msgs/msg/Odometry"),
    ("right", "/zed2i/zed_node/imu/data", "sensor_msgs/msg/Imu"),
    ("left_info", "/zed2i/zed_node/left/image_rect_color", "sensor_msgs/msg/Image"),
    ("right_info", "/zed2i/zed_node/odom", "nav_msgs/msg/Odometry"),
]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize(("role", "topic", "msgtype"), WRONG_TYPES)
def test_a_topic_of_the_wrong_type_is_named_before_any_message_is_read(
    dataset, tmp_path, kind, role, topic, msgtype
):
    stereo = role in ("left", "right", "left_info", "right_info")
    bag = (
        stereo_bag(tmp_path / SUFFIX[kind], kind)
        if stereo
        else tum_bag(dataset, tmp_path / SUFFIX[kind], kind)
    )
    request = ConvertRequest(bag, tmp_path / "out", preset="zed2i" if stereo else "tum")
    setattr(request, role, topic)
    with pytest.raises(StillpointError) as raised:
        convert(request, progress=lambda _: pytest.fail("a message was read before the type check"))
    flag = "--" + role.replace("_", "-")
    assert f"{flag} {topic}: the topic is {msgtype}, not " in str(raised.value)
    assert f"{flag} accepts sensor_msgs/msg/" in str(raised.value) or "geometry_msgs" in str(raised.value)
    assert not (tmp_path / "out").exists()


def test_the_issue_examples_end_in_one_line_errors_not_tracebacks(dataset, tmp_path):
    bag = stereo_bag(tmp_path / "rec.bag", "ros1-bz2")
    for arguments in (
        ["--rgb", "/zed2i/zed_node/odom", "--depth", "/zed2i/zed_node/imu/data"],
        ["--preset", "zed2i", "--right", "/zed2i/zed_node/odom"],
        [
            "--left",
            "/zed2i/zed_node/left/image_rect_color",
            "--right",
            "/zed2i/zed_node/left/image_rect_color",
        ],
    ):
        result = subprocess.run(
            [
                str(repo_root() / ".venv" / "bin" / "stillpoint"),
                "bag",
                "convert",
                str(bag),
                "--out",
                str(tmp_path / "out"),
                *arguments,
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        assert result.returncode != 0 and "Traceback" not in result.stderr, result.stderr
        assert result.stderr.count("\n") == 1 and "msg/s" not in result.stderr, (
            result.stderr
        )  # no progress bar


def test_left_and_right_on_one_topic_are_named_as_such(tmp_path):
    bag = stereo_bag(tmp_path / "rec.mcap", "mcap")
    left = "/zed2i/zed_node/left/image_rect_color"
    with pytest.raises(StillpointError, match=f"--left and --right are the same topic {left}"):
        convert(ConvertRequest(bag, tmp_path / "out", preset="zed2i", right=left))
    with pytest.raises(StillpointError, match="--rgb and --depth are the same topic /c"):
        convert(
            ConvertRequest(tmp_path / "absent.bag", tmp_path / "out", rgb="/c", depth="/c", camera_info="/i")
        )
    with pytest.raises(StillpointError, match="--left-info and --right-info are the same topic"):
        convert(
            ConvertRequest(
                bag, tmp_path / "out", preset="zed2i", right_info="/zed2i/zed_node/left/camera_info"
            )
        )


def test_arguments_are_checked_before_the_bag_is_opened(tmp_path):
    absent = tmp_path / "absent.bag"
    with pytest.raises(StillpointError, match="--left without --right: stereo needs both"):
        convert(ConvertRequest(absent, tmp_path / "out", left="/l"))
    with pytest.raises(StillpointError, match="not both"):
        convert(ConvertRequest(absent, tmp_path / "out", rgb="/c", left="/l", right="/r"))
    with pytest.raises(StillpointError, match="a camera without camera_info"):
        convert(ConvertRequest(absent, tmp_path / "out", rgb="/c"))
    with pytest.raises(StillpointError, match=r"missing\.yaml: no such config file \(--config\)"):
        convert(ConvertRequest(absent, tmp_path / "out", rgb="/c", config=tmp_path / "missing.yaml"))


def one_camera_bag(path: Path, kind: str, frames: int = 5) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    images = []
    with BagWriter(path, kind) as bag:
        for i in range(frames):
            t = 3_000_000_000 + i * 50_000_000
            image = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
            images.append(image)
            _, jpeg = cv2.imencode(".png", image)
            bag.write("/cam/image/compressed", bag.compressed(t, jpeg.tobytes(), "bgr8; png compressed"), t)
            bag.write("/cam/camera_info", bag.camera_info(t, 64, 48, [FX, FY, CX, CY]), t)
            bag.write("/odom", bag.odometry(t, (0.05 * i, 0.0, 0.0), (0, 0, 0, 1)), t)
    return images


@pytest.mark.parametrize("kind", KINDS)
def test_one_camera_bags_convert_to_a_monocular_dataset(tmp_path, kind, binary):
    images = one_camera_bag(tmp_path / SUFFIX[kind], kind)
    out = tmp_path / "mono"
    record = convert(
        ConvertRequest(
            tmp_path / SUFFIX[kind],
            out,
            rgb="/cam/image/compressed",
            camera_info="/cam/camera_info",
            gt="/odom",
        )
    )
    assert record["sensor"] == "monocular" and record["frames"] == 5 and record["poses"] == 5
    assert yaml.safe_load((out / "dataset.yaml").read_text())["sensor"] == "monocular"
    rows = [
        line.split() for line in (out / "frames.txt").read_text().splitlines() if not line.startswith("#")
    ]
    assert all(len(row) == 2 for row in rows)
    for image, row in zip(images, rows):
        assert np.array_equal(image, cv2.imread(str(out / row[1])))
    config = yaml.safe_load((out / "camera.yaml").read_text())
    assert config["camera"]["type"] == "monocular" and config["dataset"]["layout"] == "stillpoint"
    assert config["camera"]["fps"] == pytest.approx(20.0)  # from the stamps: camera_info has no rate
    # The evaluation reads it like any dataset: its frame times and its ground truth.
    assert np.allclose(frame_timestamps(out), [3.0 + 0.05 * i for i in range(5)])
    assert find_groundtruth(out) == out / "groundtruth.txt"
    summary = dry_run(binary, out)
    assert "monocular (one camera; a SLAM run refuses it" in summary and "5 frames decoded, 0 bad" in summary
    run = run_binary(
        binary, "--config", str(out / "camera.yaml"), "--dataset", str(out), "--out", str(tmp_path / "r")
    )
    assert run.returncode != 0 and "camera.type is 'monocular'" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr and not (tmp_path / "r").exists()


def _burst_and_broken_bag(path: Path, kind: str) -> None:
    """A camera at 30 Hz, a topic stamped 1 ns apart, and an image topic whose payload is garbage."""
    with BagWriter(path, kind) as bag:
        for i in range(4):
            t = 1_000_000_000 + i * 33_333_333
            bag.write("/rgb", bag.image(t, np.zeros((4, 4, 3), np.uint8), "rgb8"), t)
            bag.write(
                "/burst", bag.imu(1_000_000_000 + i, (0.0, 0.0, 0.0), (0.0, 0.0, 9.8)), 1_000_000_000 + i
            )
        connection = bag._connection("/broken", "sensor_msgs/msg/Image")
        for i in range(2):
            t = 1_000_000_000 + i * 33_333_333
            if kind == "mcap":
                bag.writer.add_message(connection, log_time=t, data=b"\x00\x01", publish_time=t)
            else:
                bag.writer.write(connection, t, b"\x00\x01")


@pytest.mark.parametrize("kind", KINDS)
def test_bag_info_shows_degenerate_rates_and_broken_topics_without_failing(tmp_path, kind):
    path = tmp_path / SUFFIX[kind]
    _burst_and_broken_bag(path, kind)
    info = bag_info(path)
    rows = {row["topic"]: row for row in info["topics"]}
    assert set(rows) == {"/rgb", "/burst", "/broken"} and rows["/broken"]["count"] == 2
    assert rows["/rgb"]["rate_hz"] == pytest.approx(30.0, rel=1e-3) and rows["/rgb"]["error"] == ""
    assert rows["/burst"]["rate_hz"] is None  # 1 ns apart: no rate
    assert "/broken: a sensor_msgs/msg/Image message cannot be decoded" in rows["/broken"]["error"]
    text = format_info(info)
    burst_line = next(line for line in text.splitlines() if line.startswith("/burst"))
    rgb_line = next(line for line in text.splitlines() if line.startswith("/rgb"))
    assert " – " in burst_line and " 30.00 " in rgb_line
    with pytest.raises(StillpointError, match=r"/broken.*cannot be decoded"):
        convert(ConvertRequest(path, tmp_path / "out", rgb="/broken", config=_mono_config(tmp_path, 4, 4)))
    assert not (tmp_path / "out").exists()


def _mono_config(folder: Path, width: int, height: int) -> Path:
    path = folder / "mono.yaml"
    path.write_text(
        f"camera:\n  type: monocular\n  width: {width}\n  height: {height}\n"
        f"  fx: {FX}\n  fy: {FY}\n  cx: {CX}\n  cy: {CY}\ndynamic:\n  enabled: false\n"
    )
    return path


def test_a_read_error_mid_bag_still_lists_every_topic(dataset, tmp_path):
    bag = tum_bag(dataset, tmp_path / "rec.bag", "ros1-bz2")
    data = bytearray(bag.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = b"\xff" * 64  # a corrupt bz2 chunk: reading stops there
    broken = tmp_path / "corrupt.bag"
    broken.write_bytes(bytes(data))
    try:
        info = bag_info(broken)
    except StillpointError as error:  # the corruption may hit the index the reader opens with
        assert "corrupt.bag" in str(error)
        return
    names = {row["topic"] for row in info["topics"]}
    assert names == {"/camera/rgb/image_color", "/camera/depth/image", "/camera/rgb/camera_info", "/tf"}
    assert info["read_error"] and any(row["error"] for row in info["topics"])


def test_ground_truth_edges_and_distortion_models_are_checked(dataset, tmp_path):
    bag = tum_bag(dataset, tmp_path / "rec.mcap", "mcap")
    with pytest.raises(StillpointError, match="--gt /tf is a tf topic: give --gt-frames"):
        convert(
            ConvertRequest(
                bag,
                tmp_path / "out",
                rgb="/camera/rgb/image_color",
                depth="/camera/depth/image",
                camera_info="/camera/rgb/camera_info",
                gt="/tf",
            )
        )
    request = ConvertRequest(bag, tmp_path / "out", preset="tum", gt_frames=("/world", "/camera"))
    with pytest.raises(
        StillpointError, match=r"no transform /world -> /camera .* edges seen: world -> kinect"
    ):
        convert(request)
    assert not (tmp_path / "out").exists()
    fisheye = tmp_path / "fisheye.mcap"
    with BagWriter(fisheye, "mcap") as writer:
        info = writer.camera_info(1, 4, 4, [2.0, 2.0, 2.0, 2.0], d=[0.1, 0.01, 0.0, 0.0])
        info.distortion_model = "equidistant"
        writer.write("/info", info, 1)
        writer.write("/rgb", writer.image(1, np.zeros((4, 4, 3), np.uint8), "rgb8"), 1)
    with pytest.raises(StillpointError, match="distortion_model 'equidistant' is not supported"):
        convert(ConvertRequest(fisheye, tmp_path / "out", rgb="/rgb", camera_info="/info"))
