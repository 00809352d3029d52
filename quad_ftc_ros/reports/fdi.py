"""The fault-estimation section of docs/REPRODUCTION.md: the passive law, the active law on the
oracle and the active law on the effectiveness EKF side by side (the paper's scenarios and the
fault envelope), and the bundled FDI campaigns (fdi_mc with its threshold trade-off,
fdi_healthy, fdi_stuck) against the targets."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.laws import flown_by, fly
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.campaigns.sweeps import fault_envelope, k_grid, physical_bound
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.params import config_dir
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS, Scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.fdi import result_fdi_metrics, THRESHOLDS
from quad_ftc_ros.reports import figures, verdicts
from quad_ftc_ros.reports.tables import computed_phrase, ENVELOPE_HEADER, render_table

FAULTY = [name for name in PAPER_SCENARIOS if name != 'nominal'] + ['hover_fault']
WAYS = (('ftsmc', None), ('aftsmc', None), ('aftsmc', 'ekf'),
        ('aftsmc', 'mm'))                      # (law, estimator)
LEVEL_1_X = 0.01           # [m] the position std of noise level 1 (docs/SCENARIOS.md)
TARGET_DETECTION = (0.150, 0.300)     # [s] median and 95th percentile
TARGET_ISOLATION = 0.99
TARGET_K_ERROR = 0.05


def nees_band() -> tuple[float, float]:
    """The 95 % band of the NEES of one step's four k_hat when they are consistent (chi-square
    of 4 degrees of freedom, over 4): the loosest band the run's mean NEES could be held to."""
    from scipy.stats import chi2
    low, high = chi2.ppf([0.025, 0.975], 4) / 4
    return float(low), float(high)


def _label(law: str, estimator: str | None) -> str:
    return f'`{law}`' + (' on the oracle' if law == 'aftsmc' and estimator is None else
                         f' on `{estimator}`' if estimator else ' (passive)')


def flown(scenario: Scenario, law: str, estimator: str | None) -> Scenario:
    """The scenario flown by ``law`` on ``estimator`` (None: the oracle)."""
    scenario = flown_by(scenario, law)
    if estimator is None:
        return scenario
    return dataclasses.replace(scenario, estimator=parse_estimator(estimator, 'report'))


def three_way(config: ModelConfig) -> dict:
    """The faulty paper scenarios and hover_fault flown the three ways; by (scenario, way),
    (altitude dip, attitude peak, recovery, J, tracks, EKF detection time)."""
    scenarios = [flown(load_scenario(name), law, estimator)
                 for name in FAULTY for law, estimator in WAYS]
    runs = fly(scenarios, config)
    figures = {}
    for scenario, run in zip(scenarios, runs):
        way = (scenario.controller.name, None if scenario.estimator is None
               else scenario.estimator.name)
        estimation = result_fdi_metrics(run.result)
        detection = math.nan if estimation is None else estimation.detection_time
        figures[scenario.name, way] = (run.metrics.axes['z'].max_deviation,
                                       run.attitude_peak_deg, run.recovery_time, run.cost,
                                       run.tracks, detection)
    return figures


def three_way_table(figures: dict) -> str:
    rows = [[f'`{name}`', _label(*way), f'{dip:.3f}', f'{peak:.2f}', f'{recovery:.2f}',
             f'{cost:.2f}', 'yes' if tracks else 'no',
             '-' if math.isnan(detection) else f'{detection * 1e3:.0f}']
            for (name, way), (dip, peak, recovery, cost, tracks, detection) in figures.items()]
    header = ['scenario', 'law', 'altitude dip [m]', 'attitude peak after the fault [deg]',
              'recovery (1 cm) [s]', 'J', 'tracks', 'detection [ms]']
    return render_table(header, rows, markdown=True)


