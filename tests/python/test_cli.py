"""The `stillpoint` Python command: doctor, run forwarding, error handling."""

from __future__ import annotations

import json

import pytest

from stillpoint.cli import doctor, main, masks
from stillpoint.errors import StillpointError
from stillpoint.paths import BINARY_ENV, slam_binary


def test_doctor_reports_binary_opencv_packages_and_shared(binary, capsys):
    assert main.main(["doctor", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["binary"]["ok"] is True
    assert report["binary"]["version"] == "0.1.0"
    assert report["binary"]["commit"] not in ("", "unknown")  # built from this checkout
    assert report["binary"]["opencv"].startswith("4.")
    assert report["packages"]["evo"] is not None
    assert set(report["shared"]) == {"path", "datasets", "models"}


def test_doctor_text_names_what_is_missing(binary, monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("STILLPOINT_SHARED", str(tmp_path / "absent"))
    monkeypatch.setenv(BINARY_ENV, str(tmp_path / "no-binary"))
    assert doctor.report() == 1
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


def _subcommand_paths(parser, prefix=()):
    """Every subcommand path of an argparse parser, e.g. ("bag", "convert")."""
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield (*prefix, name)
                yield from _subcommand_paths(sub, (*prefix, name))


def test_help_of_every_subcommand_prints_without_a_traceback(capsys):
    # `sim` parses its own sub-subcommands (augment, measure, sheet) from argv.
    nested_sim = [("sim", "augment"), ("sim", "measure"), ("sim", "sheet")]
    paths = [(), *_subcommand_paths(main.build_parser()), *nested_sim]
    assert ("compare",) in paths and ("bag", "convert") in paths
    for path in paths:
        try:
            code = main.main([*path, "--help"])  # `run` forwards --help to stillpoint-slam
        except SystemExit as exited:
            code = exited.code
        assert code == 0, path
        if path != ("run",):
            assert "usage:" in capsys.readouterr().out, path


def test_unexpected_exceptions_are_one_message_with_a_pointer_to_debug(monkeypatch, capsys):
    def broken(args, extra):
        raise KeyError("boom")

    parser = main.build_parser
    monkeypatch.setattr(main, "build_parser", lambda: _with_handler(parser(), "doctor", broken))
    assert main.main(["doctor"]) == 1
    err = capsys.readouterr().err
    assert "internal error: KeyError" in err and "--debug" in err and "Traceback" not in err
    with pytest.raises(KeyError):
        main.main(["doctor", "--debug"])


def _with_handler(parser, command, handler):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            action.choices[command].set_defaults(handler=handler)
    return parser


@pytest.mark.parametrize("program", ["stillpoint-slam", "stillpoint-segment"])
def test_help_of_the_executables(binary, program):
    import subprocess

    result = subprocess.run([str(binary.with_name(program)), "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "--config" in result.stdout


def test_every_cli_module_has_the_one_entry_point_signature():
    import inspect

    for module in main.SUBCOMMANDS:
        parameters = list(inspect.signature(module.main).parameters)
        assert len(parameters) == 1, module.__name__
    with pytest.raises(SystemExit) as exited:
        masks.main(["score", "--help"])  # `masks score` through its module's main(argv)
    assert exited.value.code == 0
