"""The stillpoint-slam command line: dry runs, config errors, exit codes."""

from __future__ import annotations

import json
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
    # masking is on in every config; the dry run loads the model a run would use
    assert fields["masking"].startswith("yolo, policy sync")
    assert "(loaded: 80 classes, instance masks)" in fields["model"]
    assert fields["classes"] == "person"
    assert fields["loop closing"].startswith("on, global BA on (10 iterations)")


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
    assert fields["loop closing"] == "off (it needs place.vocabulary to find revisited places)"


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
    assert "line 4: camera.type = 'rgdb': expected one of: rgbd, stereo" in message
    assert "line 6: camera.height = 'tall': expected an integer" in message
    assert re.search(r"line 11: camera\.fxx: unknown key \(did you mean '(fx|fy)'\?\)", message)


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
    stride = run_binary(binary, "--config", "configs/tum_fr1.yaml", "--stride", "0")
    assert stride.returncode == 2 and "--stride: expected a whole number >= 1, got '0'" in stride.stderr


# ---- runs as users run them: full sequences, interruptions, bad input -------------------------


@pytest.fixture(scope="module")
def sim_tum(tmp_path_factory) -> Path:
    """A short generated TUM-layout RGB-D sequence (40 frames) with exact ground truth."""
    from stillpoint.sim.generate import SimRequest, generate

    out = tmp_path_factory.mktemp("sim") / "ideal"
    generate(SimRequest(out, "ideal", "tum", frames=40))
    return out


def copy_sequence(source: Path, target: Path) -> Path:
    import shutil

    shutil.copytree(source, target)
    return target


def slam_run(binary: Path, sequence: Path, out: Path, *extra: str, cwd: Path = ROOT):
    import subprocess

    command = [str(binary), "--config", str(sequence / "camera.yaml"), "--dataset", str(sequence)]
    command += ["--out", str(out), *extra]
    return subprocess.run(command, capture_output=True, text=True, check=False, cwd=cwd)


@pytest.mark.slow
def test_colour_frames_without_depth_are_left_out_and_named_once(binary, sim_tum, tmp_path: Path):
    sequence = copy_sequence(sim_tum, tmp_path / "seq")
    lines = (sequence / "depth.txt").read_text().splitlines(keepends=True)
    entries = [i for i, line in enumerate(lines) if not line.startswith("#")]
    dropped = [entries[i] for i in (10, 11, 25)]
    (sequence / "depth.txt").write_text("".join(line for i, line in enumerate(lines) if i not in dropped))
    (sequence / "associations.txt").write_text("# an association list left by associate.py\n")
    result = slam_run(binary, sequence, tmp_path / "out", "--sequential")
    assert result.returncode == 0, result.stderr
    assert result.stderr.count("3 of 40 colour frames have no depth image") == 1
    assert "--association " + str(sequence / "associations.txt") in result.stderr
    run = json.loads((tmp_path / "out" / "run.json").read_text())
    assert run["complete"] is True and run["summary"]["frames"] == 37


@pytest.mark.slow
def test_set_paths_are_relative_to_the_working_directory(binary, sim_tum, tmp_path: Path):
    sequence = copy_sequence(sim_tum, tmp_path / "seq")
    folder = ["--set", "dynamic.enabled=true", "--set", "dynamic.source=folder"]
    on_command_line = slam_run(
        binary,
        Path("seq"),
        Path("out"),
        "--dry-run",
        *folder,
        "--set",
        "dynamic.mask_folder=seq/mask",
        cwd=tmp_path,
    )
    assert on_command_line.returncode == 0, on_command_line.stderr
    assert f"mask folder:  {sequence / 'mask'}" in on_command_line.stdout
    import yaml

    config = yaml.safe_load((sequence / "camera.yaml").read_text())  # in the file: relative to the file
    config["dynamic"].update(source="folder", mask_folder="mask")
    (sequence / "camera.yaml").write_text(yaml.safe_dump(config))
    in_file = slam_run(
        binary, Path("seq"), Path("out"), "--dry-run", "--set", "dynamic.enabled=true", cwd=tmp_path
    )
    assert in_file.returncode == 0, in_file.stderr
    assert f"mask folder:  {sequence / 'mask'}" in in_file.stdout


