"""`stillpoint bench --scheduler local`: the matrix on a Dask LocalCluster of 2 workers started by
the test gives the report of a local `--jobs 2` run; a worker killed mid-job has the job done
elsewhere; an interrupted bench resumes; a crashing estimator is reported, not scored."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from stillpoint.cli import bench
from stillpoint.errors import StillpointError
from stillpoint.runner.bench import load_matrix
from stillpoint.runner.cluster import ClusterOptions, parse_data_root, remap, run_on_cluster
from test_bench import TWO_NOISES, write_matrix

pytestmark = pytest.mark.slow
COMMIT = "test-commit"


def calls(out: Path, configuration: str) -> list[str]:
    log = out / "runs" / "fixture" / configuration / "calls.log"
    return log.read_text().split() if log.is_file() else []


def report(out: Path) -> tuple[str, dict]:
    """report.md and report.json without what differs between any two runs: the measured times
    (and the output folder's name)."""
    text = (out / "report.json").read_text().replace(str(out.resolve()), "OUT").replace(str(out), "OUT")
    data = json.loads(text)
    for cell in data["cells"]:
        assert cell.pop("timing_ms")["total"]["p99"] >= 0
    markdown = (out / "report.md").read_text()
    timing_start = markdown.index("## Timing per frame")
    timing_end = markdown.find("\n## ", timing_start + 1)
    return markdown[:timing_start] + (markdown[timing_end:] if timing_end >= 0 else ""), data


def test_a_local_cluster_gives_the_local_report_and_resumes(tmp_path):
    matrix = write_matrix(tmp_path, TWO_NOISES, repeats=2)
    local, cluster = tmp_path / "local", tmp_path / "cluster"
    assert bench.run_bench(matrix, local, jobs=2, commit=COMMIT) == 0
    assert bench.run_bench(matrix, cluster, jobs=2, scheduler="local", commit=COMMIT) == 0
    assert report(cluster) == report(local)
    assert sorted(calls(cluster, "precise")) == ["00", "01"]
    # An interrupted bench: two runs never finished. Only those are done again.
    for name in ("precise/01", "noisy/00"):
        (cluster / "runs" / "fixture" / name / "status.json").unlink()
    assert bench.run_bench(matrix, cluster, jobs=2, scheduler="local", commit=COMMIT) == 0
    assert (
        sorted(calls(cluster, "precise")) == ["00", "01", "01"] and calls(cluster, "noisy").count("00") == 2
    )
    assert report(cluster) == report(local)
    # Another commit: every run is done again.
    assert bench.run_bench(matrix, cluster, jobs=2, scheduler="local", commit="other") == 0
    assert len(calls(cluster, "precise")) == 5


def test_a_worker_killed_mid_job_has_the_job_done_elsewhere(tmp_path):
    marker = tmp_path / "killed.txt"
    configurations = f"""  - name: killer
    set: {{stand_in.kill_parent_once: {marker}}}
  - name: plain
"""
    matrix = write_matrix(tmp_path, configurations, repeats=2)
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out, jobs=2, scheduler="local", commit=COMMIT) == 0
    assert marker.is_file()  # a worker was killed during one of the runs
    cells = {c["configuration"]: c for c in json.loads((out / "report.json").read_text())["cells"]}
    assert cells["killer"]["ok"] == 2 and cells["plain"]["ok"] == 2 and not cells["killer"]["failed"]


def test_a_crashing_estimator_is_reported_with_its_signal_never_scored(tmp_path, capsys):
    configurations = """  - name: crashing
    set: {stand_in.crash: true}
  - name: fine
"""
    matrix = write_matrix(tmp_path, configurations, repeats=1)
    out = tmp_path / "result"
    assert bench.run_bench(matrix, out, jobs=2, scheduler="local", commit=COMMIT) == 1
    status = json.loads((out / "runs" / "fixture" / "crashing" / "00" / "status.json").read_text())
    assert status["state"] == "failed" and status["reason"] == "estimator crashed (SIGSEGV)"
    assert "crashing on request" in status["stderr"]
    assert not (out / "runs" / "fixture" / "crashing" / "00" / "metrics.json").exists()
    assert "crashing / repeat 0: estimator crashed (SIGSEGV)" in (out / "report.md").read_text()


def test_data_root_mapping_and_bad_scheduler(tmp_path):
    mapping = parse_data_root([f"{tmp_path}=/mnt/cluster/data"])
    assert remap(tmp_path / "seq" / "rgb.txt", mapping) == Path("/mnt/cluster/data/seq/rgb.txt")
    assert remap(Path("/elsewhere/x"), mapping) == Path("/elsewhere/x")
    with pytest.raises(StillpointError, match="expected LOCAL=REMOTE"):
        parse_data_root(["/only/one/side"])
    matrix = write_matrix(tmp_path, TWO_NOISES, repeats=1)
    with pytest.raises(StillpointError, match="needs --scheduler"):
        bench.run_bench(matrix, tmp_path / "r", data_root=[f"{tmp_path}=/x"])
    nobody = ClusterOptions("tcp://127.0.0.1:9", connect_timeout_s=2)  # nothing listens on port 9
    with pytest.raises(StillpointError, match=r"--scheduler tcp://127\.0\.0\.1:9: cannot connect"):
        run_on_cluster(nobody, load_matrix(matrix), [], Path("unused"), None, COMMIT)
