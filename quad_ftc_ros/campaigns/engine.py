"""Running a campaign: its missing runs in chunks on the executor's Dask workers (a
``distributed.LocalCluster`` on this machine, or an existing ``dask scheduler``), one row of
figures per run, each finished chunk written at once as one part of a Parquet dataset. Every
address is loopback unless the user names a scheduler.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path
import time
from typing import Any, Sequence
import uuid

import numpy as np

from quad_ftc_ros.campaigns.spec import Campaign, Run
from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.criteria import run_status, tracks, TRACKS_SIGNALS, transient_cost
from quad_ftc_ros.evaluation.executor import (
    as_finished,
    chunk_size,
    dask_client,
    evaluate_in_process,
    local_client,
    prepare_worker,
    Progress,
)
from quad_ftc_ros.evaluation.fdi import FDI_SIGNALS, result_fdi_metrics, result_threshold_sweep
from quad_ftc_ros.evaluation.metrics import (
    attitude_peak,
    hold_time,
    recovery_time,
    result_metrics,
)
from quad_ftc_ros.evaluation.state_estimation import result_state_estimation_metrics

RESULTS = 'results.parquet'   # the dataset folder under --out
ROW_SIGNALS = TRACKS_SIGNALS + FDI_SIGNALS     # what campaign_row reads of a result
IDENTITY = 'campaign.json'    # which campaign wrote the folder
# The columns of every row, after run_id and the varied keys (the metrics of `quad-ftc
# compare`, J of the delay search and the fault sweep's criterion), then the fault
# estimator's (evaluation.fdi; nan in a run without one; isolated, isolated_all,
# false_alarm and misclassified 0 or 1, late_release, kind_time and false_alarm_time in s,
# parts and parts_ok counts; alarm_level and detection_at, a list over
# evaluation.fdi.THRESHOLDS, its threshold sweep); then tracks, status, error and
# recoverable (core.recoverability: yes, without_yaw or no). The state estimator's errors
# (evaluation.state_estimation; nan in a run on the true state) come after the fault
# estimator's: RMS from its settling on, the largest axis, in m, m/s, rad and rad/s, and
# stale_time, the seconds the controller flew its fallback.
ESTIMATION_METRICS = ('detection_time', 'convergence_time', 'isolated', 'false_alarm',
                      'k_error', 'nees', 'late_release', 'misclassified', 'kind_time',
                      'isolated_all', 'false_alarm_time', 'parts',
                      'parts_ok')                  # evaluation.fdi.FdiMetrics
FDI_METRICS = (*ESTIMATION_METRICS, 'alarm_level')
STATE_METRICS = {'est_position_rms': 'position', 'est_velocity_rms': 'velocity',
                 'est_attitude_rms': 'attitude', 'est_rate_rms': 'angle rates'}
METRICS = ('settling_x', 'settling_y', 'overshoot_x', 'overshoot_y', 'final_error_x',
           'final_error_y', 'altitude_dip', 'max_tilt_deg', 'attitude_peak_deg',
           'recovery_time', 'hold_time', 'J', *FDI_METRICS, *STATE_METRICS, 'stale_time')


def campaign_row(result: Result) -> dict[str, Any]:
    """The metrics of one run (METRICS), ``tracks``, its ``status`` and ``error`` (the failure's
    line for an error, what left the envelope for a run that diverged; evaluation.criteria)."""
    with np.errstate(all='ignore'):
        metrics = result_metrics(result)
        x, y, z = (metrics.axes[a] for a in ('x', 'y', 'z'))
        row = {'settling_x': x.settling_time, 'settling_y': y.settling_time,
               'overshoot_x': x.overshoot, 'overshoot_y': y.overshoot,
               'final_error_x': x.final_error, 'final_error_y': y.final_error,
               'altitude_dip': z.max_deviation, 'max_tilt_deg': metrics.max_tilt_deg,
               'attitude_peak_deg': attitude_peak(result),
               'recovery_time': recovery_time(result), 'hold_time': hold_time(result),
               'J': transient_cost(result)}
        estimation, sweep = result_fdi_metrics(result), result_threshold_sweep(result)
        row.update({name: math.nan if estimation is None else getattr(estimation, name)
                    for name in ESTIMATION_METRICS})
        row['alarm_level'] = math.nan if sweep is None else sweep.alarm_level
        state = result_state_estimation_metrics(result)
        row.update({name: math.nan if state is None else state.largest(group)[0]
                    for name, group in STATE_METRICS.items()})
        row['stale_time'] = math.nan if state is None else state.stale_time
        row = {key: float(value) for key, value in row.items()}
        row['detection_at'] = None if sweep is None else list(sweep.detection_at)
        row['tracks'] = bool(tracks(result, metrics))
        row['status'], row['error'] = run_status(result, metrics)
    row['recoverable'] = _recoverable(result.scenario, result.config)
    return row


def error_row(error: str, recoverable: str | None = None) -> dict[str, Any]:
    """The row of a run that gave no result: every metric nan, status ``error``;
    ``recoverable`` its label where its scenario is known (it is from physics alone)."""
    return {**{name: math.nan for name in METRICS}, 'detection_at': None, 'tracks': False,
            'status': 'error', 'error': error, 'recoverable': recoverable}


def failure_line(exc: BaseException) -> str:
    """One line for an exception: its type and its first line."""
    text = str(exc).strip().splitlines()
    return f'{type(exc).__name__}: {text[0]}' if text else type(exc).__name__


def chunk_rows(task: tuple[list[tuple[str, Any]], ModelConfig]) -> list[dict[str, Any]]:
    """A worker's task: (run id, scenario) pairs -> their rows, stepped together; a run whose
    simulation raises is an error row, and the others are still computed."""
    runs, config = task
    rows = evaluate_in_process(
        campaign_row, [scenario for _, scenario in runs], config, signals=ROW_SIGNALS,
        on_error=lambda scenario, exc: error_row(
            f'the simulation raised {failure_line(exc)}',
            _recoverable(scenario, config)))
    return [{'run_id': run_id, **row} for (run_id, _), row in zip(runs, rows)]


def _recoverable(scenario, config: ModelConfig | None) -> str:
    """A run's label (core.recoverability) on the campaign's vehicle, or the scenario's own."""
    nominal = (scenario.model_config() if config is None else config).vehicle
    return scenario.recoverability(nominal).label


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


