"""The `stillpoint` Python command: doctor, run forwarding, error handling."""

from __future__ import annotations

import json

import pytest

from stillpoint.cli import doctor, main
from stillpoint.errors import StillpointError
from stillpoint.paths import BINARY_ENV, slam_binary


def test_doctor_reports_binary_opencv_packages_and_shared(binary, capsys):
    assert main.main(["doctor", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["binary"]["ok"] is True
    assert report["binary"]["version"] == "0.1.0"
    assert report["binary"]["opencv"].startswith("4.")
    assert report["packages"]["evo"] is not None
    assert set(report["shared"]) == {"path", "datasets", "models"}


def test_doctor_text_names_what_is_missing(binary, monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("STILLPOINT_SHARED", str(tmp_path / "absent"))
    monkeypatch.setenv(BINARY_ENV, str(tmp_path / "no-binary"))
    assert doctor.main() == 1
    text = capsys.readouterr().out
    assert "not built" in text
    assert "shared data       not found" in text


def test_run_forwards_arguments_and_exit_code(binary, capsys):
    assert main.main(["run", "--config", "configs/tum_fr1.yaml", "--print-config"]) == 0
    assert main.main(["run", "--config", "missing.yaml"]) == 1


def test_missing_binary_is_a_clear_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv(BINARY_ENV, str(tmp_path / "nothing"))
    with pytest.raises(StillpointError, match="SLAM binary was not found"):
        slam_binary()
    assert main.main(["run", "--config", "x"]) == 1
    assert "stillpoint run: error: the SLAM binary was not found" in capsys.readouterr().err


def test_unknown_arguments_are_rejected():
    with pytest.raises(SystemExit) as raised:
        main.main(["doctor", "--bogus"])
    assert raised.value.code == 2
