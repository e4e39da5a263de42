"""Benchmark matrices: sequences x configurations x repeats, run, evaluated and summarised.

A run is one call of the estimator (stillpoint-slam by default) on one sequence with one
configuration, into its own folder. Its state is recorded in status.json when it ends, with the
commit it was made at, so a benchmark that is interrupted and started again redoes only the runs
that did not finish (or were made at another commit), and a failed, crashed or lost run is
reported as such instead of dropping out of the medians silently. Runs go to local processes
(`jobs`) or to a Dask cluster (runner/cluster.py); either way each run is the same `execute` call.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from stillpoint.core.corrections import CORRECTIONS
from stillpoint.core.evaluation import ALIGNMENTS, STATISTICS, EvalOptions
from stillpoint.errors import StillpointError
from stillpoint.io.atomic import write_text_atomically
from stillpoint.io.yaml_files import load_yaml

DEFAULT_REPEATS = 5
DEFAULT_TIMEOUT_S = 3600.0
TRAJECTORY_FILE = "CameraTrajectory.txt"
REPEAT_ENV = "STILLPOINT_REPEAT"  # tells the estimator which repeat it is (0-based)
LOG_TAIL_CHARS = 2000


@dataclass
class Sequence:
    name: str
    dataset: Path
    config: Path
    groundtruth: Path | None
    overrides: list[str] = field(default_factory=list)
    reference_correction: str | None = None  # overrides the matrix's eval option (e.g. bonn)


@dataclass
class Configuration:
    name: str
    overrides: list[str] = field(default_factory=list)
    mode: str = "sequential"  # sequential (deterministic), threaded, or realtime (threaded, paced by stamps)
    arguments: list[str] = field(default_factory=list)  # extra estimator arguments, e.g. [--threads, "1"]
    stride: int = 1  # every Nth frame of each sequence (--stride): faster motion from the same frames


@dataclass
class Matrix:
    name: str
    sequences: list[Sequence]
    configurations: list[Configuration]
    repeats: int = DEFAULT_REPEATS
    estimator: list[str] | None = None  # None: the built stillpoint-slam
    timeout_s: float = DEFAULT_TIMEOUT_S
    eval_options: EvalOptions = field(default_factory=EvalOptions)
    source: Path | None = None
    # Each run once per start frame (`start_frames: [0, 10, 20]`): deterministic sequential runs
    # repeat exactly, so the spread of a figure comes from different starts (or sequences).
    start_frames: list[int] = field(default_factory=lambda: [0])


@dataclass
class RunSpec:
    sequence: Sequence
    configuration: Configuration
    repeat: int
    folder: Path
    start_frame: int = 0

    @property
    def key(self) -> str:
        start = f"/s{self.start_frame}" if self.start_frame else ""
        return f"{self.sequence.name}/{self.configuration.name}{start}/{self.repeat}"


# ---- matrix file --------------------------------------------------------------------------------

MATRIX_KEYS = {
    "name",
    "repeats",
    "start_frames",
    "strides",
    "estimator",
    "timeout_s",
    "eval",
    "sequences",
    "configurations",
}
SEQUENCE_KEYS = {"name", "dataset", "config", "groundtruth", "set", "reference_correction"}
CONFIGURATION_KEYS = {"name", "set", "mode", "args", "stride"}
EVAL_KEYS = {"max_diff", "align", "n_to_align", "delta_frames", "delta_seconds", "reference_correction"}
MODES = {"sequential": ["--sequential"], "threaded": [], "realtime": ["--realtime"]}


def _overrides(value: Any, where: str, problems: list[str]) -> list[str]:
    """`set:` as a mapping {key: value} -> ["key=value"]; YAML values keep their YAML spelling."""
    if value is None:
        return []
    if not isinstance(value, dict):
        problems.append(f"{where}.set: expected a mapping of config keys to values")
        return []
    return [f"{key}={_yaml_text(item)}" for key, item in value.items()]


def _yaml_text(item: Any) -> str:
    """A value in flow-style YAML on one line (`true`, `0.5`, `[person, chair]`)."""
    text = yaml.safe_dump(item, default_flow_style=True, width=1_000_000).strip()
    return text[: -len("...")].strip() if text.endswith("...") else text


def _unknown(mapping: dict, allowed: set[str], where: str, problems: list[str]) -> None:
    for key in mapping:
        if key not in allowed:
            problems.append(f"{where}: unknown key '{key}' (valid: {', '.join(sorted(allowed))})")


def _path(base: Path, value: Any, where: str, problems: list[str], must_exist: bool = True) -> Path | None:
    if not isinstance(value, str) or not value:
        problems.append(f"{where}: expected a path")
        return None
    path = (base / value).resolve() if not Path(value).is_absolute() else Path(value)
    if must_exist and not path.exists():
        problems.append(f"{where}: {path} does not exist")
    return path


def _stride(value: Any, where: str, problems: list[str]) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        problems.append(f"{where}: expected a whole number >= 1, got {value!r}")
        return 1
    return value


def with_strides(
    configurations: list[Configuration], strides: list[int], problems: list[str]
) -> list[Configuration]:
    """`strides: [1, 2, 3]`: every configuration once per stride, named `<name>-stride<N>` (a stride
    is an experiment of its own, a cell of the report, not a source of spread)."""
    for configuration in configurations:
        if configuration.stride != 1:
            problems.append(
                f"configuration '{configuration.name}' has a stride of its own and the matrix has strides"
            )
    return [
        dataclasses.replace(configuration, name=f"{configuration.name}-stride{stride}", stride=stride)
        for configuration in configurations
        for stride in strides
    ]


def load_matrix(path: Path) -> Matrix:
    """Reads and checks a matrix file; every problem is reported in one StillpointError."""
    path = Path(path)
    data = load_yaml(path, "matrix file")
    if not isinstance(data, dict):
        raise StillpointError(f"{path}: expected a mapping with sequences and configurations")
    base = path.parent.resolve()
    problems: list[str] = []
    _unknown(data, MATRIX_KEYS, "matrix", problems)
    sequences = []
    for index, entry in enumerate(data.get("sequences") or []):
        where = f"sequences[{index}]"
        if not isinstance(entry, dict) or "name" not in entry:
            problems.append(f"{where}: expected a mapping with name, dataset, config")
            continue
        _unknown(entry, SEQUENCE_KEYS, where, problems)
        if not isinstance(entry["name"], str):
            problems.append(f"{where}.name: {entry['name']!r} is not text; quote it")
        dataset = _path(base, entry.get("dataset"), f"{where}.dataset", problems)
        config = _path(base, entry.get("config"), f"{where}.config", problems)
        gt = (
            _path(base, entry["groundtruth"], f"{where}.groundtruth", problems)
            if "groundtruth" in entry
            else None
        )
        correction = entry.get("reference_correction")
        if correction is not None and correction not in CORRECTIONS:
            problems.append(
                f"{where}.reference_correction: expected one of {', '.join(CORRECTIONS)}, got '{correction}'"
            )
        sequences.append(
            Sequence(
                str(entry["name"]),
                dataset,
                config,
                gt,
                _overrides(entry.get("set"), where, problems),
                correction,
            )
        )
    configurations = []
    for index, entry in enumerate(data.get("configurations") or [{"name": "default"}]):
        where = f"configurations[{index}]"
        if not isinstance(entry, dict) or "name" not in entry:
            problems.append(f"{where}: expected a mapping with a name")
            continue
        _unknown(entry, CONFIGURATION_KEYS, where, problems)
        if not isinstance(entry["name"], str):
            problems.append(
                f"{where}.name: {entry['name']!r} is not text; quote it "
                "(YAML reads off/on/yes/no as true/false)"
            )
        mode = str(entry.get("mode", "sequential"))
        if mode not in MODES:
            problems.append(f"{where}.mode: expected one of {', '.join(MODES)}, got '{mode}'")
        arguments = entry.get("args") or []
        if not isinstance(arguments, list) or not all(isinstance(a, (str, int, float)) for a in arguments):
            problems.append(f"{where}.args: expected a list of command-line arguments")
            arguments = []
        configurations.append(
            Configuration(
                str(entry["name"]),
                _overrides(entry.get("set"), where, problems),
                mode,
                [str(a) for a in arguments],
                _stride(entry.get("stride", 1), f"{where}.stride", problems),
            )
        )
    if "strides" in data:
        strides = data["strides"]
        if not isinstance(strides, list) or not strides or len(set(map(str, strides))) != len(strides):
            problems.append(f"strides: expected a list of different whole numbers >= 1, got {strides!r}")
        else:
            configurations = with_strides(
                configurations, [_stride(s, "strides", problems) for s in strides], problems
            )
    if not sequences and not any(p.startswith("sequences") for p in problems):
        problems.append("sequences: at least one sequence is needed")
    for kind, items in (("sequence", sequences), ("configuration", configurations)):
        names = [item.name for item in items]
        for name in sorted({n for n in names if names.count(n) > 1}):
            problems.append(f"{kind} name '{name}' is used twice")
    repeats = data.get("repeats", DEFAULT_REPEATS)
    if not isinstance(repeats, int) or repeats < 1:
        problems.append(f"repeats: expected a whole number >= 1, got {repeats!r}")
    start_frames = data.get("start_frames", [0])
    if (
        not isinstance(start_frames, list)
        or not start_frames
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in start_frames)
        or len(set(start_frames)) != len(start_frames)
    ):
        problems.append(f"start_frames: expected different whole numbers >= 0, got {start_frames!r}")
        start_frames = [0]
    estimator = data.get("estimator")
    if estimator is not None:
        if isinstance(estimator, str):
            estimator = [estimator]
        if not isinstance(estimator, list) or not all(isinstance(part, str) for part in estimator):
            problems.append("estimator: expected a command (a string or a list of strings)")
        else:
            first = Path(estimator[0])
            if not first.is_absolute() and (base / first).exists():
                estimator = [str((base / first).resolve()), *estimator[1:]]
    eval_data = data.get("eval") or {}
    _unknown(eval_data, EVAL_KEYS, "eval", problems)
    options = EvalOptions(**{k: v for k, v in eval_data.items() if k in EVAL_KEYS})
    if options.align not in ALIGNMENTS:
        problems.append(f"eval.align: expected one of {', '.join(ALIGNMENTS)}, got '{options.align}'")
    if problems:
        raise StillpointError(f"{path}: {len(problems)} problem(s):\n  " + "\n  ".join(problems))
    return Matrix(
        str(data.get("name") or path.stem),
        sequences,
        configurations,
        repeats,
        estimator,
        float(data.get("timeout_s", DEFAULT_TIMEOUT_S)),
        options,
        path,
        start_frames,
    )


# ---- running ------------------------------------------------------------------------------------


def matrix_folder(matrix: Matrix) -> Path | None:
    """Where the estimator runs: the matrix file's folder, so that relative paths in `set:` (given
    to the estimator as --set, i.e. relative to its working directory) are relative to the file."""
    return matrix.source.parent.resolve() if matrix.source else None


def plan(matrix: Matrix, out: Path) -> list[RunSpec]:
    out = Path(out).resolve()  # the estimator runs in the matrix's folder

    def folder(sequence: Sequence, configuration: Configuration, start: int, repeat: int) -> Path:
        name = f"s{start:04d}-{repeat:02d}" if matrix.start_frames != [0] else f"{repeat:02d}"
        return out / "runs" / sequence.name / configuration.name / name

    return [
        RunSpec(sequence, configuration, repeat, folder(sequence, configuration, start, repeat), start)
        for sequence in matrix.sequences
        for configuration in matrix.configurations
        for start in matrix.start_frames
        for repeat in range(matrix.repeats)
    ]


def read_status(folder: Path) -> dict[str, Any] | None:
    status = folder / "status.json"
    if not status.is_file():
        return None
    try:
        return json.loads(status.read_text())
    except json.JSONDecodeError:
        return None


def current_commit() -> str:
    """The repository's commit (`git describe --always --dirty`), "unknown" outside a checkout."""
    from stillpoint.paths import repo_root

    try:
        result = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            check=False,
            cwd=repo_root(),
        )
    except OSError:
        return "unknown"
    return result.stdout.strip() if result.returncode == 0 and result.stdout.strip() else "unknown"


