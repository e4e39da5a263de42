"""`stillpoint bench` and `stillpoint compare`, proven with the stand-in estimator fixture."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from fixtures import write_tum
from stillpoint.cli import bench, compare
from stillpoint.core.compare import improvement, reduction
from stillpoint.errors import StillpointError
from stillpoint.runner.bench import load_matrix

STAND_IN = Path(__file__).with_name("stand_in_estimator.py")


def write_matrix(folder: Path, configurations: str, repeats: int = 3) -> Path:
    write_tum(folder / "seq", frames=40)
    (folder / "cam.yaml").write_text("camera: {}\n")
    matrix = folder / "matrix.yaml"
    matrix.write_text(
        f"""name: harness
repeats: {repeats}
estimator: [{sys.executable}, {STAND_IN}]
eval: {{max_diff: 0.02, align: se3}}
sequences:
  - name: fixture
    dataset: seq
    config: cam.yaml
configurations:
{configurations}
"""
    )
    return matrix


TWO_NOISES = """  - name: precise
    set: {stand_in.noise: 0.002}
  - name: noisy
    set: {stand_in.noise: 0.05}
"""


@pytest.mark.slow
def test_bench_runs_every_cell_reports_medians_and_resumes(tmp_path, capsys):
    matrix = write_matrix(tmp_path, TWO_NOISES)
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out, jobs=2) == 0
    report = json.loads((out / "report.json").read_text())
    cells = {cell["configuration"]: cell for cell in report["cells"]}
    assert cells["precise"]["ok"] == 3 and cells["noisy"]["ok"] == 3
    precise = cells["precise"]["metrics"]["ape_trans"]["rmse"]
    noisy = cells["noisy"]["metrics"]["ape_trans"]["rmse"]
    assert precise["min"] <= precise["median"] <= precise["max"]
    assert noisy["median"] > 5 * precise["median"]
    # repeats differ (seeded by repeat index), so min < max
    assert noisy["min"] < noisy["max"]
    text = (out / "report.md").read_text()
    assert "| fixture | precise | 3/3 |" in text
    # Per-frame times pooled over the cell's runs (the stand-in's 40 frames x 3 runs).
    timing = cells["precise"]["timing_ms"]
    assert set(timing) == {"lookup", "total"}
    assert timing["total"]["median"] <= timing["total"]["p90"] <= timing["total"]["p99"]
    assert "## Timing per frame" in text and "| fixture | precise | total |" in text
    assert (out / "figures" / "ape_rmse.png").stat().st_size > 1000
    calls = (out / "runs" / "fixture" / "precise" / "calls.log").read_text().split()
    assert len(calls) == 3
    # A second run redoes nothing.
    assert bench.run_bench(matrix, out, jobs=2) == 0
    assert (out / "runs" / "fixture" / "precise" / "calls.log").read_text().split() == calls
    # compare: the noisy configuration against the precise one as baseline
    capsys.readouterr()
    run_a = out / "runs" / "fixture" / "precise" / "00"
    run_b = out / "runs" / "fixture" / "noisy" / "00"
    assert compare.compare_runs([run_a, run_b], baseline=str(run_a), style="md") == 0
    table = capsys.readouterr().out
    assert "| fixture | ape_trans rmse | m |" in table
    assert "| lookup |" in table and "| total |" in table


@pytest.mark.slow
def test_failed_and_lost_runs_are_reported_not_dropped(tmp_path, capsys):
    matrix = write_matrix(
        tmp_path,
        """  - name: fails
    set: {stand_in.fail: true}
  - name: lost
    set: {stand_in.lose_after: 1}
  - name: fine
""",
        repeats=2,
    )
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out, jobs=1) == 1
    report = json.loads((out / "report.json").read_text())
    cells = {cell["configuration"]: cell for cell in report["cells"]}
    assert cells["fails"]["ok"] == 0
    assert "estimator exited with 3" in cells["fails"]["failed"][0]["reason"]
    assert cells["lost"]["ok"] == 0 and "evaluation failed" in cells["lost"]["failed"][0]["reason"]
    assert cells["fine"]["ok"] == 2
    text = (out / "report.md").read_text()
    assert "## Failed or lost runs" in text and "fails / repeat 0" in text


def test_lost_half_shows_in_coverage(tmp_path):
    matrix = write_matrix(
        tmp_path,
        """  - name: half
    set: {stand_in.lose_after: 20}