def _three_way_verdict(figures: dict) -> str:
    passive, oracle, *estimated = WAYS
    sentences = []
    for way in estimated:
        kept, wins, same_tracks = [], 0, True
        for name in FAULTY:
            p, o, e = (figures[name, w] for w in (passive, oracle, way))
            gain = p[0] - o[0]
            kept.append((name, (p[0] - e[0]) / gain if gain > 0 else math.nan))
            wins += e[0] < p[0]
            same_tracks &= (e[4] or not o[4])
        shares = [share for _, share in kept if math.isfinite(share)]
        least = min(shares) if shares else math.nan
        sentences.append(
            f'**The active law on `{way[1]}` keeps {least:.0%} or more of the oracle\'s gain in '
            f'altitude dip over the passive law, and has the smaller dip in {wins} of '
            f'{len(FAULTY)} faulty scenarios; it tracks wherever the oracle does: '
            f'{"yes" if same_tracks else "no"}.** Per scenario, the share of the oracle\'s '
            'gain kept: ' + ', '.join(f'`{n}` {s:.0%}' for n, s in kept) + '.')
    return ' '.join(sentences) + (
        ' The oracle is told the injector\'s exact fault one period late; the estimators '
        'learn it from the delayed feedback and the commanded thrusts, so the difference is '
        'what estimating costs.')


def _level(sensors) -> float:
    sensors = sensors if isinstance(sensors, dict) else json.loads(sensors)
    return round(sensors.get('noise', {}).get('x', 0.0) / LEVEL_1_X, 1)


def _faults(faults) -> list[dict]:
    return faults if isinstance(faults, list) else json.loads(faults)


def _kind(faults) -> str:
    faults = _faults(faults)
    return 'two rotors' if len(faults) > 1 else faults[0].get('kind', 'loe')


def _target_runs(runs: list[dict]) -> list[dict]:
    """The runs the detection targets speak of: one rotor's LOE, k <= 0.8, noise level <= 1."""
    return [r for r in runs if _kind(r['faults']) == 'loe' and _level(r['sensors']) <= 1
            and r['faults.0.k'] <= 0.8]


def run_campaigns(results_root: Path, config: ModelConfig) -> dict:
    """Run fdi_mc, fdi_healthy and fdi_stuck into ``results_root``: each campaign's size,
    cost and description, and its rows with what the section reads of them."""
    out = {}
    for name in ('fdi_mc', 'fdi_healthy', 'fdi_stuck'):
        campaign = load_campaign(str(config_dir() / 'campaigns' / f'{name}.yaml'))
        table, how = engine.completed(campaign, results_root / name, config)
        out[name] = {**how, 'description': campaign.description,
                     'rows': [_slim(row) for row in table.to_pylist()]}
    return out


ROW_KEYS = ('faults.0.k', 'faults.0.thrust', 'detection_time', 'convergence_time', 'isolated',
            'false_alarm', 'late_release', 'misclassified', 'k_error', 'nees', 'alarm_level',
            'detection_at', 'tracks')


def _slim(row: dict) -> dict:
    """What the section reads of a campaign row: its faults and its noise level's x where
    the campaign varies them, the FDI figures."""
    out = {key: _plain(row[key]) for key in ROW_KEYS if key in row}
    if 'faults' in row:
        out['faults'] = _faults(row['faults'])
    if 'sensors' in row:
        sensors = row['sensors'] if isinstance(row['sensors'], dict) else \
            json.loads(row['sensors'])
        out['sensors'] = {'noise': {'x': sensors.get('noise', {}).get('x', 0.0)}}
    return out


def _plain(value):
    return [float(v) for v in value] if isinstance(value, (list, tuple, np.ndarray)) else value


