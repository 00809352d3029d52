"""Campaigns on Dask: chunks of runs evaluated with the batch core on the workers of a
``distributed.LocalCluster`` (this machine) or of an existing ``dask scheduler``, results
streamed back per finished chunk into a Parquet dataset.

The sweeps run on the same engine (``map_in_order``), so there is one path from a question to
its numbers. Every address is loopback unless the user names a scheduler.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
from pathlib import Path
import sys
import time
from typing import Any, Callable, Iterator, Sequence
import uuid

import numpy as np

from quad_ftc_ros.campaign.spec import Campaign, Run
from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.params import ModelConfig

CONNECT_TIMEOUT = 10.0        # [s] to reach a scheduler given by address
MAX_CHUNK = 512               # runs per task at most: one batch of the batch core
MIN_CHUNK = 16                # below this, scheduling costs more than the batch saves
RESULTS = 'results.parquet'   # the dataset folder under --out
IDENTITY = 'campaign.json'    # which campaign wrote the folder
# The columns of every row, after run_id and the varied keys (the metrics of `quad-ftc
# compare`, J of the delay search and the fault sweep's criterion).
METRICS = ('settling_x', 'settling_y', 'overshoot_x', 'overshoot_y', 'final_error_x',
           'final_error_y', 'altitude_dip', 'max_tilt_deg', 'attitude_peak_deg',
           'recovery_time', 'J')
ROW_SIGNALS = ('state', 'effort', 'thrust_cmd')


def campaign_row(result: Result) -> dict[str, Any]:
    """The metrics of one run (METRICS, then ``tracks``)."""
    from quad_ftc_ros.analysis.comparison import attitude_peak, recovery_time
    from quad_ftc_ros.analysis.metrics import result_metrics
    from quad_ftc_ros.analysis.sweeps import result_cost, result_tracks

    with np.errstate(all='ignore'):
        metrics = result_metrics(result)
        x, y, z = (metrics.axes[a] for a in ('x', 'y', 'z'))
        row = {'settling_x': x.settling_time, 'settling_y': y.settling_time,
               'overshoot_x': x.overshoot, 'overshoot_y': y.overshoot,
               'final_error_x': x.final_error, 'final_error_y': y.final_error,
               'altitude_dip': z.max_deviation, 'max_tilt_deg': metrics.max_tilt_deg,
               'attitude_peak_deg': attitude_peak(result),
               'recovery_time': recovery_time(result), 'J': result_cost(result)}
        row = {key: float(value) for key, value in row.items()}
        row['tracks'] = bool(result_tracks(result))
    return row


def evaluate_chunk(task: tuple[list[tuple[str, Any]], ModelConfig]) -> list[dict[str, Any]]:
    """A worker's task: (run id, scenario) pairs -> their rows, stepped together."""
    from quad_ftc_ros.analysis.sweeps import measure_runs

    runs, config = task
    rows = measure_runs(campaign_row, [scenario for _, scenario in runs], config,
                        signals=ROW_SIGNALS)
    return [{'run_id': run_id, **row} for (run_id, _), row in zip(runs, rows)]


def prepare_worker() -> None:
    """Import what a task needs, once per worker before the first task (a fresh worker
    otherwise spends its first task's first second importing)."""
    import importlib

    for module in ('quad_ftc_ros.analysis.comparison', 'quad_ftc_ros.analysis.sweeps'):
        importlib.import_module(module)


def chunk_size(runs: int, workers: int) -> int:
    """Runs per task: two tasks per worker, within [MIN_CHUNK, MAX_CHUNK]."""
    return int(min(MAX_CHUNK, max(MIN_CHUNK, math.ceil(runs / (2 * max(workers, 1))))))


class Progress:
    """Runs done, runs per second and ETA on one line of stderr; when stderr is not a
    terminal, a line every 10 % if ``lines``, else nothing."""

    def __init__(self, total: int, label: str, *, lines: bool = True) -> None:
        self.total, self.label, self.done = total, label, 0
        self.started = time.monotonic()
        self.terminal = sys.stderr.isatty()
        self.lines = lines
        self.reported = 0

    def advance(self, count: int) -> None:
        self.done += count
        elapsed = max(time.monotonic() - self.started, 1e-9)
        rate = self.done / elapsed
        eta = (self.total - self.done) / rate if rate > 0 else math.inf
        line = (f'{self.label}: {self.done}/{self.total} runs, {rate:.1f} runs/s, '
                f'ETA {eta:.0f} s')
        if self.terminal:
            sys.stderr.write(f'\r{line}' + ('\n' if self.done >= self.total else ''))
            sys.stderr.flush()
        elif self.lines and (self.done * 10 // max(self.total, 1) > self.reported
                             or self.done >= self.total):
            self.reported = self.done * 10 // max(self.total, 1)
            print(line, file=sys.stderr, flush=True)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client: of an existing scheduler at ``scheduler``, else of a LocalCluster on
    127.0.0.1 with ``workers`` single-threaded worker processes (default: one per core)."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise QuadFtcError(f'--scheduler {scheduler}: cannot reach a Dask scheduler within '
                               f'{CONNECT_TIMEOUT:g} s ({type(exc).__name__})') from None
        with client:
            yield client
        return
    # Its HTTP endpoints on a free loopback port: parallel campaigns do not contend for 8787.
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, host='127.0.0.1', dashboard_address='127.0.0.1:0',
                           silence_logs=logging.ERROR)
    with cluster, Client(cluster, set_as_default=False) as client:
        yield client