@pytest.mark.slow
def test_an_interrupted_run_writes_its_outputs_marked_incomplete(binary, sim_tum, tmp_path: Path):
    import signal
    import subprocess
    import time

    out = tmp_path / "out"
    command = [str(binary), "--config", str(sim_tum / "camera.yaml"), "--dataset", str(sim_tum)]
    process = subprocess.Popen([*command, "--out", str(out), "--realtime"], stdout=subprocess.PIPE, text=True)
    time.sleep(0.7)  # 40 frames at 30 Hz take 1.3 s
    process.send_signal(signal.SIGINT)
    stdout, _ = process.communicate(timeout=60)
    assert process.returncode == 130, stdout
    run = json.loads((out / "run.json").read_text())
    assert run["complete"] is False and run["reason"].startswith("interrupted (SIGINT)")
    assert 0 < run["summary"]["frames"] < 40
    assert len((out / "CameraTrajectory.txt").read_text().splitlines()) == run["summary"]["tracked"]
    assert "marked complete: false" in stdout


@pytest.mark.slow
def test_a_bad_frame_mid_run_stops_with_outputs_or_is_skipped_with_a_warning(binary, sim_tum, tmp_path: Path):
    sequence = copy_sequence(sim_tum, tmp_path / "seq")
    broken = sorted((sequence / "rgb").glob("*.png"))[20]
    broken.write_bytes(b"not a png")
    stop = slam_run(binary, sequence, tmp_path / "stop", "--sequential")
    assert stop.returncode == 1 and broken.name in stop.stderr
    run = json.loads((tmp_path / "stop" / "run.json").read_text())
    assert run["complete"] is False and broken.name in run["reason"]
    assert run["summary"]["frames"] == 20
    skip = slam_run(binary, sequence, tmp_path / "skip", "--sequential", "--set", "dataset.on_bad_frame=skip")
    assert skip.returncode == 0, skip.stderr
    assert "skipped frame 20:" in skip.stderr and broken.name in skip.stderr
    run = json.loads((tmp_path / "skip" / "run.json").read_text())
    assert (
        run["complete"] is True and run["summary"]["skipped_frames"] == 1 and broken.name in run["skipped"][0]
    )


@pytest.mark.slow
def test_a_stride_run_reads_every_nth_frame_and_records_the_selection(binary, sim_tum, tmp_path: Path):
    result = slam_run(
        binary, sim_tum, tmp_path / "out", "--sequential", "--stride", "3", "--start-frame", "1"
    )
    assert result.returncode == 0, result.stderr
    run = json.loads((tmp_path / "out" / "run.json").read_text())
    assert run["selection"] == {"start_frame": 1, "stride": 3, "max_frames": None}
    assert [f["index"] for f in run["frames"]] == list(range(1, 40, 3))
    stamps = [
        float(line.split()[0])
        for line in (tmp_path / "out" / "CameraTrajectory.txt").read_text().splitlines()
    ]
    listed = [
        float(line.split()[0]) for line in (sim_tum / "rgb.txt").read_text().splitlines() if line[0] != "#"
    ]
    assert stamps == pytest.approx(listed[1::3], abs=1e-6)


@pytest.mark.slow
def test_start_frame_past_the_end_and_ignored_keys(binary, sim_tum, tmp_path: Path):
    past = slam_run(binary, sim_tum, tmp_path / "out", "--start-frame", "40")
    assert past.returncode == 1
    assert "start frame 40 is past the end" in past.stderr and "it has 40 frames" in past.stderr
    ignored = slam_run(binary, sim_tum, tmp_path / "out", "--dry-run", "--set", "camera.baseline=0.1")
    assert ignored.returncode == 0, ignored.stderr
    assert "camera.baseline is ignored for rgbd" in ignored.stderr
    assert "masking:      off" in ignored.stdout
    slow_camera = slam_run(binary, sim_tum, tmp_path / "out", "--dry-run", "--set", "camera.fps=15")
    assert "the frames come at 30.0 Hz (median interval) but camera.fps is 15.0 Hz" in slow_camera.stderr
    assert "camera.fps" not in ignored.stderr  # 30 Hz frames, 30 Hz config: nothing to say
    unmasked = slam_run(
        binary, sim_tum, tmp_path / "out", "--dry-run", "--set", "dynamic.motion_check=instances"
    )
    assert "dynamic.motion_check is ignored without masking" in unmasked.stderr


@pytest.mark.slow
def test_a_missing_model_fails_at_start_up_naming_path_and_opt_out(binary, sim_tum, tmp_path: Path):
    missing = tmp_path / "models" / "absent.onnx"
    result = slam_run(
        binary,
        sim_tum,
        tmp_path / "out",
        "--set",
        "dynamic.enabled=true",
        "--set",
        f"dynamic.model={missing}",
    )
    assert result.returncode == 1
    for fragment in (str(missing), "../shared/models", "--set dynamic.enabled=false"):
        assert fragment in result.stderr
    assert not (tmp_path / "out").exists()  # nothing is created before the inputs are known good
    unwritable = slam_run(binary, sim_tum, Path("/proc/stillpoint-cannot-write-here"))
    assert unwritable.returncode == 1 and "cannot create the output folder" in unwritable.stderr