def campaigns_text(campaigns: dict, threshold: float, band: tuple[float, float]) -> str:
    """The Markdown of fdi_mc and fdi_healthy (tables, targets, verdicts) from their rows."""
    tables = {name: c['rows'] for name, c in campaigns.items()}
    rows, by = [], {}
    for run in tables['fdi_mc']:
        by.setdefault((_kind(run['faults']), _level(run['sensors'])), []).append(run)
    for (kind, level), runs in sorted(by.items()):
        detection = np.array([r['detection_time'] for r in runs])
        found = detection[np.isfinite(detection)]
        rows.append([kind, f'{level:g}', str(len(runs)),
                     f'{np.median(found) * 1e3:.0f}' if len(found) else '-',
                     f'{np.percentile(found, 95) * 1e3:.0f}' if len(found) else '-',
                     f'{len(found) / len(runs):.0%}',
                     f'{np.mean([r["isolated"] for r in runs]):.0%}',
                     f'{np.mean([r["false_alarm"] for r in runs]):.0%}',
                     f'{np.median([r["k_error"] for r in runs]):.3f}'])
    header = ['fault', 'noise level', 'runs', 'detection median [ms]', 'detection p95 [ms]',
              'detected', 'isolated', 'runs with a false alarm', 'k_hat error (median RMS)']
    target = _target_runs(tables['fdi_mc'])
    detection = np.array([r['detection_time'] for r in target])
    convergence = np.array([r['convergence_time'] for r in target])
    isolation = float(np.mean([r['isolated'] for r in target]))
    k_error = max(r['k_error'] for r in target)
    healthy = tables['fdi_healthy']
    alarms = int(sum(r['false_alarm'] for r in healthy))
    nees = float(np.median([r['nees'] for r in healthy]))
    median, p95 = float(np.median(detection)), float(np.percentile(detection, 95))
    settle, settle_p95 = float(np.median(convergence)), float(np.percentile(convergence, 95))
    met = [median <= TARGET_DETECTION[0] and p95 <= TARGET_DETECTION[1],
           settle <= TARGET_DETECTION[0] and settle_p95 <= TARGET_DETECTION[1],
           isolation >= TARGET_ISOLATION, alarms == 0, band[0] <= nees <= band[1],
           k_error <= TARGET_K_ERROR]
    targets = render_table(['target', 'asked', 'measured', 'met'], [
        [name, asked, measured, 'yes' if ok else 'no'] for (name, asked, measured), ok in zip([
            ('LOE k <= 0.8, noise <= 1: detection median / p95', '150 / 300 ms',
             f'{median * 1e3:.0f} / {p95 * 1e3:.0f} ms ({len(target)} runs)'),
            ('... convergence median / p95', '150 / 300 ms',
             f'{settle * 1e3:.0f} / {settle_p95 * 1e3:.0f} ms'),
            ('... isolation', '>= 99 %', f'{isolation:.0%}'),
            ('healthy, noise <= 1, gusts, mass +-10 %: false alarms', '0 in 100 runs',
             f'{alarms} in {len(healthy)} runs'),
            ('... NEES of k_hat', f'inside its 95 % band ({band[0]:.2f}-{band[1]:.2f})',
             f'median {nees:.2f}'),
            ('k_hat error (RMS, last 2 s of the run)', '<= 0.05', f'at most {k_error:.3f}')],
            met)], markdown=True)
    mc = campaigns['fdi_mc']
    level_2 = [r for r in tables['fdi_mc'] if _level(r['sensors']) >= 2]
    noisy_alarms = np.mean([r['false_alarm'] for r in level_2]) if level_2 else math.nan
    noisy_levels = sorted({_level(r['sensors']) for r in level_2})
    intermittent = [r for r in tables['fdi_mc'] if _kind(r['faults']) == 'intermittent'
                    and _level(r['sensors']) <= 1]
    flapping = np.mean([r['false_alarm'] for r in intermittent]) if intermittent else math.nan
    held = (float(np.median([r['late_release'] for r in intermittent])) if intermittent
            else math.nan)
    pairs = [r for r in tables['fdi_mc'] if _kind(r['faults']) == 'two rotors'
             and _level(r['sensors']) <= 1]
    second = next(_faults(r['faults'])[1] for r in tables['fdi_mc']
                  if _kind(r['faults']) == 'two rotors')
    pair_isolated = float(np.mean([r['isolated'] for r in pairs])) if pairs else math.nan
    pair_alarms = float(np.mean([r['false_alarm'] for r in pairs])) if pairs else math.nan
    text = (f'`fdi_mc`: {mc["size"]} runs ({computed_phrase(mc)}); {mc["description"]} '
            f'`fdi_healthy`: {len(healthy)} runs; {campaigns["fdi_healthy"]["description"]}')
    verdict = (f'**{sum(met)} of {len(met)} targets met.** The EKF finds a loss of 20 % or more '
               f'in {median * 1e3:.0f} ms (median) at noise level 1 or less, with '
               f'{alarms} false alarm{"" if alarms == 1 else "s"} in {len(healthy)} healthy '
               f'runs; at noise levels {noisy_levels[0]:g} to {noisy_levels[-1]:g}, '
               f'{noisy_alarms:.0%} of the runs see a false '
               f'alarm (its threshold, a loss of {threshold:g}, is set for level 1); an '
               f'intermittent fault, healthy for half of each period, shows a declaration '
               f'begun while the rotor was healthy in {flapping:.0%} of its runs at level 1 or '
               f'less, and holds a declaration on after a faulty part ended for '
               f'{held * 1e3:.0f} ms (median of each run\'s longest: a late release, not a '
               f'false alarm). With two rotors failing at the same instant (the second, '
               f'rotor {second["rotor"]}, at k = {second["k"]:g}), the first is isolated in '
               f'{pair_isolated:.0%} of the runs at level 1 '
               f'or less and a healthy rotor is declared in {pair_alarms:.0%}. The NEES of '
               f'k_hat (median {nees:.2f} in the healthy runs) is '
               f'{verdicts.nees_reading(nees, band)}'
               + (' (k_hat is clipped at 1, so where the vehicle is healthy it errs by less than '
                  'its σ says: an error censored at the bound; and its σ carries the random '
                  'walk that makes detection fast).' if nees < band[0] else '.')
               + f' The threshold, a loss of {threshold:g} (`msg_configs/estimators/ekf.yaml`), '
               'was chosen by hand on runs like these, and these are the runs it is judged on: '
               'no run here is held out from its choice.')
    return '\n\n'.join([text, render_table(header, rows, markdown=True), targets, verdict])