_LOCAL: dict[int, Any] = {}        # workers -> (cluster context, client) of this process


def _local_client(workers: int):
    """This process's LocalCluster of ``workers`` workers, started once (sweeps call the
    engine many times; a cluster takes a second or two to start)."""
    if workers not in _LOCAL:
        import atexit

        context = dask_client(workers=workers)
        client = context.__enter__()
        client.run(prepare_worker)
        _LOCAL[workers] = (context, client)
        atexit.register(close_local_clusters)
    return _LOCAL[workers][1]


def close_local_clusters() -> None:
    """Stop this process's LocalClusters (they otherwise live until the process exits)."""
    while _LOCAL:
        _, (context, _client) = _LOCAL.popitem()
        context.__exit__(None, None, None)


def map_in_order(function: Callable[[Any], Any], tasks: Sequence[Any], *, workers: int,
                 label: str, sizes: Sequence[int]) -> list:
    """``function(task)`` of every task, in order: on this machine's Dask workers, or here
    when ``workers`` is 1; ``sizes`` (runs per task) drive the progress line."""
    progress = Progress(sum(sizes), label, lines=False)
    if workers <= 1 or len(tasks) <= 1:
        results = []
        for task, size in zip(tasks, sizes):
            results.append(function(task))
            progress.advance(size)
        return results
    results: list = [None] * len(tasks)
    for i, result in _as_finished(_local_client(workers), function, tasks):
        results[i] = result
        progress.advance(sizes[i])
    return results