def is_finished(spec: RunSpec, commit: str) -> bool:
    """Finished at this commit: a run made by other code is done again."""
    status = read_status(spec.folder)
    return bool(
        status
        and status.get("state") == "ok"
        and status.get("commit") == commit
        and (spec.folder / "metrics.json").is_file()
    )


def record_failure(spec: RunSpec, commit: str, reason: str) -> dict[str, Any]:
    """A run that never got a status of its own (its worker died): say so in status.json."""
    spec.folder.mkdir(parents=True, exist_ok=True)
    status = {"run": spec.key, "commit": commit, "state": "failed", "reason": reason}
    write_text_atomically(spec.folder / "status.json", json.dumps(status, indent=2) + "\n")
    return status


def exit_reason(returncode: int) -> str:
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        return f"estimator crashed ({name})"
    return f"estimator exited with {returncode}"


def estimator_command(matrix: Matrix, spec: RunSpec, binary: Path) -> list[str]:
    command = list(matrix.estimator) if matrix.estimator else [str(binary)]
    command += [
        "--config",
        str(spec.sequence.config),
        "--dataset",
        str(spec.sequence.dataset),
        "--out",
        str(spec.folder),
        *MODES.get(spec.configuration.mode, ["--sequential"]),
        *spec.configuration.arguments,
        *(["--start-frame", str(spec.start_frame)] if spec.start_frame else []),
        *(["--stride", str(spec.configuration.stride)] if spec.configuration.stride != 1 else []),
    ]
    for override in [*spec.sequence.overrides, *spec.configuration.overrides]:
        command += ["--set", override]
    return command


