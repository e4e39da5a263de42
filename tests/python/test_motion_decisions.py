"""Scoring the motion check's decisions against motion labels, on hand-made records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from stillpoint.cli.main import main as stillpoint_main
from stillpoint.core.motion_decisions import score_decisions
from stillpoint.errors import StillpointError


def write(tmp_path: Path, states: list[tuple[str, bool]], moving: list[int]) -> tuple[Path, Path]:
    """A run whose one region (instance 1) has the given (state, used) per frame, and its labels."""
    frames = [
        {"index": i, "motion_check": {"regions": [{"label": "mask 1", "state": state, "used": used}]}}
        for i, (state, used) in enumerate(states)
    ]
    run = tmp_path / "run.json"
    run.write_text(json.dumps({"frames": frames}))
    labels = tmp_path / "instances.json"
    labels.write_text(
        json.dumps({"format": "stillpoint-sim-instances", "instances": [{"id": 1, "moving": moving}]})
    )
    return run, labels


def test_windows_after_appearing_and_after_each_change_are_left_out(tmp_path):
    # Still for 10 frames, then moving for 6: judged static from frame 4, masked from frame 12.
    states = [("untested", False)] * 4 + [("static", True)] * 8 + [("moving", False)] * 4
    # Frames 10 and 11 moving but used: the start window (2 frames) forgives them in the score
    # but they are still reported as used while moving.
    run, labels = write(tmp_path, states, [0] * 10 + [1] * 6)
    scores = score_decisions(run, labels, confirm=4, start=2)[1]
    assert scores.used_while_moving == [10, 11]
    # judged: frames 4..9 (still, static: right) and 12..15 (moving, masked: right)
    assert (scores.judged, scores.right) == (10, 10)


def test_a_wrong_state_counts_against_it(tmp_path):
    run, labels = write(tmp_path, [("moving", False)] * 8, [0] * 8)
    scores = score_decisions(run, labels, confirm=2, start=1)[1]
    assert (scores.judged, scores.right) == (6, 0)


def test_bad_input_is_named(tmp_path, capsys):
    run, labels = write(tmp_path, [("static", True)], [0])
    with pytest.raises(StillpointError, match=r"instances\.json: not found"):
        score_decisions(run, tmp_path / "missing" / "instances.json")
    run.write_text(json.dumps({"frames": [{"index": 0, "motion_check": None}]}))
    with pytest.raises(StillpointError, match="no motion check records"):
        score_decisions(run, labels)
    labels.write_text("{}")
    assert stillpoint_main(["masks", "decisions", str(tmp_path), str(tmp_path)]) != 0
    assert "not a stillpoint sim instances.json" in capsys.readouterr().err


def test_config_yaml_keeps_off_and_yes_as_words(tmp_path):
    # PyYAML's YAML 1.1 reads `off` as False; rewritten configs then said `false`, which
    # stillpoint-slam refuses for dynamic.motion_check.
    from stillpoint.io.yaml_files import load_yaml

    path = tmp_path / "c.yaml"
    path.write_text("dynamic: {motion_check: off, enabled: false, other: yes, on_bad_frame: skip}\n")
    assert load_yaml(path, "config") == {
        "dynamic": {"motion_check": "off", "enabled": False, "other": "yes", "on_bad_frame": "skip"}
    }