def _as_finished(client, function: Callable[[Any], Any],
                 tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
    """(index of the task, ``function(task)``) for every task, as each finishes on the
    client's workers."""
    from distributed import as_completed

    futures = client.map(function, tasks, pure=False)
    index = {future.key: i for i, future in enumerate(futures)}
    for future in as_completed(futures, loop=client.loop):
        yield index[future.key], future.result()


def results_dir(out: Path) -> Path:
    """The Parquet dataset folder of a campaign's output folder."""
    return Path(out) / RESULTS


def done_run_ids(out: Path) -> set[str]:
    """The run ids already in the dataset (none when there is none)."""
    import pyarrow.parquet as pq

    folder = results_dir(out)
    if not folder.is_dir() or not any(folder.glob('*.parquet')):
        return set()
    return set(pq.read_table(folder, columns=['run_id']).column('run_id').to_pylist())


def _schema(campaign: Campaign, runs: Sequence[Run]):
    """One schema for every part: run_id, each varied key by the type of all its values,
    the metrics, tracks."""
    import pyarrow as pa

    def kind(values):
        if all(isinstance(v, bool) for v in values):
            return pa.bool_()
        if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            return pa.int64()
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            return pa.float64()
        return pa.string()

    fields = [pa.field('run_id', pa.string())]
    for path in campaign.varied:
        fields.append(pa.field(path, kind([run.values[path] for run in runs])))
    fields += [pa.field(name, pa.float64()) for name in METRICS]
    fields.append(pa.field('tracks', pa.bool_()))
    return pa.schema(fields)


def _write_part(folder: Path, schema, chunk: list[Run], rows: list[dict]) -> Path:
    """One finished chunk as one part file, written whole or not at all (temp, then
    rename: readers skip names starting with a dot)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    by_id = {run.run_id: run for run in chunk}
    records = []
    for row in rows:
        values = by_id[row['run_id']].values
        records.append({**row, **{path: _column_value(values[path], schema.field(path).type)
                                  for path in values}})
    table = pa.Table.from_pylist(records, schema=schema)
    name = f'part-{chunk[0].run_id}-{uuid.uuid4().hex[:8]}.parquet'
    temporary = folder / f'.{name}.tmp'
    pq.write_table(table, temporary)
    os.replace(temporary, folder / name)
    return folder / name


def _column_value(value: Any, arrow_type) -> Any:
    import pyarrow as pa

    if arrow_type == pa.string():
        return value if isinstance(value, str) else json.dumps(value)
    if arrow_type == pa.float64():
        return float(value)
    return value


def campaign_source(out: Path) -> str:
    """The campaign file that wrote a results folder (its campaign.json)."""
    identity = Path(out) / IDENTITY
    try:
        return json.loads(identity.read_text())['source']
    except (OSError, ValueError, KeyError):
        raise QuadFtcError(f'{out}: {identity} does not name the campaign file') from None


def claim_output(campaign: Campaign, out: Path, *, resume: bool) -> None:
    """Refuse an output folder of another campaign, or one with results without --resume;
    else mark it as this campaign's."""
    out = Path(out)
    identity = out / IDENTITY
    fingerprint = campaign.fingerprint()
    if identity.is_file():
        try:
            owner = json.loads(identity.read_text())
        except (OSError, ValueError):
            raise QuadFtcError(f'--out {out}: {identity} is not readable; choose another '
                               'folder') from None
        if owner.get('fingerprint') != fingerprint:
            raise QuadFtcError(f'--out {out}: holds the results of campaign '
                               f'{owner.get("name")!r} from {owner.get("source")} (other runs); '
                               'choose another folder')
        if not resume and done_run_ids(out):
            raise QuadFtcError(f'--out {out}: already holds results of this campaign; '
                               'pass --resume to compute only the missing runs')
    elif results_dir(out).exists():
        raise QuadFtcError(f'--out {out}: holds a {RESULTS} of unknown origin; choose '
                           'another folder')
    try:
        results_dir(out).mkdir(parents=True, exist_ok=True)
        identity.write_text(json.dumps({'name': campaign.name, 'source': campaign.source,
                                        'fingerprint': fingerprint, 'runs': campaign.size},
                                       indent=1))
    except OSError as exc:
        raise QuadFtcError(f'--out {out}: cannot write there ({exc.strerror})') from None


def run_campaign(campaign: Campaign, out: Path, config: ModelConfig, *,
                 scheduler: str | None = None, workers: int | None = None,
                 resume: bool = False, chunk: int | None = None) -> dict[str, Any]:
    """Run the missing runs of the campaign into ``out``; returns what was done."""
    claim_output(campaign, out, resume=resume)
    runs = campaign.runs()
    done = done_run_ids(out)
    todo = [run for run in runs if run.run_id not in done]
    scenarios = {run.run_id: campaign.scenario(run) for run in todo}   # every run validated
    summary = {'runs': len(runs), 'skipped': len(runs) - len(todo), 'computed': 0,
               'workers': 0, 'wall': 0.0, 'simulated': 0.0}
    if not todo:
        return summary
    schema = _schema(campaign, runs)
    folder = results_dir(out)
    with (dask_client(scheduler) if scheduler is not None else
          contextlib.nullcontext(_local_client(workers or os.cpu_count() or 1))) as client:
        count = len(client.scheduler_info()['workers']) or 1
        size = chunk or chunk_size(len(todo), count)
        chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
        tasks = [([(run.run_id, scenarios[run.run_id]) for run in chunk], config)
                 for chunk in chunks]
        progress = Progress(len(todo), f'campaign {campaign.name}')
        client.run(prepare_worker)
        started = time.monotonic()         # the workers are ready: from the first task on
        for i, rows in _as_finished(client, evaluate_chunk, tasks):
            _write_part(folder, schema, chunks[i], rows)
            progress.advance(len(chunks[i]))
    wall = time.monotonic() - started
    summary.update(computed=len(todo), workers=count, wall=wall,
                   simulated=sum(scenarios[run.run_id].duration for run in todo))
    return summary


def read_results(out: Path):
    """The dataset as one pyarrow table."""
    import pyarrow.parquet as pq

    return pq.read_table(results_dir(out))


def summary_table(campaign: Campaign, table) -> list[list[str]]:
    """Per value of each grid key: runs, tracking fraction, median J."""
    columns = table.to_pydict()
    tracks = np.array(columns['tracks'], dtype=bool)
    cost = np.array(columns['J'], dtype=float)
    rows = [['all', '', str(len(tracks)), f'{tracks.mean():.0%}',
             f'{np.median(cost):.2f}']]
    for path in campaign.grid:
        values = columns[path]
        for value in dict.fromkeys(values):
            mask = np.array([v == value for v in values])
            rows.append([path, str(value), str(int(mask.sum())), f'{tracks[mask].mean():.0%}',
                         f'{np.median(cost[mask]):.2f}'])
    return rows
