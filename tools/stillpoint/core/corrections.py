"""Corrections applied to a reference trajectory before it is compared (`stillpoint eval
--reference-correction`).

bonn: the Bonn RGB-D Dynamic ground truth is the pose of the motion-capture marker body, not of
the camera's optical frame. The dataset documents the correction
    T_cam = T_ros · T_gt · T_ros · T_m
with T_ros = [[-1,0,0,0],[0,0,1,0],[0,1,0,0],[0,0,0,1]] and the calibrated T_m below (see
../shared/datasets/bonn_crowd_busy100/PROVENANCE.md). T_m is a calibrated 4x4 that is not a rigid
transform (its 3x3 block has a scale of about 1.05 and a slight shear), so the product is not
either: the positions are used as they come out, and each orientation is the nearest rotation of
the product's 3x3 block (SVD). ATE, which uses positions only, is unaffected by that projection.
Published Bonn numbers often use the raw file: reports must say which one they use.
"""

from __future__ import annotations

import copy

import numpy as np
from evo.core.trajectory import PosePath3D, PoseTrajectory3D

from stillpoint.errors import StillpointError

BONN_T_ROS = np.array([[-1.0, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
BONN_T_M = np.array(
    [
        [1.0157, 0.1828, -0.2389, 0.0113],
        [0.0009, -0.8431, -0.6413, -0.0098],
        [-0.3009, 0.6147, -0.8085, 0.0111],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


def nearest_rotation(matrix: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(matrix)
    rotation = u @ vt
    if np.linalg.det(rotation) < 0:
        u[:, -1] *= -1
        rotation = u @ vt
    return rotation


def bonn_camera_pose(marker_pose: np.ndarray) -> np.ndarray:
    """T_cam = T_ros · T_gt · T_ros · T_m, its 3x3 block projected to the nearest rotation."""
    product = BONN_T_ROS @ marker_pose @ BONN_T_ROS @ BONN_T_M
    pose = np.eye(4)
    pose[:3, :3] = nearest_rotation(product[:3, :3])
    pose[:3, 3] = product[:3, 3]
    return pose


CORRECTIONS = {"none": None, "bonn": bonn_camera_pose}


def correct_reference(reference: PosePath3D, name: str) -> PosePath3D:
    """A corrected copy of `reference` (the same object for `none`)."""
    if name not in CORRECTIONS:
        raise StillpointError(
            f"unknown reference correction '{name}'; expected one of {', '.join(CORRECTIONS)}"
        )
    correction = CORRECTIONS[name]
    if correction is None:
        return reference
    poses = [correction(pose) for pose in reference.poses_se3]
    if isinstance(reference, PoseTrajectory3D):
        return PoseTrajectory3D(poses_se3=poses, timestamps=copy.copy(reference.timestamps))
    return PosePath3D(poses_se3=poses)
