"""The certification section of docs/REPRODUCTION.md: the fault estimators on the runs their
settings were chosen on (fdi_tune) and on runs none of them was tuned on (fdi_certify and its
healthy and stuck files), each flown three times: on the oracle, on `ekf` and on `mm`. What is
saved is each estimator's figures per fault kind and noise level (not the 30,000 rows); the
targets and the verdicts are computed from them at render."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from scipy import stats

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import Campaign, load_campaign
from quad_ftc_ros.core.closed_loop import simulate_batch
from quad_ftc_ros.core.params import config_dir, load_yaml
from quad_ftc_ros.core.recoverability import LABELS
from quad_ftc_ros.core.scenario import parse_scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.fdi import PART_WINDOW, result_fdi_metrics
from quad_ftc_ros.evaluation.metrics import HOLD_ALTITUDE, HOLD_RADIUS, hold_time
from quad_ftc_ros.reports.figures import figure_hold
from quad_ftc_ros.reports.tables import render_table

ESTIMATORS = ('mm', 'ekf', 'oracle')
TUNE = ('fdi_tune',)
CERTIFY = ('fdi_certify', 'fdi_certify_healthy', 'fdi_certify_stuck')
LEVEL_1_X = 0.01            # [m] the position std of noise level 1 (docs/SCENARIOS.md)
KINDS = ('healthy', 'loe', 'ramp', 'intermittent', 'two rotors', 'stuck above hover',
         'stuck below hover', 'stuck near hover')
STUCK_APART = 0.3           # [N] a stuck thrust this far from the plant's hover thrust or more
# The targets (the issue's, on fdi_certify)
ALARM_BOUND = 0.01          # the one-sided 95 % Clopper-Pearson bound on the false-alarm share
LATE_ALARM = 1.0            # [s] no healthy rotor declared after this
DETECTION = (0.100, 0.300)  # [s] a loss's detection median and 95th percentile, noise <= 2
ISOLATION = {0: 0.98, 1: 0.98, 2: 0.98, 3: 0.90, 4: 0.90}
K_ERROR = {0: 0.05, 1: 0.05, 2: 0.08}       # k_hat RMS over the last 2 s
STUCK_KIND = (0.400, 0.95)  # right kind within [s], share of runs, noise <= 2
PAIR_ISOLATION = 0.90       # noise <= 1
PARTS = 0.95                # intermittent parts in time, noise <= 1
WALL = 600.0                # [s] the 10,000-run certification with mm, 2 cores
HEAVIER = 1.15              # the noise-free healthy vehicle heavier than the model
# A run on the oracle that keeps the vehicle: the runs an estimator is judged on
HELD_TILT = 45.0            # [deg]
HELD_ALTITUDE = 0.5         # [m]
HELD_POSITION = 1.0         # [m] at the end, each of x and y
# The laws judged on whether anything could have saved the vehicle, over fdi_certify's and
# fdi_certify_stuck's faulty runs: (row name, law, what it is told)
LAW_FLIGHTS = (('passive FT-SMC', 'ftsmc', 'oracle'),
               ('active FT-SMC, oracle', 'aftsmc', 'oracle'),
               ('active FT-SMC on `mm`', 'aftsmc', 'mm'),
               ('active FT-SMC on `ekf`', 'aftsmc', 'ekf'))
FAULTY = ('fdi_certify', 'fdi_certify_stuck')
TOLD = 'active FT-SMC, oracle'      # the law told the fault, that the others are held to
HOLDS = 0.5                 # the share of without_yaw runs the active law on mm is to hold
HOLD_FOR = 5.0              # [s] after the onset, in the hold ball
# The stuck-rotor case (hover_stuck): the active law on mm is to stay in the hold ball this
# many times as long as the passive law, at least this long [s], and this share of the oracle's
STUCK_CASE = (2.0, 1.5, 0.9)
STUCK_PNG = 'certification_hover_stuck.png'
# The stated false-alarm rate against the target's 0 alarms in ALARM_RUNS healthy runs: the
# rate at which a detector would pass it with probability STATED_PASS
ALARM_RUNS = 300
STATED_PASS = 0.9
# Loss isolation against the plant's inertias as a share of the model's, at noise level 0
INERTIA = 'fdi_inertia'
INERTIA_ESTIMATORS = ('mm', 'ekf')


def alarm_bound(alarms: int, runs: int) -> float:
    """The one-sided 95 % Clopper-Pearson upper bound on a share of ``alarms`` in ``runs``."""
    if runs == 0:
        return math.nan
    return 1.0 if alarms >= runs else float(stats.beta.ppf(0.95, alarms + 1, runs - alarms))


def with_estimator(campaign: Campaign, estimator: str) -> Campaign:
    """The campaign flown on ``estimator`` (its ``set`` key replaced)."""
    return dataclasses.replace(campaign, fixed={**campaign.fixed, 'estimator': estimator})


def level(row: dict) -> int:
    sensors = row.get('sensors', {})
    sensors = sensors if isinstance(sensors, dict) else json.loads(sensors)
    return int(round(sensors.get('noise', {}).get('x', 0.0) / LEVEL_1_X))


def kind(row: dict, campaign: str, config: ModelConfig) -> str:
    """The fault kind of a row: from its faults where the campaign varies them (a loss of
    k = 1 is no fault), else the campaign's; a stuck rotor's by its thrust against its
    plant's hover thrust (within STUCK_APART, near)."""
    if campaign.endswith('healthy'):
        return 'healthy'
    if 'faults' not in row:
        vehicle = config.vehicle
        hover = row.get('plant.mass', vehicle.mass) * vehicle.gravity / 4.0
        offset = row['faults.0.thrust'] - hover
        return ('stuck near hover' if abs(offset) < STUCK_APART else
                'stuck above hover' if offset > 0.0 else 'stuck below hover')
    faults = row['faults'] if isinstance(row['faults'], list) else json.loads(row['faults'])
    if len(faults) > 1:
        return 'two rotors'
    if faults[0].get('kind', 'loe') == 'loe' and faults[0]['k'] >= 1.0:
        return 'healthy'
    return faults[0].get('kind', 'loe')


