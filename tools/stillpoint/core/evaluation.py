"""Trajectory evaluation on evo's metrics: APE/RPE with statistics, alignment, and coverage.

Every number that evo's command-line tools also compute (APE, RPE for a delta in frames) is
computed by evo's own classes after the same association and alignment steps, so `stillpoint eval`
agrees with `evo_ape` / `evo_rpe` run with the same options. Two things evo does not have are
added here: RPE over a delta of seconds (pairs chosen by timestamp, errors by evo's RPE formula),
and coverage of the reference timeline, so a run that lost track cannot look good by having
fewer poses.
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from evo.core import lie_algebra, metrics, sync
from evo.core.geometry import GeometryException
from evo.core.trajectory import PosePath3D, PoseTrajectory3D

from stillpoint.core.corrections import CORRECTIONS, correct_reference
from stillpoint.errors import StillpointError

ALIGNMENTS = ("se3", "sim3", "origin", "none")
STATISTICS = ("rmse", "mean", "median", "std", "min", "max", "sse")
RELATIONS = {
    "trans": (metrics.PoseRelation.translation_part, "m"),
    "rot": (metrics.PoseRelation.rotation_angle_deg, "deg"),
    "full": (metrics.PoseRelation.full_transformation, ""),
}
#: Seconds-delta pairs are accepted when |dt - delta| <= this fraction of delta (evo's default for RPE).
RELATIVE_DELTA_TOLERANCE = 0.1


@dataclass
class EvalOptions:
    max_diff: float = 0.02  # [s] largest |t_ref - t_est| for associated poses
    align: str = "se3"  # se3 (Umeyama), sim3 (Umeyama with scale, monocular), origin, none
    n_to_align: int = -1  # poses used for the alignment, from the start; -1: all
    delta_frames: int = 1  # RPE delta in frames
    delta_seconds: float = 1.0  # RPE delta in seconds
    reference_correction: str = "none"  # none, or bonn (marker -> camera; core/corrections.py)

    def check(self) -> None:
        problems = []
        if not self.max_diff > 0:
            problems.append(f"max_diff must be > 0 s (got {self.max_diff})")
        if self.align not in ALIGNMENTS:
            problems.append(f"align must be one of {', '.join(ALIGNMENTS)} (got '{self.align}')")
        if self.reference_correction not in CORRECTIONS:
            expected = ", ".join(CORRECTIONS)
            got = self.reference_correction
            problems.append(f"reference_correction must be one of {expected} (got '{got}')")
        if self.n_to_align == 0 or self.n_to_align < -1:
            problems.append(f"n_to_align must be -1 (all) or >= 1 (got {self.n_to_align})")
        if self.delta_frames < 1:
            problems.append(f"delta_frames must be >= 1 (got {self.delta_frames})")
        if not self.delta_seconds > 0:
            problems.append(f"delta_seconds must be > 0 (got {self.delta_seconds})")
        if problems:
            raise StillpointError("; ".join(problems))


@dataclass
class Metric:
    name: str  # e.g. "ape_trans", "rpe_rot_1f", "rpe_full_1s"
    unit: str  # "m", "deg" or "" (dimensionless)
    stats: dict[str, float]
    errors: np.ndarray = field(repr=False)
    times: np.ndarray = field(repr=False)  # seconds from the first associated pose, per error


@dataclass
class Coverage:
    reference_frames: int
    covered_frames: int
    fraction: float
    gaps: list[dict[str, float]]  # each: start, end [s, absolute], seconds

    @property
    def longest_gap(self) -> float:
        return max((gap["seconds"] for gap in self.gaps), default=0.0)


@dataclass
class Evaluation:
    options: EvalOptions
    reference_poses: int
    estimate_poses: int
    matched_poses: int
    alignment: dict[str, Any]
    metrics: dict[str, Metric]
    coverage: Coverage | None
    reference: PosePath3D = field(repr=False)  # associated (and for plots: aligned) copies
    estimate: PosePath3D = field(repr=False)

    def to_json(self) -> dict[str, Any]:
        return {
            "options": asdict(self.options),
            "reference_poses": self.reference_poses,
            "estimate_poses": self.estimate_poses,
            "matched_poses": self.matched_poses,
            "alignment": self.alignment,
            "metrics": {
                name: {"unit": metric.unit, "stats": metric.stats} for name, metric in self.metrics.items()
            },
            "coverage": None
            if self.coverage is None
            else {
                "reference_frames": self.coverage.reference_frames,
                "covered_frames": self.coverage.covered_frames,
                "fraction": self.coverage.fraction,
                "gap_count": len(self.coverage.gaps),
                "longest_gap_s": self.coverage.longest_gap,
                "gaps": self.coverage.gaps,
            },
        }


def statistics(errors: np.ndarray) -> dict[str, float]:
    """evo's statistics (PE.get_all_statistics), for error arrays evo does not compute itself."""
    squared = np.power(errors, 2)
    return {
        "rmse": math.sqrt(np.mean(squared)),
        "mean": float(np.mean(errors)),
        "median": float(np.median(errors)),
        "std": float(np.std(errors)),
        "min": float(np.min(errors)),
        "max": float(np.max(errors)),
        "sse": float(np.sum(squared)),
    }


