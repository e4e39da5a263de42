"""Benchmark runs on a Dask `distributed` cluster (`stillpoint bench --scheduler ADDRESS|local`).

Each run is the same `execute` call as a local run, submitted as one task: the worker starts the
estimator, evaluates its trajectory and writes status.json and metrics.json into the run's folder.
The workers and this machine must therefore see the same files (a shared filesystem); where it is
mounted at another path on the workers, `--data-root LOCAL=REMOTE` rewrites every path given to
them (datasets, configs, ground truth, run folders, the estimator). The report is made here from
the run folders, exactly as after a local run.

Faults: a worker that dies while running a job has the job rescheduled by the scheduler on another
worker, once (`distributed.scheduler.allowed-failures` = ALLOWED_WORKER_DEATHS; that setting is the
scheduler's, so a cluster started elsewhere needs it in its own config); a job whose worker dies
again is recorded as failed with that reason, never as a score. An estimator that crashes is
reported by `execute` with its signal and stderr tail, as locally.
"""

from __future__ import annotations

import dataclasses
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stillpoint.errors import StillpointError
from stillpoint.runner.bench import Matrix, RunSpec, execute, record_failure

LOCAL = "local"
ALLOWED_WORKER_DEATHS = 1  # a job survives one dead worker: it is retried once elsewhere
CONNECT_TIMEOUT_S = 30


@dataclass
class ClusterOptions:
    scheduler: str  # "local" (a LocalCluster on this machine) or a scheduler address (tcp://host:8786)
    workers: int = 2  # LocalCluster only: worker processes, one thread each
    data_root: list[tuple[str, str]] = field(default_factory=list)  # (prefix here, prefix on the workers)
    connect_timeout_s: float = CONNECT_TIMEOUT_S


def parse_data_root(values: list[str] | None) -> list[tuple[str, str]]:
    mapping = []
    for value in values or []:
        local, sep, remote = value.partition("=")
        if not sep or not local or not remote:
            raise StillpointError(f"--data-root {value}: expected LOCAL=REMOTE (two path prefixes)")
        mapping.append((str(Path(local).resolve()), remote))
    return mapping


def remap(path: Path | str | None, mapping: list[tuple[str, str]]):
    """`path` as the workers see it: the first matching LOCAL prefix replaced by REMOTE."""
    if path is None or not mapping:
        return path
    text = str(path)
    for local, remote in mapping:
        if text == local or text.startswith(local.rstrip("/") + "/"):
            mapped = remote.rstrip("/") + text[len(local.rstrip("/")) :]
            return Path(mapped) if isinstance(path, Path) else mapped
    return path


def _remote_spec(spec: RunSpec, mapping: list[tuple[str, str]]) -> RunSpec:
    sequence = dataclasses.replace(
        spec.sequence,
        dataset=remap(spec.sequence.dataset, mapping),
        config=remap(spec.sequence.config, mapping),
        groundtruth=remap(spec.sequence.groundtruth, mapping),
    )
    return dataclasses.replace(spec, sequence=sequence, folder=remap(spec.folder, mapping))


def _remote_matrix(matrix: Matrix, mapping: list[tuple[str, str]]) -> Matrix:
    estimator = [remap(part, mapping) for part in matrix.estimator] if matrix.estimator else None
    return dataclasses.replace(matrix, estimator=estimator, source=remap(matrix.source, mapping))


def _client(options: ClusterOptions):
    from distributed import Client, LocalCluster

    if options.scheduler == LOCAL:
        if options.workers < 1:
            raise StillpointError(f"--jobs must be >= 1 for the local cluster, got {options.workers}")
        cluster = LocalCluster(
            n_workers=options.workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        return Client(cluster), cluster
    try:
        return Client(options.scheduler, timeout=options.connect_timeout_s), None
    except (OSError, TimeoutError, ValueError) as error:
        raise StillpointError(f"--scheduler {options.scheduler}: cannot connect ({error})") from None


def run_on_cluster(
    options: ClusterOptions,
    matrix: Matrix,
    todo: list[RunSpec],
    binary: Path,
    evaluate_run: Callable,
    commit: str,
    progress: Callable[[int], Any] | None = None,
) -> None:
    import dask
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    mapping = options.data_root
    remote_matrix, remote_binary = _remote_matrix(matrix, mapping), remap(binary, mapping)
    batch = uuid.uuid4().hex[:8]
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_WORKER_DEATHS}):
        client, cluster = _client(options)
        try:
            futures = {
                client.submit(
                    execute,
                    remote_matrix,
                    _remote_spec(spec, mapping),
                    remote_binary,
                    evaluate_run,
                    commit,
                    key=f"stillpoint-run-{batch}-{index}",
                    pure=False,
                ): spec
                for index, spec in enumerate(todo)
            }
            for future in as_completed(futures):
                spec = futures[future]
                try:
                    future.result()
                except KilledWorker:
                    record_failure(spec, commit, "its worker died twice while running it (retried once)")
                except Exception as error:  # anything the worker raised, as that run's failure
                    record_failure(spec, commit, f"the worker failed: {type(error).__name__}: {error}")
                if progress:
                    progress(1)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