def _tail(text: str) -> str:
    return text[-LOG_TAIL_CHARS:]


def execute(
    matrix: Matrix,
    spec: RunSpec,
    binary: Path,
    evaluate_run: Callable[[RunSpec, EvalOptions], dict[str, Any]],
    commit: str = "",
) -> dict[str, Any]:
    """Runs one estimator call and its evaluation; returns the status written to status.json."""
    spec.folder.mkdir(parents=True, exist_ok=True)
    for stale in ("status.json", "metrics.json", TRAJECTORY_FILE):
        (spec.folder / stale).unlink(missing_ok=True)
    command = estimator_command(matrix, spec, binary)
    started = time.monotonic()
    environment = {**os.environ, REPEAT_ENV: str(spec.repeat)}
    status: dict[str, Any] = {"run": spec.key, "commit": commit, "command": command}
    try:
        result = subprocess.run(
            command,
            capture_output=True,
            text=True,
            timeout=matrix.timeout_s,
            env=environment,
            check=False,
            cwd=matrix_folder(matrix),
        )
        (spec.folder / "stdout.log").write_text(result.stdout)
        (spec.folder / "stderr.log").write_text(result.stderr)
        status["returncode"] = result.returncode
        if result.returncode != 0:
            status.update(state="failed", reason=exit_reason(result.returncode), stderr=_tail(result.stderr))
        elif not (spec.folder / TRAJECTORY_FILE).is_file():
            status.update(state="failed", reason=f"estimator wrote no {TRAJECTORY_FILE}")
        else:
            try:
                record = evaluate_run(spec, matrix.eval_options)
                write_text_atomically(spec.folder / "metrics.json", json.dumps(record, indent=2) + "\n")
                status["state"] = "ok"
            except StillpointError as error:
                status.update(state="failed", reason=f"evaluation failed (lost track?): {error}")
    except subprocess.TimeoutExpired:
        status.update(state="failed", reason=f"timed out after {matrix.timeout_s:g} s")
    except OSError as error:
        status.update(state="failed", reason=f"cannot start the estimator: {error}")
    status["seconds"] = time.monotonic() - started
    write_text_atomically(spec.folder / "status.json", json.dumps(status, indent=2) + "\n")
    return status


