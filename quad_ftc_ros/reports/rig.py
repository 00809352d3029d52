"""The rig campaign of docs/REPRODUCTION.md (``rig_mc``): the paper's loss flown on the rig's
sensors, drawn around the bundled suite's, through the inertial EKF, against the same draws
flown on the true state (the suite still simulated, its samples unused), cell by cell of the
sensor faults: where the estimate loses a vehicle the true state keeps, and the estimation
error and fallback time that come with it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import Campaign, load_campaign
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.reports.tables import computed_phrase, render_table
from quad_ftc_ros.reports.verdicts import share_claim

CAMPAIGN = 'rig_mc'
CELLS = 'sensors.faults'            # the grid key whose values are the table's rows
TRUE_STATE = f'{CAMPAIGN}_true_state'
IMU_CHANNEL_NAMES = {'gyro_x': 'gyro x', 'gyro_y': 'gyro y', 'gyro_z': 'gyro z',
                     'accel_x': 'accelerometer x', 'accel_y': 'accelerometer y',
                     'accel_z': 'accelerometer z'}
SENSOR_NAMES = {'imu': 'IMU', 'mocap': 'mocap'}


def on_the_true_state(campaign: Campaign) -> Campaign:
    """The same runs (ids, seeds, draws) with the state estimator removed."""
    return dataclasses.replace(campaign, name=TRUE_STATE,
                               fixed={**campaign.fixed, 'state_estimator': None},
                               source=f'{campaign.source} (on the true state)')


def fault_label(faults: list[dict]) -> str:
    """A grid cell's sensor faults in words: 'none', or each one's sensor, kind and length."""
    if not faults:
        return 'none'
    words = []
    for f in faults:
        if f['kind'] == 'bias_step':
            unit = 'rad/s' if f['channel'].startswith('gyro') else 'm/s^2'
            words.append(f'{IMU_CHANNEL_NAMES[f["channel"]]} bias step {f["value"]:g} {unit}')
            continue
        kind = 'frozen' if f['kind'] == 'freeze' else 'outage'
        span = None if f.get('end') is None else f['end'] - f['start']
        length = ('for good' if span is None else f'{span * 1000:g} ms' if span < 1.0
                  else f'{span:g} s')
        words.append(f'{SENSOR_NAMES[f["sensor"]]} {kind} {length}')
    return ', '.join(words)


def cell_figures(estimated: dict, truth: dict, cells: int) -> list[dict]:
    """Per grid cell (run ids c<i>r<j>), from the two campaigns' result columns paired by run
    id: runs, the share that tracks on the estimate and on the true state, the runs lost on
    the estimate that track on the true state, the estimation errors (median and 95th
    percentile of the largest axis' RMS) and the fallback time."""
    on_truth = dict(zip(truth['run_id'], truth['tracks']))
    cell = np.array([int(run_id[1:run_id.index('r')]) for run_id in estimated['run_id']])
    tracks = np.array(estimated['tracks'], dtype=bool)
    truth_tracks = np.array([bool(on_truth[run_id]) for run_id in estimated['run_id']])
    errors = np.array([status == 'error' for status in estimated['status']])
    position, attitude, stale = (np.array(estimated[name], dtype=float) for name in
                                 ('est_position_rms', 'est_attitude_rms', 'stale_time'))
    out = []
    for mask in (cell == i for i in range(cells)):
        out.append({
            'runs': int(mask.sum()), 'errors': int(errors[mask].sum()),
            'tracks': float(tracks[mask].mean()), 'truth_tracks': float(truth_tracks[mask].mean()),
            'lost': int((truth_tracks & ~tracks)[mask].sum()),
            'gained': int((tracks & ~truth_tracks)[mask].sum()),
            'position_median': float(np.nanmedian(position[mask])),
            'position_p95': float(np.nanpercentile(position[mask], 95)),
            'attitude_median': float(np.nanmedian(attitude[mask])),
            'stale_median': float(np.nanmedian(stale[mask])),
            'stale_max': float(np.nanmax(stale[mask]))})
    return out


def measure_rig(results_root: Path, config: ModelConfig) -> dict:
    """Run rig_mc and its true-state twin into ``results_root``; the numbers."""
    print(f'{CAMPAIGN}: the rig\'s sensors varied (Dask, this machine)', flush=True)
    campaign = load_campaign(CAMPAIGN)
    twin = on_the_true_state(campaign)
    estimated, on_estimate = engine.completed(campaign, results_root / campaign.name, config)
    truth, on_truth = engine.completed(twin, results_root / twin.name, config)
    labels = [fault_label(faults) for faults in campaign.grid[CELLS]]
    return {'description': campaign.description, 'draws': campaign.draws,
            'seed': campaign.seed, 'labels': labels,
            'cells': cell_figures(estimated.to_pydict(), truth.to_pydict(), len(labels)),
            'estimated': on_estimate, 'true_state': on_truth,
            'results_root': str(results_root)}


def keeps_the_true_states_tracking(r: dict) -> str:
    """The verdict: the estimate tracks wherever the true state does, cell by cell."""
    kept = sum(cell['lost'] == 0 for cell in r['cells'])
    return share_claim(kept, len(r['cells']))


def render_rig(r: dict, drawn: set[str]) -> str:
    """The rig campaign's subsection from its numbers (``measure_rig``)."""
    del drawn
    rows = [[label, str(c['runs']), f'{c["truth_tracks"]:.0%}', f'{c["tracks"]:.0%}',
             str(c['lost']), f'{c["position_median"] * 1000:.2f} / {c["position_p95"] * 1000:.2f}',
             f'{c["attitude_median"] * 1000:.2f}',
             f'{c["stale_median"]:.3f} / {c["stale_max"]:.3f}']
            for label, c in zip(r['labels'], r['cells'])]
    table = render_table(['sensor fault', 'runs', 'tracks, true state', 'tracks, EKF',
                          'lost on the EKF only', 'position error [mm] median / p95',
                          'attitude error [mrad] median', 'fallback [s] median / max'], rows,
                         markdown=True)
    lost = [(label, c) for label, c in zip(r['labels'], r['cells']) if c['lost']]
    errors = sum(c['errors'] for c in r['cells'])
    where = ('; '.join(f'{label}: {c["lost"]} of {c["runs"]}' for label, c in lost)
             if lost else 'nowhere')
    est, truth = r['estimated'], r['true_state']
    return '\n\n'.join([
        f'### The rig\'s sensors varied (`{CAMPAIGN}`)',
        f'{est["size"]} runs on the estimate ({computed_phrase(est)}) and the same '
        f'{truth["size"]} on the true state ({computed_phrase(truth)}): {r["description"]} '
        f'Each row meets the same {r["draws"]} draws (seed {r["seed"]}); errors are the '
        'largest axis\' RMS from 0.5 s on; the fallback is the time the controller flew on it '
        f'(a stale estimate). Results under `{r["results_root"]}` (not kept in git); what '
        'a run costs against one on the true state: docs/SPEED.md.',
        table,
        '**The inertial EKF keeps the law tracking wherever the true state does: '
        f'{keeps_the_true_states_tracking(r)}** (vehicles lost on the estimate that the true '
        f'state keeps: {where}; runs that failed: {errors}).'])
