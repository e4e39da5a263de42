"""`stillpoint report DIR... --out report.html`: one self-contained HTML file (plotly.js embedded,
no network needed to open it) for evaluation folders (`stillpoint eval --out`), comparisons of
them, SLAM run folders and bench matrices (`stillpoint bench --out`).

What it shows, per kind of folder:
  eval      the APE/RPE table, coverage, the trajectory (ground truth and aligned estimate, top view
            and 3-D) and the APE over time; with run.json beside the estimate, as for a run folder
  run       per-stage timing distributions, masking statistics over the frames (masked area, mask
            age, features kept), the configuration and the commit the binary was built from
  bench     the matrix's cells (median [min, max] over the runs) and a chart of APE per sequence and
            configuration with the spread, the commits the runs were made at
Two or more eval folders of the same sequence also get the comparison table of `stillpoint
compare` (reduction % and improvement % against the baseline label).

The page counts its own script errors into `<html data-errors>` (a browser test reads it).
"""

from __future__ import annotations

import datetime
import html
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stillpoint.core.compare import DEFAULT_ROWS, RunRecord, comparison_rows, load_run, stage_times
from stillpoint.errors import StillpointError
from stillpoint.io.atomic import write_text_atomically
from stillpoint.io.json_files import load_json
from stillpoint.io.trajectory_files import read_trajectory

REPORT_STATS = ("rmse", "mean", "median", "max")
TIMING_CHART_SKIPPED = ("lock_wait", "map")  # near-zero stages that only crowd the timing chart
ERROR_COUNTER = """<script>
(function () {
  var root = document.documentElement;
  root.dataset.errors = "0";
  function count() { root.dataset.errors = String(Number(root.dataset.errors) + 1); }
  window.addEventListener("error", count);
  window.addEventListener("unhandledrejection", count);
  var original = console.error;
  console.error = function () { count(); return original.apply(console, arguments); };
})();
</script>"""
STYLE = """<style>
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f2f2f2; } td:first-child, th:first-child { text-align: left; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
.better { color: #087f23; } .worse { color: #b00020; }
section { border-top: 2px solid #ddd; margin-top: 1.5em; }
</style>"""


@dataclass
class Source:
    """One folder given to the report."""

    path: Path
    kind: str  # eval, run or bench
    title: str
    metrics: RunRecord | None = None  # eval
    metrics_file: dict | None = None  # eval: metrics.json as written
    run: dict | None = None  # run.json (run, or eval with run.json beside the estimate)
    bench: dict | None = None  # bench report.json
    commits: list[str] = field(default_factory=list)


def _run_json_beside(estimate: str | None) -> dict | None:
    if not estimate:
        return None
    run_file = Path(estimate).parent / "run.json"
    return load_json(run_file, "run.json") if run_file.is_file() else None


def _bench_commits(folder: Path) -> list[str]:
    commits = set()
    for status in folder.glob("runs/*/*/*/status.json"):
        try:
            commits.add(str(json.loads(status.read_text()).get("commit", "unknown")))
        except json.JSONDecodeError:
            commits.add("unreadable status.json")
    return sorted(commits)


def classify(folder: Path) -> Source:
    folder = Path(folder)
    if not folder.is_dir():
        raise StillpointError(f"{folder}: no such folder")
    if (folder / "metrics.json").is_file():
        record = load_run(folder)
        metrics = load_json(folder / "metrics.json", "metrics file")
        run = record.run or _run_json_beside(metrics.get("estimate"))
        commits = [str(run.get("commit", "unknown"))] if run else []
        title = f"{record.sequence} — {record.label}"
        return Source(folder, "eval", title, record, metrics, run, None, commits)
    if (folder / "report.json").is_file() and (folder / "runs").is_dir():
        bench = load_json(folder / "report.json", "bench report")
        if not isinstance(bench, dict) or "cells" not in bench:
            raise StillpointError(f"{folder / 'report.json'}: not a `stillpoint bench` report (no 'cells')")
        title = f"bench {bench.get('matrix', folder.name)}"
        commits = _bench_commits(folder) or [str(bench.get("commit", "unknown"))]
        return Source(folder, "bench", title, bench=bench, commits=commits)
    if (folder / "run.json").is_file():
        run = load_json(folder / "run.json", "run.json")
        commits = [str(run.get("commit", "unknown"))]
        return Source(folder, "run", f"run {folder.name}", run=run, commits=commits)
    raise StillpointError(
        f"{folder}: neither an eval folder (metrics.json), a bench folder (report.json + runs/) nor a "
        "SLAM run folder (run.json)"
    )


def _number(value: Any, digits: int = 4) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return html.escape(str(value))