def run_matrix(
    matrix: Matrix,
    out: Path,
    binary: Path,
    jobs: int,
    evaluate_run: Callable[[RunSpec, EvalOptions], dict[str, Any]],
    progress: Callable[[int], Any] | None = None,
    commit: str = "",
    cluster: Any = None,  # runner.cluster.ClusterOptions: run on Dask instead of local processes
) -> list[RunSpec]:
    """Runs every run not finished at `commit`, up to `jobs` at a time (or on the cluster);
    returns the full plan."""
    specs = plan(matrix, out)
    todo = [spec for spec in specs if not is_finished(spec, commit)]
    if progress:
        progress(len(specs) - len(todo))
    if cluster is not None:
        from stillpoint.runner.cluster import run_on_cluster

        if not todo:  # nothing left to run: no cluster to start or reach
            return specs

        run_on_cluster(cluster, matrix, todo, binary, evaluate_run, commit, progress)
        return specs
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = [pool.submit(execute, matrix, spec, binary, evaluate_run, commit) for spec in todo]
        for future in as_completed(futures):
            future.result()
            if progress:
                progress(1)
    return specs


# ---- summary ------------------------------------------------------------------------------------


@dataclass
class Cell:
    sequence: str
    configuration: str
    ok: int
    failed: list[dict[str, Any]]
    metrics: dict[str, dict[str, dict[str, float]]]  # metric -> stat -> {median, min, max}
    coverage: dict[str, float] | None
    median_run: Path | None  # the run whose APE rmse is the median (for figures)
    # run.json per-frame times [ms], pooled over the frames of the finished runs: stage -> percentile
    timing: dict[str, dict[str, float]] = field(default_factory=dict)


