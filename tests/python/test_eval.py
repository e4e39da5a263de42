"""Evaluation on synthetic trajectories with exact answers, bad input, and the CLI outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from evo.core import lie_algebra, metrics
from evo.core.trajectory import PoseTrajectory3D

from stillpoint.cli import main
from stillpoint.core.evaluation import EvalOptions, evaluate, pairs_by_seconds
from stillpoint.errors import StillpointError
from stillpoint.io.trajectory_files import TrajectoryFileError, read_trajectory
from stillpoint.runner.evaluate import EvalRequest, run_evaluation

RATE = 10.0  # Hz


def circle_trajectory(n: int = 120, rate: float = RATE, start: float = 100.0) -> PoseTrajectory3D:
    t = start + np.arange(n) / rate
    angle = t - start
    xyz = np.stack([np.cos(angle), np.sin(angle), 0.1 * angle], axis=1)
    poses = [
        lie_algebra.se3(lie_algebra.so3_exp(np.array([0.0, 0.0, a]) + 0.05 * np.sin(3 * a)), p)
        for a, p in zip(angle, xyz)
    ]
    return PoseTrajectory3D(poses_se3=poses, timestamps=t)


def write_tum(path: Path, trajectory: PoseTrajectory3D) -> Path:
    rows = []
    for t, p, q in zip(trajectory.timestamps, trajectory.positions_xyz, trajectory.orientations_quat_wxyz):
        rows.append(f"{t:.6f} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} {q[1]:.9f} {q[2]:.9f} {q[3]:.9f} {q[0]:.9f}")
    path.write_text("\n".join(rows) + "\n")
    return path


def moved(trajectory: PoseTrajectory3D, transform: np.ndarray, scale: float = 1.0) -> PoseTrajectory3D:
    copy = PoseTrajectory3D(
        poses_se3=[p.copy() for p in trajectory.poses_se3], timestamps=trajectory.timestamps.copy()
    )
    copy.scale(scale)
    copy.transform(transform)
    return copy


TRANSFORM = lie_algebra.se3(lie_algebra.so3_exp(np.array([0.3, -0.2, 1.1])), np.array([2.0, -1.0, 0.5]))


def test_rigidly_moved_estimate_has_zero_error_after_se3_alignment():
    gt = circle_trajectory()
    result = evaluate(gt, moved(gt, TRANSFORM))
    for name, metric in result.metrics.items():
        assert metric.stats["rmse"] < 1e-9, name
    assert result.matched_poses == gt.num_poses
    assert result.coverage.fraction == 1.0 and result.coverage.gaps == []


def test_sim3_recovers_scale_and_se3_does_not():
    gt = circle_trajectory()
    est = moved(gt, TRANSFORM, scale=2.5)
    sim3 = evaluate(gt, est, EvalOptions(align="sim3"))
    assert sim3.alignment["scale"] == pytest.approx(1 / 2.5, rel=1e-9)
    assert sim3.metrics["ape_trans"].stats["rmse"] < 1e-9
    assert evaluate(gt, est).metrics["ape_trans"].stats["rmse"] > 0.1


def test_known_translation_offset_gives_exact_ape_without_alignment():
    gt = circle_trajectory()
    offset = lie_algebra.se3(np.eye(3), np.array([0.03, 0.0, -0.04]))
    est = PoseTrajectory3D(poses_se3=[offset @ p for p in gt.poses_se3], timestamps=gt.timestamps)
    result = evaluate(gt, est, EvalOptions(align="none"))
    assert result.metrics["ape_trans"].stats["max"] == pytest.approx(0.05, abs=1e-12)
    assert result.metrics["ape_trans"].stats["min"] == pytest.approx(0.05, abs=1e-12)
    assert result.metrics["rpe_trans_1f"].stats["max"] < 1e-12  # a world-frame offset has no relative error


def test_rpe_over_seconds_equals_evo_over_the_same_frames():
    gt = circle_trajectory(121)  # 12 whole seconds: the last 1 s pair ends on the last pose
    rng = np.random.default_rng(1)
    noisy = [
        p @ lie_algebra.se3(lie_algebra.so3_exp(rng.normal(0, 0.01, 3)), rng.normal(0, 0.01, 3))
        for p in gt.poses_se3
    ]
    est = PoseTrajectory3D(poses_se3=noisy, timestamps=gt.timestamps)
    ours = evaluate(gt, est, EvalOptions(align="none", delta_seconds=1.0))
    for relation, pose_relation in (
        ("trans", metrics.PoseRelation.translation_part),
        ("rot", metrics.PoseRelation.rotation_angle_deg),
        ("full", metrics.PoseRelation.full_transformation),
    ):
        evo = metrics.RPE(pose_relation, delta=int(RATE), delta_unit=metrics.Unit.frames)
        evo.process_data((gt, est))
        for stat, value in evo.get_all_statistics().items():
            assert ours.metrics[f"rpe_{relation}_1s"].stats[stat] == pytest.approx(value, rel=1e-12), stat


def test_pairs_by_seconds_tolerate_jitter_and_skip_holes():
    stamps = np.array([0.0, 0.5, 1.02, 1.5, 2.0, 4.0, 5.05])
    assert pairs_by_seconds(stamps, 1.0) == [(0, 2), (2, 4), (5, 6)]


def test_coverage_reports_a_tracking_loss():
    gt = circle_trajectory(100)
    keep = np.r_[0:40, 60:100]
    est = PoseTrajectory3D(poses_se3=[gt.poses_se3[i] for i in keep], timestamps=gt.timestamps[keep])
    result = evaluate(gt, est)
    assert result.coverage.fraction == pytest.approx(0.8)
    assert len(result.coverage.gaps) == 1
    assert result.coverage.gaps[0]["seconds"] == pytest.approx(20 / RATE)
    assert result.coverage.gaps[0]["start"] == pytest.approx(gt.timestamps[40])


def test_no_overlap_and_too_few_poses_are_errors():
    gt = circle_trajectory(50)
    later = circle_trajectory(50, start=1000.0)
    with pytest.raises(StillpointError, match="do not overlap in time"):
        evaluate(gt, later)
    with pytest.raises(StillpointError, match="n_to_align"):
        evaluate(gt, gt, EvalOptions(n_to_align=0))


def test_repeated_stamps_are_kept_with_a_warning_unless_strict(tmp_path, capsys):
    path = tmp_path / "t.txt"
    path.write_text("1.0 0 0 0 0 0 0 1\n1.0 0.1 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n3.0 0 0 0 0 0 0 1\n")
    assert read_trajectory(path).num_poses == 4  # evo keeps both
    warning = capsys.readouterr().err
    assert "1 timestamp(s) repeat" in warning and "line 2" in warning and "--strict-stamps" in warning
    with pytest.raises(TrajectoryFileError, match=r":2: timestamp 1\.0 repeats the one on line 1"):
        read_trajectory(path, allow_duplicates=False)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n", ":2: expected 8 values"),
        ("1.0 0 0 0 0 0 0 1\n2.0 0 nan 0 0 0 0 1\n", ":2: 'nan' is not a finite number"),
        ("2.0 0 0 0 0 0 0 1\n1.0 0 0 0 0 0 0 1\n", ":2: timestamp 1.0 is earlier than"),
        ("1.0 0 0 0 0 0 0 3\n", ":1: quaternion is not of unit length"),
        ("# nothing\n", "has no poses"),
        ("1.0 0 0 0 0 x 0 1\n", ":1: 'x' is not a number"),
        ("1 2 3\n", "cannot tell the format"),
    ],
)
def test_bad_trajectory_files_name_file_and_line(tmp_path, text, fragment):
    path = tmp_path / "t.txt"
    path.write_text(text)
    with pytest.raises(TrajectoryFileError, match=None) as raised:
        read_trajectory(path)
    assert fragment in str(raised.value)
    assert str(path) in str(raised.value)


def test_kitti_and_euroc_formats(tmp_path):
    gt = circle_trajectory(30)
    kitti = tmp_path / "k.txt"
    kitti.write_text("\n".join(" ".join(f"{v:.12f}" for v in p[:3, :4].ravel()) for p in gt.poses_se3) + "\n")
    euroc = tmp_path / "e.csv"
    lines = ["#timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z"]
    for t, p, q in zip(gt.timestamps, gt.positions_xyz, gt.orientations_quat_wxyz):
        lines.append(",".join([str(round(t * 1e9)), *(f"{v:.12f}" for v in (*p, *q))]))
    euroc.write_text("\n".join(lines) + "\n")
    k = read_trajectory(kitti)
    e = read_trajectory(euroc)
    assert k.num_poses == 30 and not hasattr(k, "timestamps")
    assert e.timestamps[3] == pytest.approx(gt.timestamps[3], abs=1e-9)
    result = evaluate(k, read_trajectory(kitti))
    assert result.metrics["ape_trans"].stats["rmse"] < 1e-9
    assert "rpe_trans_1s" not in result.metrics and result.coverage is None


def test_cli_writes_metrics_and_plots_atomically(tmp_path, capsys):
    gt = write_tum(tmp_path / "gt.txt", circle_trajectory())
    est = write_tum(tmp_path / "est.txt", moved(circle_trajectory(), TRANSFORM))
    out = tmp_path / "result"
    assert (
        main.main(["eval", str(gt), str(est), "--out", str(out), "--name", "circle", "--label", "ours"]) == 0
    )
    printed = capsys.readouterr().out
    assert "ape_trans" in printed and "coverage: 100.0%" in printed
    record = json.loads((out / "metrics.json").read_text())
    assert record["sequence"] == "circle" and record["label"] == "ours"
    assert record["metrics"]["ape_trans"]["unit"] == "m"
    assert set(record["metrics"]["ape_trans"]["stats"]) == {
        "rmse",
        "mean",
        "median",
        "std",
        "min",
        "max",
        "sse",
    }
    for name in ("trajectory.png", "trajectory_ape.png", "ape_over_time.png", "rpe_over_time.png"):
        assert (out / name).stat().st_size > 1000
    assert [p.name for p in tmp_path.iterdir() if "partial" in p.name] == []


def test_cli_failure_leaves_nothing_behind(tmp_path, capsys):
    gt = write_tum(tmp_path / "gt.txt", circle_trajectory())
    bad = tmp_path / "bad.txt"
    bad.write_text("1.0 0 0\n")
    out = tmp_path / "result"
    assert main.main(["eval", str(gt), str(bad), "--out", str(out)]) == 1
    assert "bad.txt:1" in capsys.readouterr().err
    assert not out.exists()
    assert list(tmp_path.glob(".result*")) == []


def test_frames_list_defines_coverage(tmp_path):
    gt_traj = circle_trajectory(100)
    gt = write_tum(tmp_path / "gt.txt", gt_traj)
    est = write_tum(
        tmp_path / "est.txt",
        PoseTrajectory3D(poses_se3=gt_traj.poses_se3[:50], timestamps=gt_traj.timestamps[:50]),
    )
    frames = tmp_path / "rgb.txt"
    frames.write_text(
        "# t file\n" + "".join(f"{t:.6f} rgb/{i}.png\n" for i, t in enumerate(gt_traj.timestamps[:60]))
    )
    evaluation, record = run_evaluation(EvalRequest(gt, est, frames=frames))
    assert evaluation.coverage.reference_frames == 60
    assert record["coverage"]["fraction"] == pytest.approx(50 / 60)


def test_bonn_reference_correction_maps_marker_poses_to_the_camera():
    from stillpoint.core.corrections import BONN_T_M, BONN_T_ROS, correct_reference

    marker = circle_trajectory(40)
    camera = correct_reference(marker, "bonn")
    for raw, fixed in zip(marker.poses_se3, camera.poses_se3):
        product = BONN_T_ROS @ raw @ BONN_T_ROS @ BONN_T_M
        np.testing.assert_allclose(fixed[:3, 3], product[:3, 3], atol=1e-12)  # positions exactly
        np.testing.assert_allclose(fixed[:3, :3] @ fixed[:3, :3].T, np.eye(3), atol=1e-12)  # a rotation
        assert np.linalg.det(fixed[:3, :3]) > 0
    # The camera centre is offset from the marker, so the raw file scores a camera-exact
    # estimate worse than the corrected one does.
    exact = moved(camera, TRANSFORM)
    corrected = evaluate(marker, exact, EvalOptions(reference_correction="bonn"))
    raw = evaluate(marker, exact, EvalOptions())
    assert corrected.metrics["ape_trans"].stats["rmse"] < 1e-9
    assert raw.metrics["ape_trans"].stats["rmse"] > 1e-3
    assert corrected.to_json()["options"]["reference_correction"] == "bonn"
    with pytest.raises(StillpointError, match="reference_correction must be one of"):
        evaluate(marker, exact, EvalOptions(reference_correction="tum"))


def test_mask_scores_are_exact_on_known_masks(tmp_path, capsys):
    import cv2

    (tmp_path / "truth").mkdir()
    (tmp_path / "ours").mkdir()
    truth = np.zeros((40, 50), np.uint8)
    truth[10:30, 10:30] = 3  # an instance value: any non-zero counts
    ours = np.zeros_like(truth)
    ours[10:30, 20:40] = 255  # half of the person, and as much background
    cv2.imwrite(str(tmp_path / "truth" / "a.png"), truth)
    cv2.imwrite(str(tmp_path / "ours" / "a.png"), ours)
    cv2.imwrite(str(tmp_path / "truth" / "b.png"), np.zeros_like(truth))  # nobody: skipped
    cv2.imwrite(str(tmp_path / "ours" / "b.png"), ours)
    assert main.main(["masks", "score", str(tmp_path / "truth"), str(tmp_path / "ours"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] == 1 and summary["skipped_small"] == 1
    assert summary["iou_median"] == pytest.approx(200 / 600)
    assert summary["recall_median"] == pytest.approx(0.5)
    assert summary["precision_median"] == pytest.approx(0.5)
    (tmp_path / "truth" / "a.png").unlink()
    assert main.main(["masks", "score", str(tmp_path / "truth"), str(tmp_path / "ours")]) == 1
    assert "a.png: missing or not a decodable mask image" in capsys.readouterr().err


def test_atomically_written_files_and_folders_get_the_usual_permissions(tmp_path):
    import os

    from stillpoint.io.atomic import atomic_directory, write_text_atomically

    umask = os.umask(0o022)
    try:
        write_text_atomically(tmp_path / "report.md", "text")
        with atomic_directory(tmp_path / "eval") as work:
            (work / "metrics.json").write_text("{}")
    finally:
        os.umask(umask)
    assert (tmp_path / "report.md").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "eval").stat().st_mode & 0o777 == 0o755