def mean_where_known(values: np.ndarray) -> float:
    """The mean of the values that are not nan; nan when none is."""
    known = values[~np.isnan(values)]
    return float(known.mean()) if len(known) else math.nan


def figures(rows: list[dict]) -> dict:
    """One group's figures (the runs of one estimator, kind and noise level)."""
    def column(name: str) -> np.ndarray:
        return np.array([r[name] for r in rows], dtype=float)
    detection = column('detection_time')
    found = detection[np.isfinite(detection)]
    alarms, alarm_at = column('false_alarm'), column('false_alarm_time')
    # k_hat's error where the flight went on (a vehicle that left the envelope is not
    # estimated on), the rest on every run
    k_error = np.array([r['k_error'] for r in rows if r['status'] == 'ok'], dtype=float)
    parts, parts_ok = column('parts'), column('parts_ok')
    isolated = column('isolated')
    # by the run's label (core.recoverability): whether the heading could be held at all
    labels = np.array([r.get('recoverable') for r in rows], dtype=object)
    # a run never detected counts as inf in the percentile (inf - inf between two of them)
    with np.errstate(invalid='ignore'):
        p95 = float(np.nan_to_num(np.percentile(np.where(np.isfinite(detection), detection,
                                                         math.inf), 95), nan=math.inf))
    return {
        'runs': len(rows), 'errors': sum(r['status'] == 'error' for r in rows),
        'tracks': float(np.mean([bool(r['tracks']) for r in rows])),
        'estimated': bool(np.isfinite(k_error).any()),
        'detected': float(len(found) / len(rows)),
        'detection_median': float(np.median(found)) if len(found) else math.inf,
        'detection_p95': p95,
        'isolated': mean_where_known(column('isolated')),
        'isolated_all': mean_where_known(column('isolated_all')),
        'alarms': int(np.nansum(alarms)),
        'late_alarms': int(np.sum(np.isfinite(alarm_at) & (alarm_at > LATE_ALARM))),
        'k_error_rms': math.sqrt(mean_where_known(k_error ** 2)),
        'kind_in_time': float(np.mean(column('kind_time') <= STUCK_KIND[0])),
        'parts': float(np.nansum(parts)), 'parts_ok': float(np.nansum(parts_ok)),
        'labels': {label: {'runs': int(np.sum(labels == label)),
                           'isolated': mean_where_known(isolated[labels == label])}
                   for label in LABELS if np.any(labels == label)},
    }


def steps(campaign: Campaign) -> int:
    """A campaign's steps per run (they share the duration and rate: a batch)."""
    return campaign.scenario(campaign.runs()[0]).steps


def held(row: dict) -> bool:
    """The run kept the vehicle: it did not leave the envelope, its tilt stayed below
    HELD_TILT and its altitude within HELD_ALTITUDE, and it ended within HELD_POSITION of
    the reference on each axis (a gust may keep it from the tracking criterion's 5 cm)."""
    return (row['status'] == 'ok' and row['max_tilt_deg'] < HELD_TILT
            and row['altitude_dip'] <= HELD_ALTITUDE
            and abs(row['final_error_x']) <= HELD_POSITION
            and abs(row['final_error_y']) <= HELD_POSITION)


def grouped(rows: list[dict], told: list[dict], campaign: str,
            config: ModelConfig) -> tuple[dict, dict]:
    """A campaign's rows by (kind, noise level): all of them, and those whose run on the
    oracle (``told``, the same run ids) holds the vehicle (``held``)."""
    holds = {r['run_id'] for r in told if held(r)}
    groups: dict = {}
    kept: dict = {}
    for row in rows:
        key = (kind(row, campaign, config), level(row))
        groups.setdefault(key, []).append(row)
        if row['run_id'] in holds:
            kept.setdefault(key, []).append(row)
    return groups, kept


def run_campaigns(results_root: Path, config: ModelConfig) -> dict:
    """Fly every campaign on every estimator into ``results_root``, and on the oracle over
    the same draws: by campaign and estimator, its size, cost and figures by (kind, level),
    over all runs and over the held ones (those the oracle holds: a law told the fault keeps
    the vehicle)."""
    out: dict = {}
    for name in TUNE + CERTIFY:
        base = load_campaign(name)
        out[name] = {'description': base.description, 'size': base.size, 'by': {}}
        flights: dict = {}          # estimator -> (campaign, what was done, rows)

        def fly(estimator: str) -> tuple[Campaign, dict, list[dict]]:
            if estimator not in flights:
                flown = with_estimator(base, estimator)
                table, done = engine.completed(
                    flown, results_root / flight_folder(name, estimator), config)
                flights[estimator] = (flown, done, table.to_pylist())
            return flights[estimator]

        for estimator in ESTIMATORS:
            flown, done, rows = fly(estimator)
            groups, kept = grouped(rows, fly('oracle')[2], name, config)
            out[name]['by'][estimator] = {
                **done, 'steps': steps(flown),
                'groups': {key: figures(rows) for key, rows in sorted(groups.items())},
                'held': {key: figures(rows) for key, rows in sorted(kept.items())}}
    return out


def flight_folder(name: str, flown_by: str) -> str:
    """The folder under the results root of campaign ``name`` flown by ``flown_by`` (an
    estimator under the active law, or a law)."""
    return f'{name}-{flown_by}'