""",
        repeats=1,
    )
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out) == 0
    cell = json.loads((out / "report.json").read_text())["cells"][0]
    assert cell["coverage"]["median"] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda t: t.replace("repeats: 3", "repeats: 0"), "repeats: expected a whole number >= 1"),
        (lambda t: t.replace("dataset: seq", "dataset: nowhere"), "sequences[0].dataset"),
        (lambda t: t + "colour: blue\n", "unknown key 'colour'"),
        (lambda t: t.replace("align: se3", "align: sideways"), "eval.align"),
        (lambda t: t.replace("name: noisy", "name: precise"), "configuration name 'precise' is used twice"),
        (lambda t: t.replace("name: noisy", "name: noisy\n    mode: fast"), "configurations[1].mode"),
        (
            lambda t: t.replace("name: noisy", "name: false"),  # (off is a word, as stillpoint-slam reads it)
            "configurations[1].name: False is not text; quote it",
        ),
        (
            lambda t: t.replace("config: cam.yaml", "config: cam.yaml\n    reference_correction: vicon"),
            "sequences[0].reference_correction",
        ),
    ],
)
def test_bad_matrix_files_list_their_problems(tmp_path, edit, fragment):
    matrix = write_matrix(tmp_path, TWO_NOISES)
    matrix.write_text(edit(matrix.read_text()))
    with pytest.raises(StillpointError) as raised:
        load_matrix(matrix)
    assert fragment in str(raised.value)


def test_reduction_and_improvement_conventions():
    # The reference's fr3/walking_xyz: ORB-SLAM3 0.273 m, YOLO11-ORBSLAM3 0.0174 m.
    assert reduction(0.273, 0.0174) == pytest.approx(93.626, abs=1e-3)
    assert improvement(0.273, 0.0174) == pytest.approx(1468.97, abs=1e-2)
    assert reduction(0.0, 1.0) is None and improvement(1.0, 0.0) is None


def test_modes_choose_how_the_estimator_runs(tmp_path):
    from stillpoint.runner.bench import estimator_command, plan

    matrix = write_matrix(
        tmp_path,
        "  - name: seq\n  - name: live\n    mode: realtime\n  - name: free\n    mode: threaded\n"
        "    args: [--threads, 1]\n",
        repeats=1,
    )
    commands = {
        spec.configuration.name: estimator_command(load_matrix(matrix), spec, Path("slam"))
        for spec in plan(load_matrix(matrix), tmp_path / "out")
    }
    assert "--sequential" in commands["seq"] and "--realtime" not in commands["seq"]
    assert "--realtime" in commands["live"] and "--sequential" not in commands["live"]
    assert "--realtime" not in commands["free"] and "--sequential" not in commands["free"]
    assert commands["free"][-2:] == ["--threads", "1"]


@pytest.mark.slow
def test_a_start_frame_sweep_gives_a_spread_to_deterministic_runs(tmp_path):
    matrix = write_matrix(tmp_path, "  - name: noisy\n    set: {stand_in.noise: 0.05}\n", repeats=1)
    matrix.write_text(matrix.read_text().replace("repeats: 1\n", "repeats: 1\nstart_frames: [0, 5, 10]\n"))
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out, jobs=1) == 0
    runs = sorted(p.name for p in (out / "runs" / "fixture" / "noisy").iterdir() if p.is_dir())
    assert runs == ["s0000-00", "s0005-00", "s0010-00"]
    status = json.loads((out / "runs" / "fixture" / "noisy" / "s0010-00" / "status.json").read_text())
    assert "--start-frame 10" in " ".join(status["command"])
    metrics = json.loads((out / "runs" / "fixture" / "noisy" / "s0010-00" / "metrics.json").read_text())
    assert metrics["coverage"]["fraction"] == 1.0  # coverage counts the frames the run was given
    cell = json.loads((out / "report.json").read_text())["cells"][0]
    assert cell["ok"] == 3
    spread = cell["metrics"]["ape_trans"]["rmse"]
    assert spread["min"] < spread["max"]
    bad = tmp_path / "bad.yaml"
    bad.write_text(matrix.read_text().replace("start_frames: [0, 5, 10]", "start_frames: [0, 0]"))
    with pytest.raises(StillpointError, match="start_frames"):
        load_matrix(bad)


@pytest.mark.slow
def test_strides_make_cells_of_their_own_and_coverage_counts_the_strided_frames(tmp_path):
    matrix = write_matrix(tmp_path, "  - name: noisy\n    set: {stand_in.noise: 0.05}\n", repeats=1)
    matrix.write_text(matrix.read_text().replace("repeats: 1\n", "repeats: 1\nstrides: [1, 3]\n"))
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out, jobs=1) == 0
    cells = {c["configuration"]: c for c in json.loads((out / "report.json").read_text())["cells"]}
    assert set(cells) == {"noisy-stride1", "noisy-stride3"}
    status = json.loads((out / "runs" / "fixture" / "noisy-stride3" / "00" / "status.json").read_text())
    assert "--stride 3" in " ".join(status["command"])
    plain = json.loads((out / "runs" / "fixture" / "noisy-stride1" / "00" / "status.json").read_text())
    assert "--stride" not in plain["command"]
    metrics = json.loads((out / "runs" / "fixture" / "noisy-stride3" / "00" / "metrics.json").read_text())
    assert metrics["stride"] == 3
    assert metrics["coverage"]["reference_frames"] == 14  # 40 frames, every 3rd
    assert metrics["coverage"]["fraction"] == 1.0


def test_stride_errors_name_the_key_and_the_value(tmp_path):
    matrix = write_matrix(tmp_path, "  - name: a\n    stride: 0\n", repeats=1)
    with pytest.raises(
        StillpointError, match=r"configurations\[0\]\.stride: expected a whole number >= 1, got 0"
    ):
        load_matrix(matrix)
    matrix = write_matrix(tmp_path / "two", "  - name: a\n    stride: 2\n", repeats=1)
    assert load_matrix(matrix).configurations[0].stride == 2
    with pytest.raises(StillpointError, match="the matrix sets strides itself"):
        bench.run_bench(matrix, tmp_path / "out", stride=3)
    with pytest.raises(StillpointError, match="--stride must be >= 1"):
        bench.run_bench(
            write_matrix(tmp_path / "one", "  - name: a\n", repeats=1), tmp_path / "out", stride=0
        )
    matrix.write_text(matrix.read_text().replace("repeats: 1\n", "repeats: 1\nstrides: [1, 1]\n"))
    with pytest.raises(StillpointError, match="strides: expected a list of different whole numbers"):
        load_matrix(matrix)


def test_timing_prints_percentiles_per_window_and_names_bad_input(tmp_path, capsys):
    from stillpoint.cli import timing

    run = tmp_path / "run"
    run.mkdir()
    frames = [{"times_ms": {"track": float(i), "total": 2.0 * i}} for i in range(10)]
    (run / "run.json").write_text(json.dumps({"frames": frames}))
    rows = timing.timing_table([run], 5, ["track"])
    assert [row[1] for row in rows] == ["0-4", "5-9"]
    assert rows[0][3:] == [2.0, pytest.approx(3.6), pytest.approx(3.96)]  # median, p90, p99 of 0..4
    assert rows[1][3] == 7.0
    assert timing.show([run], None, None) == 0
    assert "total" in capsys.readouterr().out
    with pytest.raises(StillpointError, match="no stage lock_wait; the run has track, total"):
        timing.timing_table([run], None, ["lock_wait"])
    with pytest.raises(StillpointError, match=r"no run\.json"):
        timing.timing_table([tmp_path], None, None)
    with pytest.raises(StillpointError, match="--windows must be >= 1"):
        timing.timing_table([run], 0, None)
    with pytest.raises(StillpointError, match="no keyframe records"):
        timing.timing_table([run], None, None, keyframes=True)


def test_timing_of_keyframes_windows_local_mapping_by_frame(tmp_path, capsys):
    from stillpoint.cli import timing

    run = tmp_path / "run"
    run.mkdir()
    records = [
        {
            "frame": f,
            "times_ms": {"ba": 10.0 * n, "total": 12.0 * n},
            "ba": {"fixed": n, "observations": 100 * n},
        }
        for n, f in enumerate([0, 3, 7, 12, 25])
    ]
    (run / "run.json").write_text(json.dumps({"frames": [], "keyframes": records}))
    rows = timing.timing_table([run], 10, ["ba_ms", "ba_fixed"], keyframes=True)
    # frames 0-9: keyframes 0, 1, 2; 10-19: keyframe 3; 20-29: keyframe 4
    assert [(row[1], row[2], row[3]) for row in rows] == [
        ("0-9", "ba_ms", 10.0),
        ("0-9", "ba_fixed", 1.0),
        ("10-19", "ba_ms", 30.0),
        ("10-19", "ba_fixed", 3.0),
        ("20-29", "ba_ms", 40.0),
        ("20-29", "ba_fixed", 4.0),
    ]
    assert timing.show([run], None, ["ba_observations"], keyframes=True) == 0
    out = capsys.readouterr().out
    assert "0-25" in out and "200" in out  # the median of 0, 100, ..., 400
    with pytest.raises(StillpointError, match="no stage ba_points; the run has ba_ms, total_ms, ba_fixed"):
        timing.timing_table([run], None, ["ba_points"], keyframes=True)
    records[2].pop("ba")
    (run / "run.json").write_text(json.dumps({"frames": [], "keyframes": records}))
    with pytest.raises(StillpointError, match="do not all have the same fields"):
        timing.timing_table([run], None, None, keyframes=True)


def test_damaged_json_beside_a_run_is_named_not_a_traceback(tmp_path):
    from stillpoint.core.compare import load_run

    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.json").write_text(
        json.dumps({"format": "stillpoint-metrics", "sequence": "s", "label": "l", "metrics": {}})
    )
    assert load_run(run).run is None  # no run.json beside it: fine
    (run / "run.json").write_text("{cut")
    with pytest.raises(StillpointError, match=r"run\.json: not valid JSON \(run\.json\)"):
        load_run(run)
    (run / "metrics.json").write_text("[1, 2")
    with pytest.raises(StillpointError, match=r"metrics\.json: not valid JSON \(metrics file\)"):
        load_run(run)
