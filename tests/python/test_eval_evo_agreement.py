"""`stillpoint eval` against evo's own command-line tools on real reference trajectories."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from evo.tools import file_interface

from stillpoint.core.evaluation import STATISTICS, EvalOptions
from stillpoint.runner.evaluate import EvalRequest, run_evaluation

EVO_BIN = Path(sys.executable).parent
TOLERANCE = 1e-9
pytestmark = pytest.mark.slow  # runs the evo command-line tools on whole trajectories

RELATIONS = {"trans": "trans_part", "rot": "angle_deg", "full": "full"}
ALIGN_FLAGS = {"se3": ["-a"], "sim3": ["-as"], "origin": ["--align_origin"], "none": []}


def evo_stats(tool: str, ref: Path, est: Path, relation: str, align: str, n_to_align: int, tmp: Path) -> dict:
    out = tmp / f"{tool}_{relation}_{align}_{n_to_align}.zip"
    command = [
        str(EVO_BIN / tool),
        "tum",
        str(ref),
        str(est),
        "--t_max_diff",
        "0.02",
        "--pose_relation",
        RELATIONS[relation],
        *ALIGN_FLAGS[align],
        "--save_results",
        str(out),
        "--no_warnings",
    ]
    if n_to_align != -1:
        command += ["--n_to_align", str(n_to_align)]
    if tool == "evo_rpe":
        command += ["--delta", "1", "--delta_unit", "f"]
    subprocess.run(command, check=True, capture_output=True, text=True)
    return file_interface.load_res_file(out).stats


CASES = [
    # (folder, reference, estimate, alignment, n_to_align)
    ("tum_fr2_desk", "fr2_desk_groundtruth.txt", "fr2_desk_ORB.txt", "se3", -1),
    ("tum_fr1_xyz", "freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", "se3", -1),
    ("tum_fr1_xyz", "freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", "sim3", -1),
    ("tum_fr1_xyz", "freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", "origin", -1),
    ("tum_fr1_xyz", "freiburg1_xyz-groundtruth.txt", "freiburg1_xyz-rgbdslam.txt", "se3", 100),
]


@pytest.mark.parametrize(("folder", "ref_name", "est_name", "align", "n_to_align"), CASES)
def test_metrics_equal_evo_cli(shared_datasets, tmp_path, folder, ref_name, est_name, align, n_to_align):
    ref = shared_datasets / "reference_trajectories" / folder / ref_name
    est = shared_datasets / "reference_trajectories" / folder / est_name
    options = EvalOptions(max_diff=0.02, align=align, n_to_align=n_to_align)
    evaluation, _ = run_evaluation(EvalRequest(ref, est, options=options, allow_duplicates=True))
    relations = RELATIONS if align == "se3" and n_to_align == -1 else {"trans": "trans_part"}
    for relation in relations:
        for tool, name in (("evo_ape", f"ape_{relation}"), ("evo_rpe", f"rpe_{relation}_1f")):
            expected = evo_stats(tool, ref, est, relation, align, n_to_align, tmp_path)
            ours = evaluation.metrics[name].stats
            for stat in STATISTICS:
                assert ours[stat] == pytest.approx(expected[stat], rel=TOLERANCE, abs=TOLERANCE), (name, stat)