def flight(name: str, law: str, estimator: str) -> tuple[Campaign, str]:
    """A certification campaign flown by ``law`` on ``estimator``, each run long enough to be
    held HOLD_FOR after the latest onset; and its folder's name (the same draws and seeds as
    the estimators' certification, flown longer)."""
    base = load_campaign(name)
    duration = float(base.fixed['duration'])
    latest = max(float(spec['uniform'][1]) for key, spec in base.vary.items()
                 if key.endswith('.start'))
    flown = dataclasses.replace(base, fixed={
        **base.fixed, 'estimator': estimator, 'controller': law,
        'duration': max(duration, latest + HOLD_FOR)})
    return flown, flight_folder(name, f'{law}-{estimator}-{flown.fixed["duration"]:g}s')


def outcome(rows: list[dict]) -> dict:
    """What a law did with runs of one label: how many, the share that tracks, the share
    held HOLD_FOR after the onset (in the hold ball that long: evaluation.metrics.hold_time)
    and the median time to leave it [s] of those that left sooner."""
    hold = np.array([r['hold_time'] for r in rows], dtype=float)
    left = hold[hold < HOLD_FOR]
    return {'runs': len(rows), 'tracks': float(np.mean([bool(r['tracks']) for r in rows])),
            'held': float(np.mean(hold >= HOLD_FOR)),
            'leaves_after': float(np.median(left)) if len(left) else math.nan}


def why_lost(rows: list[dict], told_held: set) -> dict:
    """Of the runs a law on a fault estimator did not hold to the end: how many, how many of
    them the same law told the fault held (``told_held``: their (campaign, run_id)), and of
    those why not, by the estimator's figures: the faulty rotor not isolated (never declared,
    or a healthy rotor declared beside it), declared with the wrong kind, or found rightly and
    lost all the same."""
    lost = [r for r in rows if r['hold_time'] < HOLD_FOR]
    saved = [r for r in lost if (r['campaign'], r['run_id']) in told_held]
    missed = [r for r in saved if r['isolated'] != 1.0]
    wrong = [r for r in saved if r['isolated'] == 1.0 and r['misclassified'] == 1.0]
    return {'lost': len(lost), 'told_held': len(saved), 'not_isolated': len(missed),
            'wrong_kind': len(wrong), 'found': len(saved) - len(missed) - len(wrong)}


def law_outcomes(results_root: Path, config: ModelConfig) -> dict:
    """Each of LAW_FLIGHTS over the faulty certification runs, by the runs' label; for the
    active law on a fault estimator, why it lost the runs it did not hold (why_lost)."""
    out, flown_rows = {}, {}
    for key, law, estimator in LAW_FLIGHTS:
        by_label: dict = {}
        for name in FAULTY:
            flown, folder = flight(name, law, estimator)
            for row in engine.completed(flown, results_root / folder, config)[0].to_pylist():
                by_label.setdefault(row['recoverable'], []).append({**row, 'campaign': name})
        flown_rows[key] = by_label
        out[key] = {label: outcome(rows) for label, rows in by_label.items()}
    told = {(r['campaign'], r['run_id']) for rows in flown_rows[TOLD].values() for r in rows
            if r['hold_time'] >= HOLD_FOR}
    for key, law, estimator in LAW_FLIGHTS:     # flown on the oracle's own runs
        if law == 'aftsmc' and estimator != 'oracle':
            for label, rows in flown_rows[key].items():
                out[key][label]['why'] = why_lost(rows, told)
    return out


def stuck_case(config: ModelConfig, figures_dir: Path | None = None) -> dict:
    """hover_stuck flown by each of LAW_FLIGHTS: how long each stays in the hold ball after
    the onset [s] (to the end: the run's time after it), and on a fault estimator when the
    stuck rotor was first declared stuck, at what thrust, when that was released, and how
    many times any rotor's decision changed after the onset; the trajectories drawn into
    ``figures_dir`` (STUCK_PNG) when given."""
    base = load_yaml(config_dir() / 'scenarios' / 'hover_stuck.yaml')
    out, series = {}, []
    for key, law, estimator in LAW_FLIGHTS:
        scenario = parse_scenario({**base, 'controller': law, 'estimator': estimator},
                                  'hover_stuck')
        result = simulate_batch([scenario], config)[0]
        series.append((key, result))
        fault = scenario.faults[0]
        case = {'hold': min(hold_time(result), scenario.duration - fault.start)}
        if result.fault_decision is not None:
            after = result.t >= fault.start
            decision = result.fault_decision[after]
            stuck = np.nonzero(decision[:, fault.rotor - 1] == 2)[0]
            first = int(stuck[0]) if len(stuck) else None
            released = (None if first is None else
                        np.nonzero(decision[first:, fault.rotor - 1] != 2)[0])
            case.update(
                declared=math.nan if first is None else float(result.t[after][first]
                                                              - fault.start),
                thrust=(math.nan if first is None else
                        float(result.fault_stuck_thrust[after][first, fault.rotor - 1])),
                released=(math.nan if first is None or not len(released) else
                          float(result.t[after][first + released[0]] - fault.start)),
                changes=int(np.sum(np.any(np.diff(decision, axis=0) != 0, axis=1))))
        out[key] = case
    if figures_dir is not None:
        figure_hold(series, scenario.faults[0].start, HOLD_RADIUS, HOLD_ALTITUDE,
                    figures_dir / STUCK_PNG, 'hover_stuck: rotor 4 stuck at 2.1 N from 1 s')
    return out