def envelopes(config: ModelConfig) -> dict:
    """The fault envelope (smallest tracking k per rotor, on paper_fig4_ftsmc's step and fault
    time) of the three ways, by way."""
    base = load_scenario('paper_fig4_ftsmc')
    ks = k_grid()
    return {way: fault_envelope(flown(base, *way), ks=ks, config=config) for way in WAYS}


def envelopes_table(by_way: dict, bound: float) -> str:
    rows = [[_label(*way), *(f'{env[r]:.2f}' for r in (1, 2, 3, 4)), f'{bound:.3f}']
            for way, env in by_way.items()]
    return render_table(['law', *ENVELOPE_HEADER], rows, markdown=True)


def _envelope_verdict(by_way: dict, figures_by_run: dict) -> str:
    _, oracle, *estimated = WAYS
    sentences = []
    for way in estimated:
        wider = [r for r in (1, 2, 3, 4) if by_way[way][r] > by_way[oracle][r] + 1e-9]
        runs_kept = all(figures_by_run[name, way][4] or not figures_by_run[name, oracle][4]
                        for name in FAULTY)
        holds = runs_kept and not wider
        sentences.append(
            f'**`aftsmc` on `{way[1]}` tracks wherever `aftsmc` on the oracle tracks, over the '
            f'paper\'s faulty scenarios and the envelope sweep: {"yes" if holds else "no"}.** '
            + ('Its envelope is the same or wider for every rotor.' if not wider else
               'Its envelope is narrower for rotor(s) ' + ', '.join(
                   f'{r} ({by_way[way][r]:.2f} against {by_way[oracle][r]:.2f})'
                   for r in wider) + '.'))
    return ' '.join(sentences)