TIMING_PERCENTILES = {"median": 50, "p90": 90, "p99": 99}


def pooled_timing(folders: list[Path]) -> dict[str, dict[str, float]]:
    """Median, p90 and p99 of each run.json frames[].times_ms stage over all frames of the runs
    (runs without a readable run.json or without per-frame times add nothing)."""
    from stillpoint.core.compare import stage_times

    pooled: dict[str, list[np.ndarray]] = {}
    for folder in folders:
        try:
            times = stage_times(json.loads((folder / "run.json").read_text()))
        except (OSError, json.JSONDecodeError, StillpointError):
            continue
        for stage, values in times.items():
            pooled.setdefault(stage, []).append(values)
    return {
        stage: {
            name: float(np.percentile(np.concatenate(parts), q)) for name, q in TIMING_PERCENTILES.items()
        }
        for stage, parts in pooled.items()
    }


def _spread(values: list[float]) -> dict[str, float]:
    return {"median": float(np.median(values)), "min": float(np.min(values)), "max": float(np.max(values))}


def summarise(matrix: Matrix, specs: list[RunSpec]) -> list[Cell]:
    cells = []
    for sequence in matrix.sequences:
        for configuration in matrix.configurations:
            runs = [s for s in specs if s.sequence is sequence and s.configuration is configuration]
            records, failed = [], []
            for spec in runs:
                status = read_status(spec.folder) or {"state": "failed", "reason": "never finished"}
                if status.get("state") == "ok" and (spec.folder / "metrics.json").is_file():
                    records.append((spec, json.loads((spec.folder / "metrics.json").read_text())))
                else:
                    failed.append({"repeat": spec.repeat, "reason": status.get("reason", "unknown")})
            metrics: dict[str, dict[str, dict[str, float]]] = {}
            for name in records[0][1]["metrics"] if records else []:
                metrics[name] = {
                    stat: _spread(
                        [r["metrics"][name]["stats"][stat] for _, r in records if name in r["metrics"]]
                    )
                    for stat in STATISTICS
                }
            fractions = [r["coverage"]["fraction"] for _, r in records if r.get("coverage")]
            median_run = None
            if records:
                ordered = sorted(records, key=lambda item: item[1]["metrics"]["ape_trans"]["stats"]["rmse"])
                median_run = ordered[(len(ordered) - 1) // 2][0].folder
            cells.append(
                Cell(
                    sequence.name,
                    configuration.name,
                    len(records),
                    failed,
                    metrics,
                    _spread(fractions) if fractions else None,
                    median_run,
                    pooled_timing([spec.folder for spec, _ in records]),
                )
            )
    return cells