def heavier(config: ModelConfig) -> dict:
    """A healthy, noise-free vehicle HEAVIER x the model's mass, six seeds, on ekf and mm:
    how many of the runs declared a rotor faulty."""
    base = load_yaml(config_dir() / 'scenarios' / 'hover_fault_ekf.yaml')
    out = {}
    for estimator in ESTIMATORS[:2]:
        scenarios = [parse_scenario({**base, 'duration': 5.0, 'faults': [], 'seed': seed,
                                     'estimator': estimator,
                                     'plant': {'mass': HEAVIER * config.vehicle.mass}},
                                    'certification') for seed in range(1, 7)]
        results = simulate_batch(scenarios, config)
        out[estimator] = [len(results), sum(bool(result_fdi_metrics(r).false_alarm)
                                            for r in results)]
    return out


def inertia_scale(row: dict, config: ModelConfig) -> float:
    """The plant's inertias as a share of the model's, of a fdi_inertia row (they are
    scaled together: the yaw inertia's share)."""
    plant = row['plant'] if isinstance(row['plant'], dict) else json.loads(row['plant'])
    return round(plant['inertia_z'] / config.vehicle.inertia_z, 3)


def inertia_isolation(results_root: Path, config: ModelConfig) -> dict:
    """fdi_inertia flown on each of INERTIA_ESTIMATORS, and on the oracle over the same
    draws: per share of the model's inertias, the figures of the held runs (those the oracle
    holds, as in the certification)."""
    base = load_campaign(INERTIA)
    rows = {estimator: engine.completed(with_estimator(base, estimator),
                                        results_root / flight_folder(INERTIA, estimator),
                                        config)[0].to_pylist()
            for estimator in (*INERTIA_ESTIMATORS, 'oracle')}
    holds = {r['run_id'] for r in rows['oracle'] if held(r)}
    out: dict = {'description': base.description, 'size': base.size, 'by': {}}
    for estimator in INERTIA_ESTIMATORS:
        cells: dict = {}
        for r in rows[estimator]:
            if r['run_id'] in holds:
                cells.setdefault(inertia_scale(r, config), []).append(r)
        out['by'][estimator] = {f'{scale:.3f}': figures(cell)
                                for scale, cell in sorted(cells.items())}
    return out


def stated_rate() -> dict:
    """mm's stated false-alarm rate [1/s] as fdi_certify_healthy flies it, the healthy
    flight one of its runs tests [s] (the run's duration less the warm-up), and the
    isolation settings and the model errors it flies."""
    campaign = with_estimator(load_campaign(CERTIFY[1]), 'mm')
    scenario = campaign.scenario(campaign.runs()[0])
    params = scenario.estimator.params
    return {'false_alarm_rate': params.false_alarm_rate,
            'tested': scenario.duration - params.warmup,
            'isolation_lead': params.isolation_lead,
            'isolation_blocks': params.isolation_blocks,
            'angular_error': params.angular_error,
            'coupling_error': params.coupling_error}


def measure_certification(figures_dir: Path, results_root: Path, config: ModelConfig) -> dict:
    """The campaigns on every estimator, the heavier vehicle, the laws, the stuck rotor and
    the inertias: the numbers and the stuck rotor's figure."""
    print('certification: fdi_tune, fdi_certify (+ healthy, stuck), fdi_inertia on mm, ekf '
          'and the oracle (in process, Dask)', flush=True)
    return {'campaigns': run_campaigns(results_root, config), 'heavier': heavier(config),
            'laws': law_outcomes(results_root, config),
            'stuck_case': stuck_case(config, figures_dir),
            'inertias': inertia_isolation(results_root, config), 'stated': stated_rate()}


def runs_count(n: int) -> str:
    """'1 run', '0 runs', '35 runs'."""
    return f'{n} run' + ('' if n == 1 else 's')


def _ms(value: float) -> str:
    return f'{value * 1e3:.0f}' if math.isfinite(value) else 'inf'


def _share(value: float) -> str:
    return '-' if math.isnan(value) else f'{value:.0%}'


def _group(by: dict, kind_name: str, at: int) -> dict | None:
    """The figures an estimator is judged on: its held runs, but for a stuck rotor all of
    them (its kind is judged within STUCK_KIND's time of the onset, before the vehicle is
    lost)."""
    if kind_name.startswith('stuck'):
        return by['all'].get((kind_name, at))
    return by['groups'].get((kind_name, at))