def associate(reference: PosePath3D, estimate: PosePath3D, max_diff: float) -> tuple[PosePath3D, PosePath3D]:
    """Pairs poses by nearest timestamp within max_diff (evo's associate_trajectories); trajectories
    without timestamps (KITTI) are paired by index and must have the same length."""
    if isinstance(reference, PoseTrajectory3D) and isinstance(estimate, PoseTrajectory3D):
        overlap = min(reference.timestamps[-1], estimate.timestamps[-1]) - max(
            reference.timestamps[0], estimate.timestamps[0]
        )
        if overlap < -max_diff:
            raise StillpointError(
                "the reference and the estimate do not overlap in time: reference "
                f"{reference.timestamps[0]:.3f}..{reference.timestamps[-1]:.3f} s, estimate "
                f"{estimate.timestamps[0]:.3f}..{estimate.timestamps[-1]:.3f} s"
            )
        try:
            return sync.associate_trajectories(reference, estimate, max_diff=max_diff)
        except sync.SyncException as error:
            raise StillpointError(f"cannot associate the trajectories: {error}") from None
    if isinstance(reference, PoseTrajectory3D) != isinstance(estimate, PoseTrajectory3D):
        raise StillpointError("one trajectory has timestamps and the other not (KITTI): use the same format")
    if reference.num_poses != estimate.num_poses:
        raise StillpointError(
            f"trajectories without timestamps are paired by index and need the same length "
            f"(reference {reference.num_poses}, estimate {estimate.num_poses})"
        )
    return copy.deepcopy(reference), copy.deepcopy(estimate)


def align(reference: PosePath3D, estimate: PosePath3D, options: EvalOptions) -> dict[str, Any]:
    """Aligns `estimate` in place, exactly as evo_ape/evo_rpe do for -a, -as, --align_origin."""
    if options.align in ("se3", "sim3"):
        with_scale = options.align == "sim3"
        if options.n_to_align > estimate.num_poses:
            raise StillpointError(
                f"n_to_align is {options.n_to_align} but only {estimate.num_poses} poses are associated"
            )
        try:
            rotation, translation, scale = estimate.align(reference, with_scale, False, n=options.n_to_align)
        except GeometryException as error:
            raise StillpointError(
                f"Umeyama alignment is impossible ({error}): the associated positions lie on a line or a "
                "point; use --align-origin or --no-align"
            ) from None
        transform = lie_algebra.sim3(rotation, translation, scale)
    elif options.align == "origin":
        transform = estimate.align_origin(reference)
        scale = 1.0
    else:
        transform, scale = np.eye(4), 1.0
    return {"method": options.align, "scale": float(scale), "transform": np.asarray(transform).tolist()}


def _seconds(trajectory: PosePath3D, ids: list[int] | np.ndarray) -> np.ndarray:
    if isinstance(trajectory, PoseTrajectory3D):
        stamps = trajectory.timestamps
        return stamps[np.asarray(ids, dtype=int)] - stamps[0]
    return np.asarray(ids, dtype=float)


def ape(reference: PosePath3D, estimate: PosePath3D, relation: str) -> Metric:
    pose_relation, unit = RELATIONS[relation]
    metric = metrics.APE(pose_relation)
    metric.process_data((reference, estimate))
    times = _seconds(estimate, np.arange(estimate.num_poses))
    return Metric(f"ape_{relation}", unit, metric.get_all_statistics(), metric.error, times)


def rpe_frames(reference: PosePath3D, estimate: PosePath3D, relation: str, delta: int) -> Metric:
    pose_relation, unit = RELATIONS[relation]
    metric = metrics.RPE(pose_relation, delta=delta, delta_unit=metrics.Unit.frames, all_pairs=False)
    metric.process_data((reference, estimate))
    return Metric(
        f"rpe_{relation}_{delta}f",
        unit,
        metric.get_all_statistics(),
        metric.error,
        _seconds(estimate, metric.delta_ids),
    )