def trade_off_numbers(runs: list[dict], healthy: list[dict]) -> dict:
    """The decision threshold's trade-off from fdi_mc's threshold sweeps (evaluation.fdi):
    per threshold of THRESHOLDS, detection of LOE k <= 0.8 at noise <= 1 (median, 95th
    percentile, share detected) and the share of runs with a false alarm."""
    quiet = [r for r in runs if _level(r['sensors']) <= 1]
    target = _target_runs(runs)
    # an intermittent fault's healthy half-periods count as false alarms by the definition;
    # the threshold's alarms are read on the other kinds
    steady = [r for r in quiet if _kind(r['faults']) != 'intermittent']
    detection = np.array([r['detection_at'] for r in target], dtype=float)
    with np.errstate(invalid='ignore'):        # inf - inf where the 95th is never detected
        p95 = [float(np.nan_to_num(np.percentile(column, 95), nan=math.inf))
               for column in detection.T]
    return {'thresholds': list(THRESHOLDS), 'steady_runs': len(steady),
            'healthy_runs': len(healthy),
            'median': [float(np.median(column)) for column in detection.T], 'p95': p95,
            'detected': [float(np.mean(np.isfinite(column))) for column in detection.T],
            'alarm_mc': [float(np.mean([r['alarm_level'] > h for r in steady]))
                         for h in THRESHOLDS],
            'alarm_healthy': [float(np.mean([r['alarm_level'] > h for r in healthy]))
                              for h in THRESHOLDS]}


TRADE_OFF_PNG = 'fdi_trade_off.png'


def trade_off_figure(sweep: dict, threshold: float, figures_dir: Path) -> Path:
    return figures.figure_trade_off(
        sweep['thresholds'], {'LOE k <= 0.8, noise <= 1: median': sweep['median'],
                              '... 95th percentile': sweep['p95']},
        {f'fdi_mc, noise <= 1 ({sweep["steady_runs"]} runs)': sweep['alarm_mc'],
         f'fdi_healthy ({sweep["healthy_runs"]} runs)': sweep['alarm_healthy']}, threshold,
        figures_dir / TRADE_OFF_PNG)


def trade_off(sweep: dict, threshold: float, drawn: set[str]) -> str:
    """The trade-off's table, figure link and verdict (``trade_off_numbers``)."""
    thresholds, median, p95 = sweep['thresholds'], sweep['median'], sweep['p95']
    alarm_mc, alarm_healthy = sweep['alarm_mc'], sweep['alarm_healthy']
    rows = [[f'{h:g}' + (' (in use)' if abs(h - threshold) < 1e-9 else ''),
             f'{m * 1e3:.0f}' if math.isfinite(m) else 'inf',
             f'{q * 1e3:.0f}' if math.isfinite(q) else 'inf',
             f'{sweep["detected"][i]:.0%}', f'{alarm_mc[i]:.0%}', f'{alarm_healthy[i]:.0%}']
            for i, (h, m, q) in enumerate(zip(thresholds, median, p95))]
    table = render_table(['threshold', 'detection median [ms]', 'detection p95 [ms]',
                          'detected', 'fdi_mc runs with a false alarm',
                          'fdi_healthy runs with a false alarm'], rows, markdown=True)
    clean = [i for i in range(len(thresholds)) if alarm_mc[i] == 0 and alarm_healthy[i] == 0]
    if clean:
        i = clean[0]
        lowest = thresholds[i]
        where = ('that one' if abs(lowest - threshold) < 1e-9 else
                 'above it' if threshold > lowest else 'below it')
        verdict = (f'**The lowest threshold without a false alarm in either campaign at noise '
                   f'level 1 or less is {lowest:g}, where detection takes '
                   f'{median[i] * 1e3:.0f} ms (median) and {p95[i] * 1e3:.0f} ms (95th '
                   f'percentile); the threshold in use, {threshold:g}, is {where}.**')
    else:
        verdict = ('**No threshold up to '
                   f'{thresholds[-1]:g} is free of false alarms at noise level 1 or less.**')
    return '\n\n'.join([
        'Each run of `fdi_mc` records its threshold sweep: the largest loss 1 - k_hat held '
        'over the dwell on a rotor while it was healthy (a lower threshold would have raised '
        'a false alarm there), and the time to the first declaration of the faulty rotor at '
        'each threshold. So one campaign gives the whole trade-off (the EKF\'s test with '
        '`confidence` 0; a first declaration, not yet "stays declared").',
        table, *([f'![trade-off](figures/{TRADE_OFF_PNG})'] if TRADE_OFF_PNG in drawn else []),
        verdict])