def table(headers: list[str], rows: list[list[Any]]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{_number(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


class Figures:
    """plotly figures as HTML fragments; plotly.js is embedded once, with the first one."""

    def __init__(self):
        import plotly.io

        self._io = plotly.io
        self._embedded = False
        self.count = 0

    def html(self, figure) -> str:
        fragment = self._io.to_html(
            figure, full_html=False, include_plotlyjs="inline" if not self._embedded else False
        )
        self._embedded = True
        self.count += 1
        return fragment


def metrics_table(record: RunRecord) -> str:
    rows = []
    for metric, entry in record.metrics.items():
        stats = entry.get("stats", {})
        rows.append([metric, entry.get("unit") or "-", *[stats.get(s) for s in REPORT_STATS]])
    coverage = "–" if record.coverage is None else f"{100 * record.coverage:.1f} %"
    return table(["metric", "unit", *REPORT_STATS], rows) + f"<p>coverage of the reference: {coverage}</p>"


def evaluation_figures(source: Source, figures: Figures) -> str:
    """The trajectory (top view and 3-D: the reference, corrected as the evaluation corrected it,
    and the estimate under the stored alignment) and the APE over time, from one evaluation of the
    files metrics.json names (it keeps only the statistics)."""
    import plotly.graph_objects as go

    from stillpoint.core.corrections import correct_reference
    from stillpoint.core.evaluation import EvalOptions, evaluate

    metrics = source.metrics_file
    options = EvalOptions(**metrics["options"])
    reference = read_trajectory(Path(metrics["groundtruth"]))
    estimate = read_trajectory(Path(metrics["estimate"]))
    ape = evaluate(reference, estimate, options).metrics["ape_trans"]
    transform = np.asarray(metrics["alignment"]["transform"], float)  # scale included (sim3)
    aligned = estimate.positions_xyz @ transform[:3, :3].T + transform[:3, 3]
    ref = correct_reference(reference, options.reference_correction).positions_xyz
    top = go.Figure(
        [
            go.Scatter(x=ref[:, 0], y=ref[:, 1], name="ground truth", mode="lines"),
            go.Scatter(x=aligned[:, 0], y=aligned[:, 1], name="estimate (aligned)", mode="lines"),
        ]
    )
    top.update_layout(title="trajectory, top view [m]", yaxis_scaleanchor="x", height=480)
    space = go.Figure(
        [
            go.Scatter3d(x=ref[:, 0], y=ref[:, 1], z=ref[:, 2], name="ground truth", mode="lines"),
            go.Scatter3d(x=aligned[:, 0], y=aligned[:, 1], z=aligned[:, 2], name="estimate", mode="lines"),
        ]
    )
    space.update_layout(title="trajectory, 3-D [m]", height=520, scene_aspectmode="data")
    over_time = go.Figure([go.Scatter(x=ape.times, y=ape.errors, mode="lines", name="APE")])
    over_time.update_layout(title="APE (translation) over time", xaxis_title="s", yaxis_title="m", height=320)
    return figures.html(top) + figures.html(space) + figures.html(over_time)


def timing_figure(run: dict, figures: Figures) -> str:
    import plotly.graph_objects as go

    times = stage_times(run)
    figure = go.Figure(
        [go.Box(y=values, name=stage) for stage, values in times.items() if stage not in TIMING_CHART_SKIPPED]
    )
    figure.update_layout(title="per-frame time by stage [ms]", yaxis_type="log", height=420, showlegend=False)
    rows = [
        [stage, float(np.median(v)), float(np.percentile(v, 90)), float(np.percentile(v, 99))]
        for stage, v in times.items()
    ]
    return figures.html(figure) + table(["stage", "median ms", "p90 ms", "p99 ms"], rows)


def masking_figure(run: dict, figures: Figures) -> str:
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    frames = run.get("frames") or []
    index = [f.get("index", i) for i, f in enumerate(frames)]
    masked = [f.get("masked_area", 0.0) for f in frames]
    if not any(masked):
        return "<p>No frame was masked (masking off, or no dynamic object found).</p>"
    age = [i - f["mask_frame"] if f.get("mask_frame", -1) >= 0 else None for i, f in zip(index, frames)]
    titles = ("masked area", "mask age", "features")
    figure = make_subplots(rows=3, cols=1, shared_xaxes=True, subplot_titles=titles)
    traces = [
        (1, "masked area (share of the image)", masked),
        (2, "mask age [frames]", age),
        (3, "features", [f.get("features") for f in frames]),
        (3, "inliers", [f.get("inliers") for f in frames]),
    ]
    for row, name, values in traces:
        figure.add_trace(go.Scatter(x=index, y=values, name=name), row=row, col=1)
    figure.update_layout(title="masking over the frames", height=620)
    return figures.html(figure)


def run_section(run: dict, figures: Figures) -> str:
    summary = run.get("summary", {})
    rows = [[key, value] for key, value in summary.items() if not isinstance(value, dict)]
    state = "complete" if run.get("complete", True) else f"incomplete: {run.get('reason')}"
    parts = [
        f"<p>{html.escape(str(run.get('mode')))} run, {state}; binary {html.escape(str(run.get('version')))} "
        f"at commit <code>{html.escape(str(run.get('commit', 'unknown')))}</code></p>",
        table(["summary", "value"], rows),
        timing_figure(run, figures),
        masking_figure(run, figures),
        "<details><summary>configuration</summary>"
        f"<pre>{html.escape(run.get('config') or '')}</pre></details>",
    ]
    return "".join(parts)


def bench_section(source: Source, figures: Figures) -> str:
    import plotly.graph_objects as go

    cells = source.bench["cells"]
    rows, bars = [], {}
    for cell in cells:
        ape = (cell.get("metrics") or {}).get("ape_trans", {}).get("rmse")
        cover = cell.get("coverage")
        spread = None if ape is None else f"{ape['median']:.4g} [{ape['min']:.4g}, {ape['max']:.4g}]"
        coverage = None if not cover else f"{cover['median']:.1f}"
        runs = f"{cell['ok']}/{cell['ok'] + len(cell['failed'])}"
        rows.append([cell["sequence"], cell["configuration"], runs, spread, coverage])
        if ape is not None:
            bars.setdefault(cell["configuration"], []).append((cell["sequence"], ape))
    figure = go.Figure(
        [
            go.Bar(
                name=configuration,
                x=[s for s, _ in values],
                y=[a["median"] for _, a in values],
                error_y={
                    "type": "data",
                    "symmetric": False,
                    "array": [a["max"] - a["median"] for _, a in values],
                    "arrayminus": [a["median"] - a["min"] for _, a in values],
                },
            )
            for configuration, values in bars.items()
        ]
    )
    figure.update_layout(title="APE RMSE [m]: median, bars to min and max", barmode="group", height=440)
    headers = ["sequence", "configuration", "runs ok", "ape_trans rmse [m]", "coverage %"]
    return table(headers, rows) + (figures.html(figure) if bars else "<p>No run finished.</p>")


def comparison_section(sources: list[Source], baseline: str | None) -> str:
    records = [s.metrics for s in sources if s.metrics is not None]
    if len(records) < 2:
        return ""
    label = baseline or records[0].label
    try:
        headers, rows = comparison_rows(records, label, DEFAULT_ROWS)
    except StillpointError as error:
        return f"<section><h2>Comparison</h2><p>{html.escape(str(error))}</p></section>"
    cells = []
    for row in rows:
        *values, reduction, improvement = row
        css = "" if reduction is None else ("better" if reduction > 0 else "worse")
        extra = "".join(f"<td class='{css}'>{_number(v, 3)}</td>" for v in (reduction, improvement))
        cells.append("<tr>" + "".join(f"<td>{_number(v)}</td>" for v in values) + extra + "</tr>")
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    explained = (
        "<p>reduction % = (baseline − value) / baseline; improvement % = (baseline − value) / value "
        f"(the convention of papers that report it). Baseline: <b>{html.escape(label)}</b>.</p>"
    )
    return f"<section><h2>Comparison</h2>{explained}<table><tr>{head}</tr>{''.join(cells)}</table></section>"


def source_section(source: Source, figures: Figures) -> str:
    title, path = html.escape(source.title), html.escape(str(source.path))
    parts = [f"<section><h2>{title}</h2><p><code>{path}</code></p>"]
    if source.kind == "eval":
        parts += [
            metrics_table(source.metrics),
            evaluation_figures(source, figures),
        ]
    if source.kind == "bench":
        commits = ", ".join(source.commits) or "unknown"
        parts.append(f"<p>runs made at commit(s): <code>{html.escape(commits)}</code></p>")
        parts.append(bench_section(source, figures))
    if source.run is not None:
        parts.append(run_section(source.run, figures))
    parts.append("</section>")
    return "".join(parts)


def build_report(folders: list[Path], baseline: str | None = None, title: str = "Stillpoint report") -> str:
    if not folders:
        raise StillpointError("give at least one folder (eval, run or bench output)")
    from stillpoint.runner.bench import current_commit

    sources = [classify(folder) for folder in folders]
    figures = Figures()
    body = [source_section(source, figures) for source in sources]
    created = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    header = (
        f"<h1>{html.escape(title)}</h1><p>{len(sources)} folder(s); written {created} by the tools at commit "
        f"<code>{html.escape(current_commit())}</code>.</p>"
    )
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title>{ERROR_COUNTER}{STYLE}</head><body>"
        f"{header}{comparison_section(sources, baseline)}{''.join(body)}</body></html>"
    )


def write_report(folders: list[Path], out: Path, baseline: str | None = None) -> Path:
    if out.suffix.lower() not in (".html", ".htm"):
        raise StillpointError(f"{out}: the report file must end in .html")
    text = build_report(folders, baseline)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomically(out, text)
    return out