def targets(by: dict, estimator: str, heavy: list[int] | None) -> list[tuple[str, str, str,
                                                                             bool]]:
    """(target, asked, measured, met) of one estimator on fdi_certify (``by``: its figures,
    merged over the three files)."""
    out = []
    levels = sorted({at for _, at in by['groups']})

    def each(kind_name: str, wanted: list[int], measure, fmt, ok) -> tuple[str, bool]:
        cells, met = [], True
        for at in wanted:
            group = _group(by, kind_name, at)
            if group is None:
                continue
            value = measure(group)
            cells.append(f'{at}: {fmt(value)}')
            met &= bool(ok(value, at))
        return ', '.join(cells), met and bool(cells)

    measured, met = each('healthy', levels, lambda g: (g['alarms'], g['runs']),
                         lambda v: f'{v[0]}/{v[1]} (<= {alarm_bound(*v):.2%})',
                         lambda v, _: alarm_bound(*v) <= ALARM_BOUND)
    out.append(('healthy, mass and inertias +-20 %: runs with a false alarm (one-sided 95 % '
                'bound), per noise level', f'bound <= {ALARM_BOUND:.0%}', measured, met))
    late = sum(g['late_alarms'] for (k, _), g in by['groups'].items() if k == 'healthy')
    out.append((f'... a healthy rotor declared after {LATE_ALARM:g} s', 'never',
                runs_count(late), late == 0))
    if heavy is not None:
        out.append((f'healthy, noise-free, {HEAVIER - 1:.0%} heavier: runs with a declaration',
                    'none', f'{heavy[1]} of {heavy[0]}', heavy[1] == 0))
    measured, met = each('loe', [0, 1, 2], lambda g: (g['detection_median'],
                                                      g['detection_p95']),
                         lambda v: f'{_ms(v[0])} / {_ms(v[1])}',
                         lambda v, _: v[0] <= DETECTION[0] and v[1] <= DETECTION[1])
    out.append(('loss k <= 0.8: detection median / p95 [ms], noise 0-2',
                f'{_ms(DETECTION[0])} / {_ms(DETECTION[1])}', measured, met))
    measured, met = each('loe', levels, lambda g: g['isolated'], _share,
                         lambda v, at: v >= ISOLATION[at])
    out.append(('... isolation, per noise level', '>= 98 % at 0-2, >= 90 % at 3-4', measured,
                met))
    measured, met = each('loe', [0, 1, 2], lambda g: g['k_error_rms'], lambda v: f'{v:.3f}',
                         lambda v, at: v <= K_ERROR[at])
    out.append(('... k_hat RMS error over the last 2 s', '<= 0.05 at 0-1, <= 0.08 at 2',
                measured, met))
    measured, met = each('stuck above hover', [0, 1, 2], lambda g: g['kind_in_time'], _share,
                         lambda v, _: v >= STUCK_KIND[1])
    out.append((f'stuck above hover + 0.3 N: the right kind within {_ms(STUCK_KIND[0])} ms',
                f'>= {STUCK_KIND[1]:.0%} at 0-2', measured, met))
    measured, met = each('two rotors', [0, 1], lambda g: g['isolated_all'], _share,
                         lambda v, _: v >= PAIR_ISOLATION)
    out.append(('two rotors at one instant: both isolated', f'>= {PAIR_ISOLATION:.0%} at 0-1',
                measured, met))
    measured, met = each('intermittent', [0, 1],
                         lambda g: g['parts_ok'] / g['parts'] if g['parts'] else math.nan,
                         _share, lambda v, _: v >= PARTS)
    out.append((f'intermittent: parts declared or released within {_ms(PART_WINDOW)} ms',
                f'>= {PARTS:.0%} at 0-1', measured, met))
    return out


def merged(campaigns: dict, estimator: str) -> dict:
    """An estimator's figures over fdi_certify's three files (its held runs as ``groups``,
    all of them as ``all``), and their summed cost."""
    parts = [campaigns[name]['by'][estimator] for name in CERTIFY]
    return {'groups': {key: group for part in parts for key, group in part['held'].items()},
            'all': {key: group for part in parts for key, group in part['groups'].items()},
            'size': sum(p['size'] for p in parts), 'wall': sum(p['wall'] for p in parts),
            'computed': sum(p['computed'] for p in parts),
            'workers': max(p['workers'] for p in parts),
            'vehicle_steps': sum(p['size'] * p['steps'] for p in parts)}


def figures_table(by: dict) -> str:
    """An estimator's figures by kind and noise level over its held runs (``groups``; of
    ``all``)."""
    rows, untimed = [], ('healthy', 'intermittent')
    for kind_name, at in sorted(by['all'], key=lambda key: (KINDS.index(key[0]), key[1])):
        g = _group(by, kind_name, at)
        if g is None:
            continue
        stuck = kind_name.startswith('stuck')
        total = by['all'][kind_name, at]['runs']
        rows.append([kind_name, str(at), f'all {total}' if stuck else f'{g["runs"]} of {total}',
                     # an intermittent fault is declared part by part, not to the end
                     '-' if kind_name in untimed else _ms(g['detection_median']),
                     '-' if kind_name in untimed else _ms(g['detection_p95']),
                     _share(g['isolated_all'] if kind_name == 'two rotors' else g['isolated']),
                     _share(g['alarms'] / g['runs']),
                     f'{g["k_error_rms"]:.3f}',
                     _share(g['kind_in_time']) if stuck else
                     (_share(g['parts_ok'] / g['parts']) if g['parts'] else '-'),
                     _share(g['tracks'])])
    return render_table(['fault', 'noise', 'held runs', 'detection median [ms]',
                         'detection p95 [ms]', 'isolated (a pair: both)',
                         'runs with a false alarm', 'k_hat RMS, last 2 s',
                         'stuck: kind in 400 ms; intermittent: parts in time', 'tracks'],
                        rows, markdown=True)


def _isolated(group: dict | None, label: str, share=_share) -> str:
    """The share of a group's runs of one label isolated, of how many ('-' without any)."""
    part = (group or {}).get('labels', {}).get(label)
    return '-' if part is None else f'{share(part["isolated"])} of {part["runs"]}'


def heading_rows(by: dict) -> list[list[str]]:
    """Per noise level, the share of held loss runs isolated by `mm` and `ekf`, split by
    the run's label."""
    levels = sorted(at for k, at in by['mm']['groups'] if k == 'loe')
    return [[str(at), *(_isolated(by[e]['groups'].get(('loe', at)), label)
                        for label in ('yes', 'without_yaw') for e in ('mm', 'ekf'))]
            for at in levels]


def isolation_by_heading(by: dict, estimator: str) -> str:
    """Where an estimator's loss isolation misses lie: in runs that could hold the heading
    or in runs that could not, and whether it meets the target on the former."""
    misses = dict.fromkeys(('yes', 'without_yaw', 'no'), 0)
    short, judged = [], 0
    for (kind_name, at), group in sorted(by['groups'].items()):
        if kind_name != 'loe':
            continue
        for label, part in group['labels'].items():
            if not math.isnan(part['isolated']):
                misses[label] += round(part['runs'] * (1.0 - part['isolated']))
        yes = group['labels'].get('yes')
        judged += yes is not None
        if yes is not None and yes['isolated'] < ISOLATION[at]:
            short.append(f'{at} ({yes["isolated"]:.1%} of {yes["runs"]})')
    total = sum(misses.values())
    text = (f'Of `{estimator}`\'s {total} held loss runs not isolated, '
            f'{misses["without_yaw"]} could not hover holding the heading and '
            f'{misses["yes"]} could')
    if not judged:
        return text + '; none of them could hold the heading.'
    return text + ('; where the heading could be held it meets the isolation target at every '
                   'noise level.' if not short else
                   '; where the heading could be held it still misses the isolation target '
                   'at noise ' + ', '.join(short) + '.')


