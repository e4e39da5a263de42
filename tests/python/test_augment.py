"""Compositing people into a real-layout RGB-D sequence."""

from __future__ import annotations

import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fixtures import FIXTURE_CONFIG, write_tum
from stillpoint.errors import StillpointError
from stillpoint.sim.augment import AugmentRequest, augment

CONFIG = FIXTURE_CONFIG + "  depth_factor: 5000.0\n"


def looking_forward_fixture(root: Path, frames: int = 12) -> Path:
    """A TUM fixture whose ground truth is a camera looking along +x (z up), moving slowly."""
    write_tum(root, frames=frames)
    # camera axes in the world: x (right) = -y, y (down) = -z, z (forward) = +x
    rotation = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    qx, qy, qz, qw = Rotation.from_matrix(rotation).as_quat()
    lines = []
    for line in (root / "groundtruth.txt").read_text().splitlines():
        t = line.split()[0]
        lines.append(f"{t} 0.0 {0.01 * len(lines):.4f} 1.5 {qx:.9f} {qy:.9f} {qz:.9f} {qw:.9f}")
    (root / "groundtruth.txt").write_text("\n".join(lines) + "\n")
    return root


def test_masks_are_exactly_the_replaced_pixels(tmp_path):
    source = looking_forward_fixture(tmp_path / "src")
    config = tmp_path / "cam.yaml"
    config.write_text(CONFIG)
    record = augment(AugmentRequest(source, tmp_path / "out", people=2, config=config))
    out = tmp_path / "out"
    assert record["frames"] == 12 and record["frames_with_person"] > 0
    assert (out / "groundtruth.txt").read_bytes() == (source / "groundtruth.txt").read_bytes()
    rgb_names = [line.split()[1] for line in (out / "rgb.txt").read_text().splitlines()[1:]]
    depth_names = [line.split()[1] for line in (out / "depth.txt").read_text().splitlines()[1:]]
    for rgb_name, depth_name in zip(rgb_names, depth_names):
        mask = cv2.imread(str(out / "mask" / Path(rgb_name).name), cv2.IMREAD_GRAYSCALE) > 0
        before = cv2.imread(str(source / rgb_name)).astype(int)
        after = cv2.imread(str(out / rgb_name)).astype(int)
        depth_before = cv2.imread(str(source / depth_name), cv2.IMREAD_UNCHANGED)
        depth_after = cv2.imread(str(out / depth_name), cv2.IMREAD_UNCHANGED)
        changed = (np.abs(after - before).max(axis=2) > 0) | (depth_after != depth_before)
        assert not (changed & ~mask).any()  # nothing outside the mask changed
        assert np.all((depth_after[mask] < depth_before[mask]) | (depth_before[mask] == 0))


def test_bad_inputs(tmp_path):
    with pytest.raises(StillpointError, match=r"rgb\.txt: missing"):
        augment(AugmentRequest(tmp_path, tmp_path / "out"))
    source = looking_forward_fixture(tmp_path / "src")
    (source / "groundtruth.txt").unlink()
    with pytest.raises(StillpointError, match=r"groundtruth\.txt: missing"):
        augment(AugmentRequest(source, tmp_path / "out"))
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_real_sequence_augmentation_runs_through_the_reader(shared_datasets, tmp_path, binary):
    record = augment(AugmentRequest(shared_datasets / "tum_fr1_rpy_first100", tmp_path / "aug", people=1))
    assert record["frames"] == 100 and record["frames_with_person"] >= 50
    result = subprocess.run(
        [str(binary), "--config", "configs/tum_fr1.yaml", "--dataset", str(tmp_path / "aug"), "--dry-run"],
        capture_output=True,
        text=True,
        check=False,
        cwd=Path(__file__).resolve().parents[2],
    )
    assert result.returncode == 0, result.stderr
    assert "checked:      100 frames decoded, 0 bad" in result.stdout
