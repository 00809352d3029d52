"""The fault-estimation section of docs/REPRODUCTION.md: the passive law, the active law on the
oracle and the active law on the effectiveness EKF side by side, and the bundled FDI campaigns
(fdi_mc, fdi_healthy) against the targets."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.laws import fly
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.params import config_dir, ModelConfig
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS
from quad_ftc_ros.evaluation.fdi import result_fdi_metrics
from quad_ftc_ros.reports.tables import render_table

FAULTY = [name for name in PAPER_SCENARIOS if name != 'nominal'] + ['hover_fault']
WAYS = (('ftsmc', None), ('aftsmc', None), ('aftsmc', 'ekf'))    # (law, estimator)
LEVEL_1_X = 0.01           # [m] the position std of noise level 1 (docs/SCENARIOS.md)
TARGET_DETECTION = (0.150, 0.300)     # [s] median and 95th percentile
TARGET_ISOLATION = 0.99
TARGET_K_ERROR = 0.05


def _label(law: str, estimator: str | None) -> str:
    return f'`{law}`' + (' on the oracle' if law == 'aftsmc' and estimator is None else
                         f' on `{estimator}`' if estimator else ' (passive)')


def three_way(config: ModelConfig) -> tuple[str, dict]:
    """The faulty paper scenarios and hover_fault flown the three ways; Markdown and, by
    (scenario, way), (altitude dip, attitude peak, recovery, J, tracks, detection)."""
    scenarios = []
    for name in FAULTY:
        for law, estimator in WAYS:
            scenario = load_scenario(name, controller=law)
            if estimator is not None:
                scenario = dataclasses.replace(scenario,
                                               estimator=parse_estimator(estimator, 'report'))
            scenarios.append(scenario)
    runs = fly(scenarios, config)
    figures, rows = {}, []
    for scenario, run in zip(scenarios, runs):
        way = (scenario.controller.name, None if scenario.estimator is None
               else scenario.estimator.name)
        estimation = result_fdi_metrics(run.result)
        detection = math.nan if estimation is None else estimation.detection_time
        dip = run.metrics.axes['z'].max_deviation
        figures[scenario.name, way] = (dip, run.attitude_peak_deg, run.recovery_time, run.cost,
                                       run.tracks, detection)
        rows.append([f'`{scenario.name}`', _label(*way), f'{dip:.3f}',
                     f'{run.attitude_peak_deg:.2f}', f'{run.recovery_time:.2f}',
                     f'{run.cost:.2f}', 'yes' if run.tracks else 'no',
                     '-' if math.isnan(detection) else f'{detection * 1e3:.0f}'])
    header = ['scenario', 'law', 'altitude dip [m]', 'attitude peak after the fault [deg]',
              'recovery (1 cm) [s]', 'J', 'tracks', 'EKF detection [ms]']
    return render_table(header, rows, markdown=True), figures


def _three_way_verdict(figures: dict) -> str:
    passive, oracle, estimated = WAYS
    kept, wins, same_tracks = [], 0, True
    for name in FAULTY:
        p, o, e = (figures[name, way] for way in (passive, oracle, estimated))
        gain = p[0] - o[0]
        kept.append((name, (p[0] - e[0]) / gain if gain > 0 else math.nan))
        wins += e[0] < p[0]
        same_tracks &= (e[4] or not o[4])
    shares = [share for _, share in kept if math.isfinite(share)]
    least = min(shares) if shares else math.nan
    return (f'**The active law on the EKF keeps {least:.0%} or more of the oracle\'s gain in '
            f'altitude dip over the passive law, and has the smaller dip in {wins} of '
            f'{len(FAULTY)} faulty scenarios; it tracks wherever the oracle does: '
            f'{"yes" if same_tracks else "no"}.** Per scenario, the share of the oracle\'s gain '
            'kept: ' + ', '.join(f'`{n}` {s:.0%}' for n, s in kept) + '. The oracle is told '
            'the injector\'s exact fault one period late; the EKF learns it from the delayed '
            'feedback and the commanded thrusts, so the difference is what estimating costs.')


def _level(sensors) -> float:
    sensors = sensors if isinstance(sensors, dict) else json.loads(sensors)
    return round(sensors.get('noise', {}).get('x', 0.0) / LEVEL_1_X, 1)


def _kind(faults) -> str:
    faults = faults if isinstance(faults, list) else json.loads(faults)
    return 'two rotors' if len(faults) > 1 else faults[0].get('kind', 'loe')


def campaigns(results_root: Path, config: ModelConfig) -> str:
    """Run fdi_mc and fdi_healthy into ``results_root``; their tables, targets and verdicts."""
    done = {}
    tables = {}
    for name in ('fdi_mc', 'fdi_healthy'):
        campaign = load_campaign(str(config_dir() / 'campaigns' / f'{name}.yaml'))
        folder = results_root / name
        done[name] = (campaign, engine.run_campaign(campaign, folder, config, resume=True))
        tables[name] = engine.read_results(folder).to_pylist()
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
    target = [r for r in tables['fdi_mc'] if _kind(r['faults']) == 'loe'
              and _level(r['sensors']) <= 1 and r['faults.0.k'] <= 0.8]
    detection = np.array([r['detection_time'] for r in target])
    convergence = np.array([r['convergence_time'] for r in target])
    isolation = float(np.mean([r['isolated'] for r in target]))
    k_error = max(r['k_error'] for r in target)
    healthy = tables['fdi_healthy']
    alarms = int(sum(r['false_alarm'] for r in healthy))
    nees = float(np.median([r['nees'] for r in healthy]))
    median, p95 = float(np.median(detection)), float(np.percentile(detection, 95))
    met = [median <= TARGET_DETECTION[0] and p95 <= TARGET_DETECTION[1],
           isolation >= TARGET_ISOLATION, alarms == 0, k_error <= TARGET_K_ERROR]
    targets = render_table(['target', 'asked', 'measured', 'met'], [
        ['LOE k <= 0.8, noise <= 1: detection median / p95', '150 / 300 ms',
         f'{median * 1e3:.0f} / {p95 * 1e3:.0f} ms ({len(target)} runs)',
         'yes' if met[0] else 'no'],
        ['... convergence median / p95', '150 / 300 ms',
         f'{np.median(convergence) * 1e3:.0f} / {np.percentile(convergence, 95) * 1e3:.0f} ms',
         'yes' if np.median(convergence) <= 0.15 and np.percentile(convergence, 95) <= 0.3
         else 'no'],
        ['... isolation', '>= 99 %', f'{isolation:.0%}', 'yes' if met[1] else 'no'],
        ['healthy, noise <= 1, gusts, mass +-10 %: false alarms', '0 in 100 runs',
         f'{alarms} in {len(healthy)} runs', 'yes' if met[2] else 'no'],
        ['... NEES of k_hat', 'inside its 95 % band', f'median {nees:.2f}',
         'no (conservative)' if nees < 0.5 else 'see the value'],
        ['k_hat error (RMS, last 2 s of the run)', '<= 0.05', f'at most {k_error:.3f}',
         'yes' if met[3] else 'no']], markdown=True)
    mc, mc_done = done['fdi_mc']
    level_2 = [r for r in tables['fdi_mc'] if _level(r['sensors']) >= 2]
    noisy_alarms = np.mean([r['false_alarm'] for r in level_2]) if level_2 else math.nan
    intermittent = [r for r in tables['fdi_mc'] if _kind(r['faults']) == 'intermittent'
                    and _level(r['sensors']) <= 1]
    flapping = np.mean([r['false_alarm'] for r in intermittent]) if intermittent else math.nan
    threshold = parse_estimator('ekf', 'report').params.threshold
    text = (f'`fdi_mc`: {mc.size} runs ({mc_done["computed"]} computed in '
            f'{mc_done["wall"]:.0f} s on {mc_done["workers"]} workers); {mc.description} '
            f'`fdi_healthy`: {len(healthy)} runs; {done["fdi_healthy"][0].description}')
    verdict = (f'**{sum(met)} of {len(met)} targets met.** The EKF finds a loss of 20 % or more '
               f'in {median * 1e3:.0f} ms (median) at noise level 1 or less, with '
               f'{alarms} false alarm{"" if alarms == 1 else "s"} in {len(healthy)} healthy '
               f'runs; at noise levels 2 and 4, {noisy_alarms:.0%} of the runs see a false '
               f'alarm (its threshold, a loss of {threshold:g}, is set for level 1); an '
               f'intermittent fault, healthy for half of each period, shows alarms in '
               f'{flapping:.0%} of its runs at level 1 or less (the rotor declared while it is '
               f'healthy again). A loss below the threshold (k above {1 - threshold:g}) is never '
               'declared, by design.')
    return '\n\n'.join([text, render_table(header, rows, markdown=True), targets, verdict])


def stuck_run(config: ModelConfig) -> str:
    """What the EKF makes of a stuck rotor (no loss of effectiveness it can represent)."""
    scenario = dataclasses.replace(
        load_scenario('paper_fig4_aftsmc_ekf'), duration=8.0,
        faults=(Fault(rotor=1, kind='stuck', thrust=1.2, start=2.0),))
    result = simulate(scenario, config)
    declared = [i + 1 for i in range(4) if result.fault_decision[:, i].any()]
    k_end = result.fault_estimate[-1]
    return (f'A rotor stuck at 1.2 N (rotor 1 from t = 2 s, the active law on the EKF): the EKF '
            f'declares rotor(s) {", ".join(map(str, declared)) or "none"} and ends at k_hat = '
            f'{", ".join(f"{k:.2f}" for k in k_end)} (rotors 1-4). A stuck thrust is no '
            'effectiveness: the commands move and the thrust does not, so k_hat follows the '
            'ratio of the two and the allocation it hands the law is wrong by as much.')


def fdi_section(results_root: Path, config: ModelConfig) -> str:
    """The whole section."""
    print('fault estimation: three ways, fdi_mc, fdi_healthy (in process, Dask)', flush=True)
    table, figures = three_way(config)
    return '\n\n'.join([
        '## Active fault tolerance without an oracle',
        'The passive FT-SMC, the active FT-SMC told the injector\'s exact fault one period late '
        '(the oracle), and the active FT-SMC on the effectiveness EKF (docs/ESTIMATORS.md), '
        'which sees only the delayed feedback and the commanded thrusts. In process (the graph '
        'gives the same numbers: tested, and the golden bag `hover_fault_ekf`).',
        table, _three_way_verdict(figures),
        '### The FDI campaigns', campaigns(results_root, config),
        '### A stuck rotor', stuck_run(config)])
