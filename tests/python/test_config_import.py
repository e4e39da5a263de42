"""ORB-SLAM settings files (both formats, written here from the calibrations in configs/) import to
configs that stillpoint-slam loads and whose camera is the hand-written config's."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml

from conftest import run_binary
from stillpoint.cli import main as cli
from stillpoint.errors import StillpointError
from stillpoint.io.orbslam_settings import import_settings
from stillpoint.paths import repo_root

CONFIGS = repo_root() / "configs"
DISTORTION = ("k1", "k2", "p1", "p2", "k3")
#: Keys the hand-written configs choose and ORB-SLAM settings do not have.
NOT_IN_SETTINGS = ("depth_near", "depth_far", "virtual_baseline")
ORB_BLOCK = """ORBextractor.nFeatures: 1000
ORBextractor.scaleFactor: 1.2
ORBextractor.nLevels: 8
ORBextractor.iniThFAST: 20
ORBextractor.minThFAST: 7
Viewer.KeyFrameSize: 0.05
Viewer.ViewpointZ: -1.8
"""


def matrix(values, rows: int, cols: int, dt: str = "f") -> str:
    data = ", ".join(repr(float(v)) for v in np.asarray(values, dtype=float).ravel())
    return f"!!opencv-matrix\n  rows: {rows}\n  cols: {cols}\n  dt: {dt}\n  data: [{data}]"


def camera_of(name: str) -> dict:
    return yaml.safe_load((CONFIGS / name).read_text())["camera"]


def pinhole_lines(prefix: str, camera: dict) -> str:
    keys = ("fx", "fy", "cx", "cy", *DISTORTION)
    return "".join(f"{prefix}.{key}: {camera.get(key, 0.0)!r}\n" for key in keys)


def tum_settings(name: str, version: str, with_size: bool = True) -> str:
    camera = camera_of(name)
    size = f"Camera.width: {camera['width']}\nCamera.height: {camera['height']}\n" if with_size else ""
    if version == "1.0":
        return (
            '%YAML:1.0\nFile.version: "1.0"\nCamera.type: "PinHole"\n'
            + pinhole_lines("Camera1", camera)
            + size
            + "Camera.fps: 30\nCamera.RGB: 1\nStereo.ThDepth: 40.0\nStereo.b: 0.07732\n"
            + f"RGBD.DepthMapFactor: {camera['depth_factor']}\n"
            + ORB_BLOCK
        )
    return (
        '%YAML:1.0\nCamera.type: "PinHole"\n'
        + pinhole_lines("Camera", camera)
        + size
        + "Camera.fps: 30.0\nCamera.bf: 40.0\nCamera.RGB: 1\nThDepth: 40.0\n"
        + f"DepthMapFactor: {camera['depth_factor']}\n"
        + ORB_BLOCK
    )


def euroc_settings(version: str) -> str:
    camera = camera_of("euroc.yaml")
    right = camera["right"]
    t_rl = np.asarray(camera["right_from_left"], dtype=float).reshape(4, 4)
    head = f"Camera.width: {camera['width']}\nCamera.height: {camera['height']}\nCamera.fps: 20\n"
    if version == "1.0":
        return (
            '%YAML:1.0\nFile.version: "1.0"\nCamera.type: "PinHole"\n'
            + pinhole_lines("Camera1", camera)
            + pinhole_lines("Camera2", right)
            + head
            + f"Stereo.T_c1_c2: {matrix(np.linalg.inv(t_rl), 4, 4)}\nStereo.ThDepth: 60.0\n"
            + "IMU.NoiseGyro: 1.7e-04\nIMU.NoiseAcc: 2.0e-03\nIMU.GyroWalk: 1.9393e-05\n"
            + "IMU.AccWalk: 3.0e-03\nIMU.Frequency: 200.0\n"
            + f"IMU.T_b_c1: {matrix(np.eye(4), 4, 4)}\n"
            + ORB_BLOCK
        )
    # ORB-SLAM2: the raw pair and its rectification, as cv2.stereoRectify makes it.
    k1, k2 = (np.array([[c["fx"], 0, c["cx"]], [0, c["fy"], c["cy"]], [0, 0, 1]]) for c in (camera, right))
    d1, d2 = (np.array([c[k] for k in DISTORTION]) for c in (camera, right))
    size = (camera["width"], camera["height"])
    r1, r2, p1, p2, *_ = cv2.stereoRectify(
        k1, d1, k2, d2, size, t_rl[:3, :3], t_rl[:3, 3], flags=cv2.CALIB_ZERO_DISPARITY, alpha=0
    )
    lines = [
        "%YAML:1.0",
        *(
            f"Camera.{key}: {float(value)!r}"
            for key, value in zip(("fx", "fy", "cx", "cy"), p1[[0, 1, 0, 1], [0, 1, 2, 2]])
        ),
        "Camera.k1: 0.0\nCamera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0",
        f"Camera.width: {size[0]}\nCamera.height: {size[1]}\nCamera.fps: 20.0",
        f"Camera.bf: {float(-p2[0, 3])!r}\nCamera.RGB: 1\nThDepth: 35",
        f"LEFT.height: {size[1]}\nLEFT.width: {size[0]}",
        f"LEFT.D: {matrix(d1, 1, 5, 'd')}\nLEFT.K: {matrix(k1, 3, 3, 'd')}",
        f"LEFT.R: {matrix(r1, 3, 3, 'd')}\nLEFT.P: {matrix(p1, 3, 4, 'd')}",
        f"RIGHT.height: {size[1]}\nRIGHT.width: {size[0]}",
        f"RIGHT.D: {matrix(d2, 1, 5, 'd')}\nRIGHT.K: {matrix(k2, 3, 3, 'd')}",
        f"RIGHT.R: {matrix(r2, 3, 3, 'd')}\nRIGHT.P: {matrix(p2, 3, 4, 'd')}",
    ]
    return "\n".join(lines) + "\n" + ORB_BLOCK


def kitti_settings(version: str) -> str:
    camera = camera_of("kitti_00-02.yaml")
    size = f"Camera.width: {camera['width']}\nCamera.height: {camera['height']}\nCamera.fps: 10.0\n"
    if version == "1.0":
        return (
            '%YAML:1.0\nFile.version: "1.0"\nCamera.type: "Rectified"\n'
            + "".join(f"Camera1.{k}: {camera[k]!r}\n" for k in ("fx", "fy", "cx", "cy"))
            + size
            + f"Stereo.b: {camera['baseline']!r}\nStereo.ThDepth: 40.0\n"
            + ORB_BLOCK
        )
    return (
        "%YAML:1.0\n"
        + pinhole_lines("Camera", {k: camera[k] for k in ("fx", "fy", "cx", "cy")})
        + size
        + f"Camera.bf: {camera['fx'] * camera['baseline']!r}\nCamera.RGB: 1\nThDepth: 40.0\n"
        + ORB_BLOCK
    )


def printed_camera(binary, config) -> dict:
    result = run_binary(binary, "--config", str(config), "--print-config", "--set", "dynamic.enabled=false")
    assert result.returncode == 0, result.stderr
    return yaml.safe_load(result.stdout)["camera"]


def assert_same_camera(imported: dict, hand_written: dict) -> None:
    for key, value in hand_written.items():
        if key in NOT_IN_SETTINGS:
            continue
        assert (
            np.allclose(imported[key], value, rtol=1e-9, atol=1e-9)
            if isinstance(value, list)
            else (
                imported[key] == pytest.approx(value, rel=1e-9, abs=1e-12)
                if isinstance(value, float)
                else imported[key] == value
            )
        ), key


CASES = [
    ("tum_fr1.yaml", lambda v: tum_settings("tum_fr1.yaml", v)),
    ("tum_fr2.yaml", lambda v: tum_settings("tum_fr2.yaml", v)),
    ("tum_fr3.yaml", lambda v: tum_settings("tum_fr3.yaml", v)),
    ("euroc.yaml", euroc_settings),
    ("kitti_00-02.yaml", kitti_settings),
]


@pytest.mark.parametrize("version", ["pre-1.0", "1.0"])
@pytest.mark.parametrize(("config", "settings"), CASES, ids=[c[0] for c in CASES])
def test_imported_settings_give_the_hand_written_camera(tmp_path, binary, config, settings, version):
    source = tmp_path / "settings.yaml"
    source.write_text(settings(version))
    out = tmp_path / "imported.yaml"
    assert cli.main(["config", "import", str(source), "--out", str(out)]) == 0
    imported, hand_written = printed_camera(binary, out), printed_camera(binary, CONFIGS / config)
    assert_same_camera(imported, hand_written)
    text = out.read_text()
    assert "Viewer.KeyFrameSize: Stillpoint has no built-in viewer" in text  # listed, not dropped
    if hand_written["type"] == "rgbd":
        expected = 0.07732 if version == "1.0" else 40.0 / hand_written["fx"]  # Stereo.b, or bf / fx
        assert imported["virtual_baseline"] == pytest.approx(expected, rel=1e-9)
        # ORB-SLAM's close/far split: 40 virtual baselines, in metres
        assert yaml.safe_load(text)["tracking"]["rgbd_close_depth"] == pytest.approx(
            40.0 * expected, rel=1e-9
        )
    explained = ("Viewer.", "Camera.RGB", "ThDepth", "Stereo.ThDepth")  # every other key is mapped
    unmapped = import_settings(source).unmapped
    assert all(key.startswith(explained) for key in unmapped), unmapped
    loaded = yaml.safe_load(text)
    assert loaded["orb"] == {
        "n_features": 1000,
        "scale_factor": 1.2,
        "levels": 8,
        "ini_fast": 20,
        "min_fast": 7,
    }


def test_imu_keys_are_kept_as_comments_and_stereo_thdepth_is_mapped(tmp_path, binary):
    source = tmp_path / "EuRoC.yaml"
    source.write_text(euroc_settings("1.0"))
    imported = import_settings(source)
    assert imported.sensor == "stereo" and imported.config["tracking"] == {"close_depth_baselines": 60.0}
    assert set(imported.kept) == {
        "IMU.NoiseGyro",
        "IMU.NoiseAcc",
        "IMU.GyroWalk",
        "IMU.AccWalk",
        "IMU.Frequency",
        "IMU.T_b_c1",
    }
    assert imported.mapped["Stereo.T_c1_c2"] == "camera.right_from_left (inverted)"


D435I = {"fx": 382.613, "fy": 382.613, "cx": 320.183, "cy": 236.455}  # a colour camera at 640x480
D435I_BASELINE, D435I_DEPTH_FACTOR = 0.0499585, 1000.0
ZED2I = {"fx": 527.245, "fy": 527.245, "cx": 646.44, "cy": 360.7}  # rectified left camera, 1280x720
ZED2I_BASELINE = 0.12


def d435i_settings(version: str) -> str:
    size = "Camera.width: 640\nCamera.height: 480\nCamera.fps: 30\nCamera.RGB: 1\n"
    imu = f"IMU.T_b_c1: {matrix(np.eye(4), 4, 4)}\nIMU.NoiseGyro: 1e-2\nIMU.Frequency: 200.0\n"
    if version == "1.0":
        return (
            '%YAML:1.0\nFile.version: "1.0"\nCamera.type: "PinHole"\n'
            + pinhole_lines("Camera1", D435I)
            + size
            + f"Stereo.ThDepth: 40.0\nStereo.b: {D435I_BASELINE}\nRGBD.DepthMapFactor: {D435I_DEPTH_FACTOR}\n"
            + imu
            + ORB_BLOCK
        )
    return (
        '%YAML:1.0\nCamera.type: "PinHole"\n'
        + pinhole_lines("Camera", D435I)
        + size
        + f"Camera.bf: {D435I_BASELINE * D435I['fx']!r}\nThDepth: 40.0\n"
        + f"DepthMapFactor: {D435I_DEPTH_FACTOR}\n"
        + imu
        + ORB_BLOCK
    )


def zed2i_settings(version: str) -> str:
    size = "Camera.width: 1280\nCamera.height: 720\nCamera.fps: 15.0\n"
    if version == "1.0":
        return (
            '%YAML:1.0\nFile.version: "1.0"\nCamera.type: "Rectified"\n'
            + "".join(f"Camera1.{k}: {v!r}\n" for k, v in ZED2I.items())
            + size
            + f"Stereo.b: {ZED2I_BASELINE}\nStereo.ThDepth: 40.0\n"
            + ORB_BLOCK
        )
    return (
        '%YAML:1.0\nCamera.type: "PinHole"\n'
        + pinhole_lines("Camera", ZED2I)
        + size
        + f"Camera.bf: {ZED2I_BASELINE * ZED2I['fx']!r}\nThDepth: 40.0\n"
        + ORB_BLOCK
    )


@pytest.mark.parametrize("version", ["pre-1.0", "1.0"])
def test_realsense_d435i_and_zed2i_settings(tmp_path, binary, version):
    for name, settings, expected in (
        (
            "RealSense_D435i",
            d435i_settings(version),
            {"type": "rgbd", **D435I, "depth_factor": D435I_DEPTH_FACTOR, "virtual_baseline": D435I_BASELINE},
        ),
        (
            "ZED2i",
            zed2i_settings(version),
            {"type": "stereo", **ZED2I, "rectified": True, "baseline": ZED2I_BASELINE, "fps": 15.0},
        ),
    ):
        source = tmp_path / f"{name}.yaml"
        source.write_text(settings)
        out = tmp_path / f"{name}.stillpoint.yaml"
        assert cli.main(["config", "import", str(source), "--out", str(out)]) == 0
        camera = printed_camera(binary, out)
        for key, value in expected.items():
            assert camera[key] == (pytest.approx(value, rel=1e-12) if isinstance(value, float) else value), (
                key
            )
    assert "IMU.NoiseGyro: 0.01" in (tmp_path / "RealSense_D435i.stillpoint.yaml").read_text()  # kept


def test_size_sensor_and_bad_files_are_named(tmp_path, capsys):
    source = tmp_path / "TUM1.yaml"
    source.write_text(tum_settings("tum_fr1.yaml", "pre-1.0", with_size=False))
    with pytest.raises(StillpointError, match=r"Camera\.width is missing .* --size WIDTHxHEIGHT"):
        import_settings(source)
    assert import_settings(source, size=(640, 480)).config["camera"]["width"] == 640
    assert (
        cli.main(["config", "import", str(source), "--out", str(tmp_path / "a.yaml"), "--size", "64O"]) == 1
    )
    assert "--size 64O: expected WIDTHxHEIGHT" in capsys.readouterr().err
    mono = import_settings(source, sensor="monocular", size=(640, 480))
    assert mono.config["camera"]["type"] == "monocular" and "DepthMapFactor" in mono.unmapped
    fisheye = tmp_path / "fisheye.yaml"
    fisheye.write_text('%YAML:1.0\nCamera.type: "KannalaBrandt8"\nCamera.fx: 190.9\n')
    with pytest.raises(StillpointError, match="KannalaBrandt8"):
        import_settings(fisheye)
    plain = tmp_path / "plain.yaml"
    plain.write_text("camera:\n  type: rgbd\n")
    with pytest.raises(StillpointError, match="not an ORB-SLAM settings file"):
        import_settings(plain)
    broken = tmp_path / "broken.yaml"
    broken.write_text("%YAML:1.0\nCamera.fx: [1, 2\n")
    with pytest.raises(StillpointError, match=r"broken\.yaml: OpenCV cannot parse it"):
        import_settings(broken)
    missing = tmp_path / "missing_fx.yaml"
    missing.write_text("%YAML:1.0\nCamera.fy: 500.0\nCamera.width: 640\nCamera.height: 480\n")
    with pytest.raises(StillpointError, match=r"Camera\.fx is missing"):
        import_settings(missing)
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text(tum_settings("tum_fr1.yaml", "pre-1.0") + "Foo.bar: 3\n")
    assert "no Stillpoint counterpart known" in import_settings(unknown).unmapped["Foo.bar"]
    out = tmp_path / "exists.yaml"
    out.write_text("x")
    assert cli.main(["config", "import", str(unknown), "--out", str(out)]) == 1
    assert "already exists" in capsys.readouterr().err and out.read_text() == "x"
