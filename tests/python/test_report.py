"""`stillpoint report`: the self-contained HTML report, opened in a real (headless) browser."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from stillpoint.cli import bench, main
from stillpoint.errors import StillpointError
from stillpoint.view.browser import find_browser, rendered_dom
from stillpoint.view.report import build_report, write_report
from test_bench import TWO_NOISES, write_matrix

pytestmark = pytest.mark.slow
PLOTLY_SCRIPT = re.compile(r"<script>/\*\*\s*\* plotly\.js.*?</script>", re.S)


@pytest.fixture(scope="module")
def bench_out(tmp_path_factory) -> Path:
    """A bench matrix of the stand-in estimator (two configurations, three repeats): report.html
    is written by default, and each run folder is an eval folder with its run.json."""
    root = tmp_path_factory.mktemp("report")
    out = root / "result"
    assert bench.run_bench(write_matrix(root, TWO_NOISES), out, jobs=2) == 0
    return out


def needs_browser() -> None:
    if find_browser() is None:
        pytest.skip("Chromium is not installed (Debian package chromium; tools/setup.sh installs it)")


def eval_folders(out: Path) -> list[Path]:
    return [out / "runs" / "fixture" / "precise" / "00", out / "runs" / "fixture" / "noisy" / "00"]


def test_bench_writes_the_html_report_beside_report_md(bench_out):
    page = (bench_out / "report.html").read_text()
    assert "<h2>bench harness</h2>" in page
    assert "| fixture | precise" not in page  # HTML tables, not the Markdown copy
    assert "<td>fixture</td><td>precise</td><td>3/3</td>" in page
    assert "plotly.js" in page and not re.search(r"<script[^>]*\ssrc=", page)  # embedded: no network needed
    assert json.loads((bench_out / "report.json").read_text())["commit"]


def test_a_report_of_two_evals_compares_them_against_the_baseline(bench_out, tmp_path):
    out = write_report(eval_folders(bench_out), tmp_path / "report.html", baseline="precise")
    page = out.read_text()
    assert "<h2>Comparison</h2>" in page and "Baseline: <b>precise</b>" in page
    assert page.count("<h2>fixture — ") == 2
    assert "per-frame time by stage" in page  # the stand-in's run.json beside each eval
    assert "<td>ape_trans rmse</td>" in page and "class='worse'" in page  # noisy is worse than precise


@pytest.mark.parametrize("what", ["bench", "evals"])
def test_the_report_renders_in_chromium_without_script_errors(bench_out, tmp_path, what):
    needs_browser()
    folders = [bench_out] if what == "bench" else eval_folders(bench_out)
    page = write_report(folders, tmp_path / "report.html")
    dom = rendered_dom(page)
    assert 'data-errors="0"' in dom
    figures = page.read_text().count("Plotly.newPlot(")
    # bench: the APE chart; per eval: two trajectory views, APE over time, timing (no masking)
    assert figures == (1 if what == "bench" else 2 * 4)
    assert dom.count('class="plot-container plotly"') == figures  # every figure was drawn
    assert "<table>" in dom


def test_the_error_count_catches_a_page_whose_scripts_fail(bench_out, tmp_path):
    needs_browser()
    page = write_report([bench_out], tmp_path / "report.html")
    text = page.read_text()
    stripped, removed = PLOTLY_SCRIPT.subn("", text)
    assert removed == 1
    broken = tmp_path / "broken.html"
    broken.write_text(stripped)  # plotly.js gone: every figure's `Plotly.newPlot` throws
    dom = rendered_dom(broken)
    assert 'data-errors="0"' not in dom and "data-errors=" in dom


def test_the_screenshot_is_written_by_the_report_command(bench_out, tmp_path, capsys):
    needs_browser()
    shot = tmp_path / "report.png"
    assert (
        main.main(["report", str(bench_out), "--out", str(tmp_path / "r.html"), "--screenshot", str(shot)])
        == 0
    )
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20_000


def test_folders_that_are_nothing_the_report_knows_are_named(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    with pytest.raises(StillpointError, match="neither an eval folder"):
        build_report([tmp_path / "empty"])
    assert main.main(["report", str(tmp_path / "missing"), "--out", str(tmp_path / "r.html")]) == 1
    assert "no such folder" in capsys.readouterr().err
    assert main.main(["report", str(tmp_path / "empty"), "--out", str(tmp_path / "r.txt")]) == 1
    assert not (tmp_path / "r.html").exists()
