"""The stillpoint-slam command line: dry runs, config errors, exit codes."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import ROOT, run_binary
from fixtures import FIXTURE_CONFIG, write_tum


def summary_fields(stdout: str) -> dict[str, str]:
    pairs = (line.partition(":") for line in stdout.splitlines())
    return {key.strip(): value.strip() for key, _, value in pairs}


@pytest.mark.parametrize(
    ("config", "folder", "frames", "duration", "resolution", "sensor"),
    [
        ("tum_fr1.yaml", "tum_fr1_rpy_first100", "100", 3.30, "640x480", "rgbd"),
        ("euroc.yaml", "euroc_V1_01_easy_micro", "95 stereo pairs", 4.70, "752x480", "stereo"),
        ("bonn.yaml", "bonn_crowd_busy100", "100", 3.32, "640x480", "rgbd"),
    ],
)
def test_dry_run_on_real_sequences(
    binary, shared_datasets, config, folder, frames, duration, resolution, sensor
):
    result = run_binary(
        binary, "--config", f"configs/{config}", "--dataset", str(shared_datasets / folder), "--dry-run"
    )
    assert result.returncode == 0, result.stderr
    fields = summary_fields(result.stdout)
    assert fields["frames"] == frames
    assert float(fields["duration"].split()[0]) == pytest.approx(duration, abs=0.01)
    assert fields["resolution"] == resolution
    assert fields["sensor"].startswith(sensor)
    assert fields["checked"].endswith(", 0 bad")
    expected_gt = "no" if sensor == "stereo" else "yes"
    assert fields["ground truth"].startswith(expected_gt)


def test_dry_run_on_generated_fixture_and_frame_window(binary, tmp_path: Path):
    dataset = write_tum(tmp_path / "tum", frames=6)
    config = tmp_path / "c.yaml"
    config.write_text(FIXTURE_CONFIG)
    result = run_binary(
        binary,
        "--config",
        str(config),
        "--dataset",
        str(dataset),
        "--dry-run",
        "--start-frame",
        "2",
        "--max-frames",
        "3",
    )
    assert result.returncode == 0, result.stderr
    fields = summary_fields(result.stdout)
    assert fields["frames"] == "6"
    assert fields["checked"] == "3 frames decoded, 0 bad"
    assert fields["layout"] == "tum"


def test_one_failure_lists_unknown_key_wrong_type_and_bad_enum(binary, tmp_path: Path):
    config = tmp_path / "bad.yaml"
    config.write_text(
        FIXTURE_CONFIG.replace("type: rgbd", "type: rgdb").replace("height: 48", "height: tall")
        + "  fxx: 3\n"
    )
    result = run_binary(binary, "--config", str(config), "--print-config")
    assert result.returncode == 1
    assert result.stdout == ""
    message = result.stderr
    assert f"{config}: 3 problems" in message
    assert "line 2: camera.type = 'rgdb': expected one of: rgbd, stereo" in message
    assert "line 4: camera.height = 'tall': expected an integer" in message
    assert re.search(r"line 9: camera\.fxx: unknown key \(did you mean '(fx|fy)'\?\)", message)


def test_print_config_is_complete_yaml_that_loads_again(binary, tmp_path: Path):
    first = run_binary(binary, "--config", "configs/euroc.yaml", "--print-config")
    assert first.returncode == 0, first.stderr
    assert "right_from_left: [0.999997256478" in first.stdout
    printed = tmp_path / "printed.yaml"
    printed.write_text(first.stdout)
    second = run_binary(binary, "--config", str(printed), "--print-config")
    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--config", "nope.yaml", "--dry-run", "--dataset", "."], "nope.yaml: no such file"),
        (["--config", "configs/tum_fr1.yaml", "--dry-run", "--dataset", "/none"], "no such dataset folder"),
        (["--config", "configs/tum_fr1.yaml", "--dry-run"], "--dataset is required"),
        (["--config", "configs/tum_fr1.yaml", "--dry-run", "--dataset", str(ROOT)], "not a dataset folder"),
    ],
)
def test_errors_exit_non_zero_with_one_clear_message(binary, args, fragment):
    result = run_binary(binary, *args)
    assert result.returncode == 1
    assert fragment in result.stderr
    assert result.stderr.count("error:") == 1


def test_wrong_sensor_and_corrupt_frame(binary, tmp_path: Path):
    dataset = write_tum(tmp_path / "tum", frames=3)
    (dataset / "rgb" / sorted(p.name for p in (dataset / "rgb").iterdir())[1]).write_bytes(b"broken")
    config = tmp_path / "c.yaml"
    config.write_text(FIXTURE_CONFIG)
    stop = run_binary(binary, "--config", str(config), "--dataset", str(dataset), "--dry-run")
    assert stop.returncode == 1
    assert "cannot be decoded" in stop.stderr and "rgb.txt:3" in stop.stderr
    config.write_text(FIXTURE_CONFIG + "dataset:\n  on_bad_frame: skip\n")
    skip = run_binary(binary, "--config", str(config), "--dataset", str(dataset), "--dry-run")
    assert skip.returncode == 0, skip.stderr
    assert summary_fields(skip.stdout)["checked"] == "2 frames decoded, 1 bad"
    config.write_text(FIXTURE_CONFIG.replace("type: rgbd", "type: stereo") + "  baseline: 0.1\n")
    stereo = run_binary(binary, "--config", str(config), "--dataset", str(dataset), "--dry-run")
    assert stereo.returncode == 1
    assert "camera.type is 'stereo'" in stereo.stderr
    forced = run_binary(binary, "--config", "configs/sim_stereo.yaml", "--dataset", str(dataset), "--dry-run")
    assert forced.returncode == 1
    assert "dataset.layout is 'stillpoint' but the folder has no dataset.yaml" in forced.stderr
    assert "looks like a tum dataset" in forced.stderr


def test_usage_errors_exit_two(binary):
    assert run_binary(binary, "--dry-run").returncode == 2
    assert run_binary(binary, "--config", "configs/tum_fr1.yaml", "--max-frames", "0").returncode == 2