def stuck_sentence(by: dict) -> str:
    """How many stuck-rotor runs could hover holding the heading, only with it turning, or
    not at all (their labels)."""
    groups = [g for (kind_name, _), g in by['all'].items() if kind_name.startswith('stuck')]
    counts = {label: sum(g['labels'].get(label, {}).get('runs', 0) for g in groups)
              for label in LABELS}
    return (f'A stuck rotor is judged on all its runs, within {_ms(STUCK_KIND[0])} ms of its '
            f'onset: of its {sum(counts.values())} runs {counts["yes"]} could hover holding '
            f'the heading, {counts["without_yaw"]} only with it turning and {counts["no"]} not '
            'at all.')


def law_rows(laws: dict) -> list[list[str]]:
    """One row per law flight: tracking where the heading could be held, holding where it
    could not, and where nothing could."""
    def cell(label: str, part: dict | None) -> str:
        if part is None:
            return '-'
        if label == 'yes':
            return f'{_share(part["tracks"])} of {part["runs"]}'
        after = part['leaves_after']
        return (f'{_share(part["held"])} of {part["runs"]}'
                + ('' if math.isnan(after) else f'; the others leave after {after:.2f} s'))
    return [[key, *(cell(label, laws[key].get(label)) for label in ('yes', 'without_yaw', 'no'))]
            for key in laws]


def holds_verdict(laws: dict) -> str:
    """The without_yaw runs' verdict: the active law on mm against HOLDS, beside the oracle
    and the passive law."""
    part = {key: laws[key].get('without_yaw') for key in laws}
    mm = part.get('active FT-SMC on `mm`')
    if mm is None:
        return 'No faulty run could hover only with the heading turning.'
    met = mm['held'] >= HOLDS
    verdict = (f'**Over the {mm["runs"]} faulty runs that could hover only with the heading '
               f'turning, the active FT-SMC on `mm` holds {_share(mm["held"])} for '
               f'{HOLD_FOR:g} s '
               f'({"meeting" if met else "short of"} the {HOLDS:.0%} asked)**; told the fault '
               f'(the oracle) it holds {_share(part[TOLD]["held"])}, the passive law '
               f'{_share(part["passive FT-SMC"]["held"])}.')
    why = mm.get('why')
    if not why or not why['lost']:
        return verdict
    return (f'{verdict} Of the {why["lost"]} it does not hold, the oracle holds '
            f'{why["told_held"]}' + (
                f': in {why["not_isolated"]} of those `mm` did not isolate the faulty rotor '
                f'(never declared it, or declared a healthy one beside it), in '
                f'{why["wrong_kind"]} it gave the right rotor the wrong kind, and in '
                f'{why["found"]} it found rotor and kind and the law lost the vehicle all the '
                'same.' if why['told_held'] else '.'))


def stuck_case_text(case: dict) -> str:
    """The stuck-rotor case: each law's time in the hold ball, the target on the active law
    on mm, and what mm declared."""
    passive, told = case['passive FT-SMC']['hold'], case['active FT-SMC, oracle']['hold']
    mm = case['active FT-SMC on `mm`']
    twice, least, share = STUCK_CASE
    met = mm['hold'] >= twice * passive and mm['hold'] >= least and mm['hold'] >= share * told
    times = ', '.join(f'{key} {c["hold"]:.2f} s' for key, c in case.items())
    declared = ('never declares rotor 4 stuck' if math.isnan(mm['declared']) else
                f'declares the rotor stuck {_ms(mm["declared"])} ms after the onset, at '
                f'{mm["thrust"]:.2f} N, '
                + ('and holds that to the end' if math.isnan(mm['released']) else
                   f'and releases it {_ms(mm["released"])} ms after the onset')
                + f'; its decisions change {mm["changes"]} '
                + ('time' if mm['changes'] == 1 else 'times') + ' after the onset')
    return (f'**Rotor 4 stuck at 2.1 N in hover (`hover_stuck`), time in the hold ball after '
            f'the onset: {times}. The active law on `mm` '
            + ('meets' if met else 'does not meet')
            + f' the target (at least {twice:g} times the passive law\'s, {least:g} s and '
            f'{share:.0%} of the oracle\'s).** `mm` {declared}. On a fault estimator the '
            'active law is given the estimated thrust of a rotor declared stuck, as the oracle '
            'gives it the injector\'s: it takes that thrust out of the allocation, and the mixer '
            'gives up yaw first.')


def cost_per_run_step(campaigns: dict, estimator: str) -> float:
    """What a run-step of ``estimator``'s certification cost [us] (wall x workers / steps),
    nan where some of its runs were resumed rather than flown."""
    by = merged(campaigns, estimator)
    return (by['wall'] * by['workers'] / by['vehicle_steps'] * 1e6
            if by['computed'] == by['size'] else math.nan)


def cost_rows(campaigns: dict) -> list[list[str]]:
    rows = []
    for estimator in ESTIMATORS:
        by = merged(campaigns, estimator)
        per_step = cost_per_run_step(campaigns, estimator)
        rows.append([f'`{estimator}`', str(by['size']),
                     f'{by["wall"]:.0f}' if by['computed'] else 'resumed',
                     str(by['workers']),
                     f'{per_step:.1f}' if math.isfinite(per_step) else '-'])
    return rows


def _tenths(value: float) -> str:
    return '-' if math.isnan(value) else f'{value:.1%}'