def pairs_by_seconds(stamps: np.ndarray, delta: float) -> list[tuple[int, int]]:
    """Consecutive pairs (i, j), each starting where the previous ended (as evo's consecutive
    pairs): j is the pose whose time after t_i is closest to delta, kept when it is within the
    tolerance; where no pose is, the search moves on to the next i."""
    tolerance = RELATIVE_DELTA_TOLERANCE * delta
    pairs = []
    i = 0
    while i < len(stamps) - 1:
        first_after = int(np.searchsorted(stamps, stamps[i] + delta, side="left"))
        candidates = [j for j in (first_after - 1, first_after) if i < j < len(stamps)]
        best = min(candidates, key=lambda j: abs(stamps[j] - stamps[i] - delta), default=None)
        if best is not None and abs(stamps[best] - stamps[i] - delta) <= tolerance:
            pairs.append((i, best))
            i = best
        else:
            i += 1
    return pairs


def relation_error(relation: str, errors_se3: list[np.ndarray]) -> np.ndarray:
    """The same reductions evo's RPE applies to its error poses E_i."""
    if relation == "trans":
        return np.array([np.linalg.norm(E[:3, 3]) for E in errors_se3])
    if relation == "rot":
        return np.array([abs(lie_algebra.so3_log_angle(E[:3, :3], True)) for E in errors_se3])
    return np.array([np.linalg.norm(E - np.eye(4)) for E in errors_se3])


def rpe_seconds(reference: PosePath3D, estimate: PosePath3D, relation: str, delta: float) -> Metric | None:
    """RPE for a delta in seconds; None when there are no timestamps or no pair spans the delta."""
    if not isinstance(estimate, PoseTrajectory3D):
        return None
    pairs = pairs_by_seconds(estimate.timestamps, delta)
    if not pairs:
        return None
    errors_se3 = [
        metrics.RPE.rpe_base(
            reference.poses_se3[i], reference.poses_se3[j], estimate.poses_se3[i], estimate.poses_se3[j]
        )
        for i, j in pairs
    ]
    errors = relation_error(relation, errors_se3)
    label = f"{delta:g}s"
    _, unit = RELATIONS[relation]
    return Metric(
        f"rpe_{relation}_{label}", unit, statistics(errors), errors, _seconds(estimate, [j for _, j in pairs])
    )


def nearest_distance(stamps: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """For each query time, the distance to the nearest of the sorted `stamps`."""
    index = np.searchsorted(stamps, queries)
    left = np.clip(index - 1, 0, len(stamps) - 1)
    right = np.clip(index, 0, len(stamps) - 1)
    return np.minimum(np.abs(queries - stamps[left]), np.abs(queries - stamps[right]))


def coverage(reference_stamps: np.ndarray, estimate: PosePath3D, max_diff: float) -> Coverage | None:
    """Which reference frames have an estimated pose within max_diff, and the gaps between them.
    A gap's length runs from its first to its last uncovered frame plus one frame period."""
    if not isinstance(estimate, PoseTrajectory3D) or len(reference_stamps) == 0:
        return None
    covered = nearest_distance(estimate.timestamps, reference_stamps) <= max_diff
    period = float(np.median(np.diff(reference_stamps))) if len(reference_stamps) > 1 else 0.0
    gaps = []
    start = None
    for index, is_covered in enumerate([*covered, True]):
        if not is_covered and start is None:
            start = index
        elif is_covered and start is not None:
            first, last = reference_stamps[start], reference_stamps[index - 1]
            gaps.append({"start": float(first), "end": float(last), "seconds": float(last - first + period)})
            start = None
    return Coverage(len(reference_stamps), int(covered.sum()), float(covered.mean()), gaps)


def evaluate(
    reference: PosePath3D,
    estimate: PosePath3D,
    options: EvalOptions | None = None,
    reference_frames: np.ndarray | None = None,
) -> Evaluation:
    """Associates, aligns and scores `estimate` against `reference` (neither is modified).

    reference_frames: timestamps of the frames the estimator was given, for coverage (e.g. a
    dataset's rgb.txt); by default the reference trajectory's own timestamps.
    """
    options = options or EvalOptions()
    options.check()
    reference = correct_reference(reference, options.reference_correction)
    ref, est = associate(reference, estimate, options.max_diff)
    if est.num_poses < 3:
        raise StillpointError(f"only {est.num_poses} poses could be associated (need at least 3)")
    alignment = align(ref, est, options)
    results: dict[str, Metric] = {}
    for relation in RELATIONS:
        results[f"ape_{relation}"] = ape(ref, est, relation)
    for relation in RELATIONS:
        metric = rpe_frames(ref, est, relation, options.delta_frames)
        results[metric.name] = metric
        timed = rpe_seconds(ref, est, relation, options.delta_seconds)
        if timed is not None:
            results[timed.name] = timed
    if reference_frames is None and isinstance(reference, PoseTrajectory3D):
        reference_frames = reference.timestamps
    cover = None
    if reference_frames is not None:
        cover = coverage(np.asarray(reference_frames, float), estimate, options.max_diff)
    return Evaluation(
        options, reference.num_poses, estimate.num_poses, est.num_poses, alignment, results, cover, ref, est
    )