def stuck(runs: list[dict], hover_thrust: float) -> str:
    """What the EKF makes of a stuck rotor, from fdi_stuck."""
    rows = []
    for level in sorted({_level(r['sensors']) for r in runs}):
        here = [r for r in runs if _level(r['sensors']) == level]
        rows.append([f'{level:g}', str(len(here)),
                     f'{np.mean(np.isfinite([r["detection_time"] for r in here])):.0%}',
                     f'{np.mean([r["isolated"] for r in here]):.0%}',
                     f'{np.mean([r["false_alarm"] for r in here]):.0%}',
                     f'{np.mean([r["tracks"] for r in here]):.0%}'])
    table = render_table(['noise level', 'runs', 'stuck rotor declared to the end',
                          'isolated', 'another rotor declared', 'tracks'], rows,
                         markdown=True)
    below = [r for r in runs if r['faults.0.thrust'] < hover_thrust]
    above = [r for r in runs if r['faults.0.thrust'] >= hover_thrust]
    found_below = float(np.mean([np.isfinite(r['detection_time']) for r in below]))
    found_above = float(np.mean([np.isfinite(r['detection_time']) for r in above]))
    tracks = float(np.mean([r['tracks'] for r in runs]))
    others = float(np.mean([r['false_alarm'] for r in runs]))
    return '\n\n'.join([table, (
        f'**A stuck rotor is declared to the end in {found_below:.0%} of the runs that stick '
        f'it below hover thrust and in {found_above:.0%} of those above, a healthy rotor is '
        f'declared as well in {others:.0%} of all {len(runs)} runs, and {tracks:.0%} of them '
        'track.** The EKF models a loss of effectiveness: a stuck thrust '
        'is none, since the commands move and the thrust does not, so k_hat follows their '
        'ratio (above 1 it is clipped at 1 and nothing is declared), and the allocation it '
        'hands the law is wrong by as much. A stuck rotor needs its own hypothesis in the '
        'filter (a thrust state), which this one does not have.')])


def measure_fdi(figures_dir: Path, results_root: Path, config: ModelConfig) -> dict:
    """Fly the three ways and their envelopes, run the FDI campaigns into ``results_root``,
    draw the trade-off into ``figures_dir``; the numbers."""
    print('fault estimation: three ways, envelopes, fdi_mc, fdi_healthy, fdi_stuck '
          '(in process, Dask)', flush=True)
    campaigns = run_campaigns(results_root, config)
    threshold = parse_estimator('ekf', 'report').params.threshold
    sweep = trade_off_numbers(campaigns['fdi_mc']['rows'], campaigns['fdi_healthy']['rows'])
    trade_off_figure(sweep, threshold, figures_dir)
    return {'three_way': three_way(config), 'envelopes': envelopes(config),
            'bound': physical_bound(config), 'campaigns': campaigns, 'threshold': threshold,
            'trade_off': sweep, 'nees_band': nees_band(),
            'hover_thrust': config.vehicle.hover_thrust}


def render_fdi(r: dict, drawn: set[str]) -> str:
    """The fault-estimation section from its numbers (``measure_fdi``)."""
    figures_by_run, by_way, campaigns = r['three_way'], r['envelopes'], r['campaigns']
    return '\n\n'.join([
        '## Active fault tolerance without an oracle',
        'The passive FT-SMC, the active FT-SMC told the injector\'s exact fault one period late '
        '(the oracle), and the active FT-SMC on the effectiveness EKF and on the '
        'multiple-model estimator (docs/ESTIMATORS.md), which see only the delayed feedback '
        'and the commanded thrusts. In process (the graph gives the same numbers: tested, and '
        'the golden bags `hover_fault_ekf` and `hover_fault_mm`).',
        three_way_table(figures_by_run), _three_way_verdict(figures_by_run),
        'Fault envelope of each (smallest k per rotor that still tracks, on '
        '`paper_fig4_ftsmc`\'s step and fault time):',
        envelopes_table(by_way, r['bound']), _envelope_verdict(by_way, figures_by_run),
        '### The FDI campaigns', campaigns_text(campaigns, r['threshold'], r['nees_band']),
        '### The decision threshold', trade_off(r['trade_off'], r['threshold'], drawn),
        '### A stuck rotor (`fdi_stuck`)',
        stuck(campaigns['fdi_stuck']['rows'], r['hover_thrust'])])