def drop_error_rows(out: Path) -> int:
    """Take the error rows out of the dataset (each part rewritten whole, or left as it was);
    returns how many went."""
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    dropped = 0
    for part in sorted(results_dir(out).glob('*.parquet')):
        table = pq.read_table(part)
        errors = pc.equal(table.column('status'), 'error')
        count = pc.sum(errors).as_py() or 0
        if not count:
            continue
        temporary = part.with_name(f'.{part.name}.tmp')
        pq.write_table(table.filter(pc.invert(errors)), temporary)
        os.replace(temporary, part)
        dropped += count
    return dropped


def error_runs(table) -> list[tuple[str, str]]:
    """(run id, error line) of every error row of a results table, in run-id order."""
    columns = table.select(['run_id', 'status', 'error']).to_pydict()
    return sorted((run_id, error) for run_id, status, error in
                  zip(columns['run_id'], columns['status'], columns['error'])
                  if status == 'error')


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
    fields += [pa.field('detection_at', pa.list_(pa.float64())),
               pa.field('tracks', pa.bool_()), pa.field('status', pa.string()),
               pa.field('error', pa.string()), pa.field('recoverable', pa.string())]
    return pa.schema(fields)


def _check_columns(folder: Path, schema) -> None:
    """Refuse to resume into parts written with other columns (by an earlier version): the
    dataset would read as the first part's columns and lose the others'."""
    import pyarrow.parquet as pq

    for part in sorted(folder.glob('*.parquet')):
        missing = [name for name in schema.names if name not in pq.read_schema(part).names]
        if missing:
            raise QuadFtcError(f'--out {folder.parent}: {part.name} has no column '
                               f'{", ".join(missing)} (written by an earlier version); '
                               'choose another folder or remove this one')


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


def run_campaign(campaign: Campaign, out: Path, config: ModelConfig | None, *,
                 scheduler: str | None = None, workers: int | None = None,
                 resume: bool = False, chunk: int | None = None,
                 retry_errors: bool = False) -> dict[str, Any]:
    """Run the missing runs of the campaign into ``out``; returns what was done.

    A run that fails is a row with status ``error``, never an abort; a chunk whose task
    itself fails (a worker lost, say) gives an error row for each of its runs. ``resume``
    computes the runs missing from ``out``; with ``retry_errors`` its error rows too."""
    campaign.check_size()                 # before anything is written to ``out``
    claim_output(campaign, out, resume=resume)
    if retry_errors:
        drop_error_rows(out)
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
    _check_columns(folder, schema)
    with (dask_client(scheduler) if scheduler is not None else
          contextlib.nullcontext(local_client(workers or os.cpu_count() or 1))) as client:
        count = len(client.scheduler_info()['workers']) or 1
        size = chunk or chunk_size(len(todo), count)
        chunks = [todo[i:i + size] for i in range(0, len(todo), size)]
        tasks = [([(run.run_id, scenarios[run.run_id]) for run in chunk], config)
                 for chunk in chunks]
        progress = Progress(len(todo), f'campaign {campaign.name}')
        client.run(prepare_worker)
        # where the workers keep their scratch space (Dask's, the system temp folder's
        # dask-scratch-space unless configured): said, since it is outside --out
        scratch = sorted({str(Path(path).parent) for path in client.run(
            lambda dask_worker: dask_worker.local_directory).values()})
        started = time.monotonic()         # the workers are ready: from the first task on
        for i, rows in as_finished(client, chunk_rows, tasks, failed=_lost_chunk):
            _write_part(folder, schema, chunks[i], rows)
            progress.advance(len(chunks[i]))
    wall = time.monotonic() - started
    summary.update(computed=len(todo), workers=count, wall=wall, scratch=scratch,
                   simulated=sum(scenarios[run.run_id].duration for run in todo))
    return summary


def _lost_chunk(task, exc: BaseException) -> list[dict[str, Any]]:
    """The rows of a chunk whose task failed on its worker: an error row for each run."""
    runs, config = task
    return [{'run_id': run_id, **error_row(f'its chunk failed on the worker: '
                                           f'{failure_line(exc)}',
                                           _recoverable(scenario, config))}
            for run_id, scenario in runs]


def read_results(out: Path):
    """The dataset as one pyarrow table."""
    import pyarrow.parquet as pq

    return pq.read_table(results_dir(out))


def completed(campaign: Campaign, out: Path, config: ModelConfig | None):
    """Run the runs of ``campaign`` missing from ``out``: its whole dataset as one pyarrow
    table, and how it came to be (size, and computed, wall, workers of this call: 0 computed
    when every row was there already)."""
    done = run_campaign(campaign, out, config, resume=True)
    return read_results(out), {'size': campaign.size, 'computed': done['computed'],
                               'wall': done['wall'], 'workers': done['workers']}
