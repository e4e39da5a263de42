"""`stillpoint-vocab` (train / convert / info) on images the test generates: deterministic training,
masks honoured, exact format round trips, and clear errors."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT


@pytest.fixture(scope="module")
def vocab(binary) -> Path:
    return binary.with_name("stillpoint-vocab")


@pytest.fixture(scope="module")
def walkers(tmp_path_factory) -> Path:
    """A short generated sequence with people walking and their exact masks (mask/)."""
    from stillpoint.sim.generate import SimRequest, generate

    out = tmp_path_factory.mktemp("sim") / "dynamic"
    generate(SimRequest(out, "dynamic", "tum", frames=12))
    return out


def run(vocab: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(vocab), *args], capture_output=True, text=True, check=False, cwd=ROOT)


def field(output: str, name: str) -> str:
    match = re.search(rf"^{name}:\s+(\S+)", output, re.M)
    assert match, output
    return match.group(1)


def test_help_and_usage(vocab):
    assert run(vocab).returncode == 2
    for command in ("train", "convert", "info"):
        result = run(vocab, command, "--help")
        assert result.returncode == 0 and command in result.stdout
    assert "checksum" in run(vocab, "--help").stdout


@pytest.mark.slow
def test_training_is_deterministic_masked_and_round_trips(vocab, walkers, tmp_path):
    small = ["--k", "6", "--levels", "3", "--images", str(walkers / "rgb")]
    one = run(vocab, "train", "--out", str(tmp_path / "one.spvoc"), *small, "--threads", "1")
    two = run(vocab, "train", "--out", str(tmp_path / "two.spvoc"), *small, "--threads", "2")
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    assert (tmp_path / "one.spvoc").read_bytes() == (tmp_path / "two.spvoc").read_bytes()
    assert int(field(one.stdout, "images")) == 12 and 36 < int(field(one.stdout, "words")) <= 216
    other_seed = run(vocab, "train", "--out", str(tmp_path / "seed2.spvoc"), *small, "--seed", "2")
    assert field(other_seed.stdout, "checksum") != field(one.stdout, "checksum")

    # Dataset frames go through the run's preparation: with the simulator's exact masks, corners on
    # the walkers are removed before any descriptor exists.
    masks = ["--set", "dynamic.enabled=true", "--set", "dynamic.source=folder"]
    masks += ["--set", f"dynamic.mask_folder={walkers / 'mask'}"]
    dataset = [
        "--dataset",
        str(walkers),
        "--config",
        str(walkers / "camera.yaml"),
        "--k",
        "6",
        "--levels",
        "3",
    ]
    masked = run(vocab, "train", "--out", str(tmp_path / "masked.txt"), *dataset, *masks, "--every", "3")
    assert masked.returncode == 0, masked.stderr
    assert int(field(masked.stdout, "images")) == 4
    removed = re.search(r"\((\d+) FAST corners masked\)", masked.stderr)
    assert removed and int(removed.group(1)) > 0, masked.stderr

    # text -> binary -> text: the same vocabulary (checksum) and the same bytes
    text = tmp_path / "masked.txt"
    assert text.read_text().startswith("6 3  0 0\n")  # DBoW2's header
    converted = run(vocab, "convert", str(text), str(tmp_path / "back.spvoc"))
    assert converted.returncode == 0, converted.stderr
    again = run(vocab, "convert", str(tmp_path / "back.spvoc"), str(tmp_path / "again.dat"), "--to", "text")
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "again.dat").read_bytes() == text.read_bytes()
    infos = [run(vocab, "info", str(p)) for p in (text, tmp_path / "back.spvoc", tmp_path / "again.dat")]
    assert len({field(i.stdout, "checksum") for i in infos}) == 1
    assert [field(i.stdout, "format") for i in infos] == ["DBoW2", "stillpoint", "DBoW2"]


def test_errors_name_what_is_wrong(vocab, tmp_path):
    missing = run(vocab, "info", str(tmp_path / "nothing.spvoc"))
    assert missing.returncode == 1 and "nothing.spvoc: no such vocabulary file" in missing.stderr
    foreign = run(vocab, "info", "README.md")
    assert foreign.returncode == 1 and "neither a Stillpoint binary one" in foreign.stderr
    assert "Traceback" not in foreign.stderr and "terminate" not in foreign.stderr
    nothing = run(vocab, "train", "--out", str(tmp_path / "v.spvoc"))
    assert (
        nothing.returncode == 1
        and "give at least one --dataset, --images folder or --sources file" in nothing.stderr
    )
    no_config = run(vocab, "train", "--out", str(tmp_path / "v.spvoc"), "--dataset", str(tmp_path))
    assert no_config.returncode == 1 and "--dataset needs --config" in no_config.stderr
    (tmp_path / "empty").mkdir()
    empty = run(vocab, "train", "--out", str(tmp_path / "v.spvoc"), "--images", str(tmp_path / "empty"))
    assert empty.returncode == 1 and "empty: no image files in it" in empty.stderr
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "a.png").write_bytes(b"not an image")
    broken = run(vocab, "train", "--out", str(tmp_path / "v.spvoc"), "--images", str(tmp_path / "broken"))
    assert broken.returncode == 1 and "a.png: cannot be decoded as an image" in broken.stderr
    assert not (tmp_path / "v.spvoc").exists()