def inertia_rows(inertias: dict) -> list[list[str]]:
    """Per share of the model's inertias, the held runs and the share isolated: `mm` over
    all and by label, `ekf` over all."""
    by = inertias['by']
    return [[f'{float(scale):.2f}', str(group['runs']), _tenths(group['isolated']),
             _isolated(group, 'yes', _tenths), _isolated(group, 'without_yaw', _tenths),
             _tenths(by['ekf'][scale]['isolated']) if scale in by['ekf'] else '-']
            for scale, group in by['mm'].items()]


def inertia_verdict(inertias: dict, estimator: str = 'mm') -> str:
    """From which share of the model's inertias up an estimator isolates at least the noise-0
    target of the held loss runs at every share, and what it does below: how many it did not
    isolate at the lowest share, and of those how many had a healthy rotor declared."""
    target = ISOLATION[0]
    cells = sorted((float(scale), group) for scale, group in inertias['by'][estimator].items())
    meets = [group['isolated'] >= target for _, group in cells]
    # the lowest share from which every share up meets the target
    start = next((i for i in range(len(cells)) if all(meets[i:])), None)
    name, span = f'`{estimator}`', f'{cells[0][0]:.2f} to {cells[-1][0]:.2f}'
    if start == 0:
        least = min(group['isolated'] for _, group in cells)
        return (f'**{name} isolates at least {_share(target)} of the held loss runs at every '
                f'share of the model\'s inertias, {span}** (at least {_tenths(least)}).')
    lowest, low = cells[0]
    missed = int(round(low['runs'] * (1.0 - low['isolated'])))
    spinning = low.get('labels', {}).get('without_yaw')
    below = (f'{_tenths(low["isolated"])} at {lowest:.2f}'
             + (f' ({_tenths(spinning["isolated"])} of the runs that could hover only with the '
                'heading turning)' if spinning else '')
             + f'; of the {missed} runs not isolated there, {low["alarms"]} had a healthy '
             'rotor declared')
    if start is None:
        return (f'**{name} isolates fewer than {_share(target)} of the held loss runs at '
                f'{cells[-1][0]:.2f} of the model\'s inertias already**, and {below}.')
    least = min(group['isolated'] for _, group in cells[start:])
    return (f'**{name} isolates at least {_share(target)} of the held loss runs where the '
            f'plant\'s inertias are {cells[start][0]:.2f} of the model\'s or more** (at least '
            f'{_tenths(least)}), and fewer where they are smaller: {below}.')


def stated_rate_text(by: dict, stated: dict) -> str:
    """mm's runs with a false alarm per noise level against those its stated rate predicts
    (a run of ``tested`` s has one with probability 1 - exp(-rate tested)), and the rate the
    target's 0 in ALARM_RUNS asks for."""
    rate, tested = stated['false_alarm_rate'], stated['tested']
    cells = sorted((at, group) for (name, at), group in by['groups'].items() if name == 'healthy')
    expected = {at: group['runs'] * -math.expm1(-rate * tested) for at, group in cells}
    over = [str(at) for at, group in cells if group['alarms'] > expected[at]]
    per = ', '.join(f'{at}: {group["alarms"]} of {group["runs"]} ({expected[at]:.1f} expected)'
                    for at, group in cells)
    passing = math.exp(-rate * tested * ALARM_RUNS)
    implied = -math.log(STATED_PASS) / (ALARM_RUNS * tested)
    verdict = ('**At every noise level `mm` had no more runs with a false alarm than its stated '
               'rate predicts**' if not over else
               '**`mm` had more runs with a false alarm than its stated rate predicts at noise '
               f'level {", ".join(over)}**')
    return (f'`mm` is set for {rate:g} false alarms per second of healthy flight '
            f'(`false_alarm_rate`); a healthy run tests {tested:g} s after the warm-up. Runs '
            f'with a false alarm, per noise level: {per}. {verdict}. A detector at exactly that '
            f'rate would have none in {ALARM_RUNS} runs with probability {passing:.0%}: to meet '
            f'the target (0 in {ALARM_RUNS}) {STATED_PASS:.0%} of the time it would be set for '
            f'{implied:.1e} per second at most, and the stated rate is {rate / implied:.0f} '
            'times that.')


def settings_said(stated: dict) -> str:
    """Where each of mm's settings was chosen, with the isolation and the model errors it
    flies."""
    lead = stated['isolation_lead']
    isolation = (f'its isolation over several blocks (`isolation_lead` {lead:g}, '
                 f'`isolation_blocks` {stated["isolation_blocks"]}) on `fdi_tune` itself'
                 if lead > 0 else 'its isolation the best fit of the first block that '
                 'rejects healthy (`isolation_lead` 0: nothing to choose)')
    error = stated['angular_error']
    angular = (f'its gain on the angular accelerations (`angular_error` {error:g}) on '
               '`fdi_tune_inertia` (loss and ramp runs with the mass and each inertia drawn '
               'within 20 %, its own seeds)' if error > 0 else 'no gain on the angular '
               'accelerations (`angular_error` 0)')
    coupling = stated['coupling_error']
    coupled = (f'its correction of the inertias\' coupling (`coupling_error` {coupling:g}) on '
               '`fdi_tune_inertia` too' if coupling > 0 else 'no correction of the inertias\' '
               'coupling (`coupling_error` 0)')
    return ('None of the settings was chosen on these runs: `mm`\'s false-alarm rate is '
            'stated (`false_alarm_rate`), its noise floors, model error and release were '
            f'chosen by hand on hover runs like `fdi_tune`\'s, {isolation}, {angular}, '
            f'{coupled}, and `ekf`\'s threshold on `fdi_mc` and `fdi_healthy` (above).')


def render_certification(r: dict, drawn: set[str]) -> str:
    """The certification section from its numbers (``measure_certification``) and the
    figures ``drawn`` from them."""
    campaigns = r['campaigns']
    by = {estimator: merged(campaigns, estimator) for estimator in ESTIMATORS}
    checks = {estimator: targets(by[estimator], estimator, r['heavier'].get(estimator))
              for estimator in ('mm', 'ekf')}
    rows = [[name, asked, measured, 'yes' if ok else 'no', checks['ekf'][i][2],
             'yes' if checks['ekf'][i][3] else 'no']
            for i, (name, asked, measured, ok) in enumerate(checks['mm'])]
    mm = by['mm']
    wall_ok = mm['computed'] == mm['size'] and mm['wall'] <= WALL
    rows.append([f'the {mm["size"]}-run certification with `mm`', f'<= {WALL / 60:.0f} min',
                 f'{mm["wall"] / 60:.1f} min on {mm["workers"]} workers' if mm['computed']
                 else 'resumed', 'yes' if wall_ok else 'no', '-', '-'])
    met = {e: sum(ok for *_, ok in checks[e]) for e in checks}
    missed = [name for name, _, _, ok in checks['mm'] if not ok]
    tune = campaigns['fdi_tune']
    certify_text = ' '.join(f'`{name}`: {campaigns[name]["size"]} runs; '
                            f'{campaigns[name]["description"]}' for name in CERTIFY)
    verdict = (f'**On runs none of them was tuned on, `mm` meets {met["mm"]} of '
               f'{len(checks["mm"])} targets and `ekf` {met["ekf"]}.** '
               + ('Not met by `mm`: ' + '; '.join(missed) + '. ' if missed else '')
               + (f'The {mm["size"]}-run certification with `mm` took {mm["wall"] / 60:.1f} '
                  f'min on {mm["workers"]} workers, {"within" if wall_ok else "over"} the '
                  f'{WALL / 60:.0f} min asked. ' if mm['computed'] == mm['size'] else '')
               + settings_said(r['stated']))
    return '\n\n'.join([
        '## Fault detection certified on runs it was not tuned on',
        f'`fdi_tune`: {tune["size"]} runs; {tune["description"]} {certify_text} Each campaign '
        'is flown three times: the active FT-SMC on the oracle (told the injector\'s fault one '
        'period late), on `mm` and on `ekf` (the same runs, seeds and draws). Every figure '
        'and target is over the held runs: those the same run on the '
        f'oracle holds (tilt below {HELD_TILT:g} deg, altitude within {HELD_ALTITUDE:g} m, '
        f'at the end within {HELD_POSITION:g} m of the reference: a law told the fault keeps '
        'the vehicle; with a loss down to k = 0.5 on a vehicle up to 20 % heavier, many runs '
        'are lost whatever the estimator says, and what an estimator declares while the '
        'vehicle tumbles is not its test). ' + stuck_sentence(by['mm']),
        render_table(['estimator', 'fdi_certify runs', 'wall [s]', 'workers',
                      'cost per run-step (wall x workers / steps) [us]'],
                     cost_rows(campaigns), markdown=True),
        '### Against the targets',
        render_table(['target', 'asked', '`mm`', 'met', '`ekf`', 'met'], rows, markdown=True),
        verdict,
        stated_rate_text(by['mm'], r['stated']),
        '### Loss isolation and the heading',
        'Each run\'s label (docs/SCENARIOS.md, Recoverability) says from physics alone whether '
        'its vehicle could still hover holding its heading (`yes`) or only with the heading '
        'turning (`without_yaw`). The held loss runs by label:',
        render_table(['noise', '`yes`: `mm` isolated', '`ekf` isolated',
                      '`without_yaw`: `mm` isolated', '`ekf` isolated'],
                     heading_rows(by), markdown=True),
        ' '.join(isolation_by_heading(by[e], e) for e in ('mm', 'ekf')),
        '### Loss isolation and the inertias',
        f'`{INERTIA}`: {r["inertias"]["size"]} runs; {r["inertias"]["description"]} Flown on '
        '`mm`, `ekf` and the oracle (the held runs, as above), by the plant\'s inertias as a '
        'share of the model\'s:',
        render_table(['inertias / model', 'held runs', '`mm` isolated', '`mm`, `yes`',
                      '`mm`, `without_yaw`', '`ekf` isolated'], inertia_rows(r['inertias']),
                     markdown=True),
        inertia_verdict(r['inertias']),
        '### Whether anything could have saved the vehicle',
        'Each law over the faulty runs of `fdi_certify` and `fdi_certify_stuck`, their draws '
        f'and seeds flown for at least '
        f'{HOLD_FOR:g} s after the onset, by the runs\' label: where the heading could be '
        'held, the share that tracks; where it could only turn, and where nothing could hold '
        f'the vehicle level, the share held for {HOLD_FOR:g} s (never farther than '
        f'{HOLD_RADIUS:g} m from the reference horizontally or {HOLD_ALTITUDE:g} m vertically) '
        'and when the others left.',
        render_table(['law', '`yes`: tracks', f'`without_yaw`: held {HOLD_FOR:g} s',
                      f'`no`: held {HOLD_FOR:g} s'], law_rows(r['laws']), markdown=True),
        holds_verdict(r['laws']),
        stuck_case_text(r['stuck_case']),
        *([f'![hover_stuck: each law after the onset](figures/{STUCK_PNG})']
          if STUCK_PNG in drawn else []),
        '### `mm` on `fdi_certify`', figures_table(by['mm']),
        '### `ekf` on `fdi_certify`', figures_table(by['ekf']),
        '### `mm` on `fdi_tune`, the runs it was set on',
        figures_table({'groups': tune['by']['mm']['held'],
                       'all': tune['by']['mm']['groups']})])
