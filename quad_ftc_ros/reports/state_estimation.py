"""The state-estimation section of docs/REPRODUCTION.md: the paper's scenarios flown on the rig's
sensors (the bundled suite of ``hover_fault_suite`` and the inertial EKF) instead of the true
state: the estimation error, the paper's three claims and the fault envelope measured again,
each sensor fault's effect, and fault detection on estimated states."""

from __future__ import annotations

import dataclasses

import numpy as np

from quad_ftc_ros.campaigns.sweeps import fault_envelope, physical_bound
from quad_ftc_ros.core.closed_loop import Result, simulate
from quad_ftc_ros.core.controllers.fallback import FallbackParams
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS, Scenario
from quad_ftc_ros.core.sensors import SensorModel
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.criteria import FINAL_ERROR_LIMIT, tracks, transient_cost
from quad_ftc_ros.evaluation.fdi import result_fdi_metrics
from quad_ftc_ros.evaluation.metrics import result_metrics
from quad_ftc_ros.evaluation.state_estimation import GROUPS, result_state_estimation_metrics
from quad_ftc_ros.reports import verdicts
from quad_ftc_ros.reports.tables import ENVELOPE_HEADER, render_table

SUITE_SCENARIO = 'hover_fault_suite'     # whose sensors and estimator the section flies on
# The envelope's k grid on the estimate (a run on the suite costs ~15x one on the true state):
# coarse where every law tracks, 0.01 near the bound.
ENVELOPE_KS = (1.0, 0.9, 0.8, 0.75, 0.7, 0.69, 0.68, 0.67, 0.66, 0.65, 0.64, 0.63, 0.62,
               0.61, 0.60)
SENSOR_FAULT_START = 2.0       # [s] on a hover (no rotor fault) on the suite
SENSOR_FAULT_DURATION = 10.0   # [s]
SENSOR_FAULTS = (
    ('gyro z bias step 0.05 rad/s', [{'sensor': 'imu', 'kind': 'bias_step',
                                      'channel': 'gyro_z', 'value': 0.05}]),
    ('accelerometer z bias step 0.5 m/s^2', [{'sensor': 'imu', 'kind': 'bias_step',
                                              'channel': 'accel_z', 'value': 0.5}]),
    ('IMU outage 50 ms', [{'sensor': 'imu', 'kind': 'outage', 'end': 2.05}]),
    ('mocap frozen 1 s', [{'sensor': 'mocap', 'kind': 'freeze', 'end': 3.0}]),
    ('mocap outage 0.5 s', [{'sensor': 'mocap', 'kind': 'outage', 'end': 2.5}]),
    ('mocap lost for good', [{'sensor': 'mocap', 'kind': 'outage'}]),
)


def on_the_rig(scenario: Scenario, suite_from: Scenario, faults=()) -> Scenario:
    """``scenario`` flown on the sensors and the state estimator of ``suite_from`` (with its
    seed), plus ``faults`` (sensor faults in scenario syntax); the v2 noise model off."""
    suite = suite_from.suite.with_faults(list(faults), 'report') if faults else suite_from.suite
    return dataclasses.replace(scenario, suite=suite, state_estimator=suite_from.state_estimator,
                               seed=suite_from.seed, sensors=SensorModel())


def _settle(result: Result) -> float:
    metrics = result_metrics(result)
    return max(metrics.axes[a].settling_time for a in ('x', 'y'))


def _final(result: Result) -> float:
    metrics = result_metrics(result)
    return max(metrics.axes[a].final_error for a in ('x', 'y'))


def run_figures(result: Result) -> dict:
    """What the claims read of a run: J, the slower settling and larger final error of x and
    y, and whether it tracks."""
    return {'cost': transient_cost(result), 'settle': _settle(result),
            'final': _final(result), 'tracks': bool(tracks(result))}


def estimation_errors(results: dict[str, Result]) -> dict:
    """The estimation error of each run: RMS and peak per state."""
    out = {}
    for name, result in results.items():
        metrics = result_state_estimation_metrics(result)
        out[name] = {'rms': [float(v) for v in metrics.rms],
                     'peak': [float(v) for v in metrics.peak]}
    return out


def errors_table(errors: dict) -> str:
    """The estimation error of each run, the largest axis of each group."""
    rows = []
    for name, metrics in errors.items():
        cells = [f'{max(metrics["rms"][i] for i in index) * scale:.2f} / '
                 f'{max(metrics["peak"][i] for i in index) * scale:.2f}'
                 for _, index, _, scale in GROUPS]
        rows.append([f'`{name}`', *cells])
    header = ['scenario', *(f'{label} RMS / peak [{unit}]' for label, _, unit, _ in GROUPS)]
    return render_table(header, rows, markdown=True)


def claims(truth: dict[str, dict], estimated: dict[str, dict], final_limit: float,
           mocap_latency: float) -> tuple[str, str]:
    """The claims table (true state against the estimate, ``run_figures`` per scenario) and
    the verdict sentences."""
    rows = []
    for name in PAPER_SCENARIOS:
        a, b = truth[name], estimated[name]
        rows.append([f'`{name}`', f'{a["cost"]:.2f}', f'{b["cost"]:.2f}',
                     f'{a["settle"]:.2f}', f'{b["settle"]:.2f}',
                     'yes' if a['tracks'] else 'no', 'yes' if b['tracks'] else 'no'])
    table = render_table(['scenario', 'J, true state', 'J, estimate',
                          'settling x/y, true state [s]', 'settling x/y, estimate [s]',
                          'tracks, true state', 'tracks, estimate'], rows, markdown=True)

    def holds(runs: dict[str, dict]) -> tuple[bool, bool, bool]:
        ftsmc, inferior, dsf = (runs[n] for n in ('paper_fig4_ftsmc', 'delayed_inferior',
                                                  'paper_fig4_dsf'))
        one = verdicts.tracking_claim(ftsmc['settle'], [ftsmc['final']], final_limit) == 'Holds'
        two = inferior['cost'] > ftsmc['cost']
        three = dsf['cost'] < ftsmc['cost'] and dsf['settle'] < ftsmc['settle']
        return one, two, three
    on_truth, on_estimate = holds(truth), holds(estimated)
    words = ('SMC holds tracking under the LOE fault', 'twice the Table I delays degrade it',
             'the Table I delays improve the transient (J and settling)')
    same = sum(a == b for a, b in zip(on_truth, on_estimate))
    ftsmc, dsf = estimated['paper_fig4_ftsmc'], estimated['paper_fig4_dsf']
    sentence = (
        f'**On the estimate, {same} of the 3 claims come out as on the true state.** '
        + ' '.join(f'{i + 1}. {w}: {"holds" if e else "does not hold"} on the estimate '
                   f'({"holds" if t else "does not hold"} on the true state).'
                   for i, (w, t, e) in enumerate(zip(words, on_truth, on_estimate)))
        + f' On the estimate J is {ftsmc["cost"]:.2f} without DSF and '
        f'{dsf["cost"]:.2f} with it; the Table I delays act on top of the estimator\'s '
        f'own latency (the mocap\'s {mocap_latency * 1000:g} ms, bridged by the IMU).')
    return table, sentence


def envelopes(config: ModelConfig, suite_from: Scenario) -> dict:
    """The fault envelope of ftsmc on paper_fig4_ftsmc, true state against the estimate."""
    base = load_scenario('paper_fig4_ftsmc')
    return {'truth': fault_envelope(base, ks=ENVELOPE_KS, config=config),
            'estimate': fault_envelope(on_the_rig(base, suite_from), ks=ENVELOPE_KS,
                                       config=config),
            'bound': physical_bound(config), 'ks': ENVELOPE_KS}


def envelopes_text(r: dict) -> tuple[str, str]:
    truth, estimate, bound = r['truth'], r['estimate'], r['bound']
    rows = [[label, *(f'{env[k]:.2f}' for k in (1, 2, 3, 4)), f'{bound:.3f}']
            for label, env in (('true state', truth), ('estimate (`ekf` on the suite)',
                                                       estimate))]
    narrower = [k for k in (1, 2, 3, 4) if not estimate[k] <= truth[k] + 1e-9]
    sentence = ('**On the estimate the envelope is '
                + ('the same as on the true state for every rotor' if not narrower and all(
                    abs(estimate[k] - truth[k]) < 1e-9 for k in truth) else
                   'no narrower than on the true state' if not narrower else
                   'narrower for rotor(s) ' + ', '.join(
                       f'{k} ({estimate[k]:.2f} against {truth[k]:.2f})' for k in narrower))
                + f'** (grid {", ".join(f"{k:g}" for k in r["ks"])}).')
    return render_table(['feedback', *ENVELOPE_HEADER], rows, markdown=True), sentence


def sensor_faults(config: ModelConfig, suite_from: Scenario) -> dict:
    """Each sensor fault alone on a hover on the suite (hover_fault_suite without its rotor
    fault, 10 s), against the run without one: per label its figures."""
    hover = dataclasses.replace(suite_from, faults=(), duration=SENSOR_FAULT_DURATION)
    runs = {'none': simulate(hover, config)}
    for label, faults in SENSOR_FAULTS:
        timed = [{**f, 'start': SENSOR_FAULT_START} for f in faults]
        runs[label] = simulate(on_the_rig(hover, suite_from, timed), config)
    period = hover.period_ns / 1e9
    out = {}
    for label, result in runs.items():
        metrics = result_state_estimation_metrics(result)
        after = result.t >= SENSOR_FAULT_START
        error = result.state_estimate[after] - result.state[after]
        out[label] = {
            'deviation': float(np.max(np.linalg.norm(result.state[after][:, [0, 2, 4]],
                                                     axis=1))),
            'position': float(np.max(np.linalg.norm(error[:, [0, 2, 4]], axis=1))),
            'attitude': float(np.max(np.abs(error[:, [6, 8, 10]]))),
            'raised': {w: float(onset) for w, (onset, _) in metrics.warnings.items()
                       if onset >= SENSOR_FAULT_START},
            'stale_time': float(metrics.stale_time), 'tracks': bool(tracks(result)),
            'stale_after': (float(result.t[np.argmax(result.stale)] - SENSOR_FAULT_START)
                            if result.stale.any() else None),
            'stale_flown': float(result.stale.sum() * period)}
    return {'runs': out, 'start': SENSOR_FAULT_START,
            'kinds': {label: faults[0]['kind'] for label, faults in SENSOR_FAULTS},
            'max_position_std': FallbackParams().max_position_std}


def sensor_faults_text(r: dict) -> tuple[str, str]:
    runs, start, kinds = r['runs'], r['start'], r['kinds']
    rows, named, silent = [], [], []
    for label, run in runs.items():
        if label != 'none':
            (named if run['raised'] else silent).append(label)
        rows.append([label, f'{run["deviation"]:.3f}', f'{run["position"] * 1e3:.1f}',
                     f'{run["attitude"] * 1e3:.1f}',
                     ', '.join(f'{w} ({t:.3f} s)' for w, t in run['raised'].items()) or '-',
                     f'{run["stale_time"]:.2f}', 'yes' if run['tracks'] else 'no'])
    table = render_table([f'sensor fault (from {start:g} s)',
                          f'largest distance from the hover point after {start:g} '
                          's [m]', 'position error peak [mm]', 'attitude error peak [mrad]',
                          'warnings (first onset)', 'stale: fallback flown [s]', 'tracks'],
                         rows, markdown=True)
    kept = sum(runs[label]['tracks'] for label in kinds)
    bias = [label for label, kind in kinds.items() if kind == 'bias_step']
    sentence = (f'**{len(named)} of {len(kinds)} sensor faults raise a named warning'
                + (f' ({", ".join(silent)} none)' if silent else '')
                + f', and the vehicle keeps its hover through {kept} of them.** '
                'A bias step is neither a frozen nor a missing stream: the filter takes it into '
                'its bias estimate (a random walk of `gyro_bias_walk`, `accel_bias_walk`); what '
                'it raises is the poses it rejects while it has not ('
                + '; '.join(f'{label}: {", ".join(runs[label]["raised"]) or "nothing"}'
                            for label in bias) + ').'
                + ''.join(f' With the {label}, the estimate went stale (position 1-sigma over '
                          f'{r["max_position_std"]:g} m) '
                          f'{runs[label]["stale_after"]:.1f}'
                          ' s after the last fix, and the fallback (equal thrust, a slow '
                          f'descent) flew the last {runs[label]["stale_flown"]:.1f} s.'
                          for label in kinds if runs[label]['stale_after'] is not None))
    return table, sentence


FDI_SCENARIOS = ('hover_fault_ekf', 'paper_fig4_aftsmc_ekf')


def fdi_on_estimates(config: ModelConfig, suite_from: Scenario) -> dict:
    """The fault EKF on the state EKF's estimate, against it on the true state."""
    out = {}
    for name in FDI_SCENARIOS:
        base = load_scenario(name)
        for label, scenario in (('true state', base),
                                ('estimate', on_the_rig(base, suite_from))):
            result = simulate(scenario, config)
            fdi = result_fdi_metrics(result)
            out[name, label] = {'detection': fdi.detection_time, 'isolated': bool(fdi.isolated),
                                'false_alarm': bool(fdi.false_alarm), 'k_error': fdi.k_error,
                                'tracks': bool(tracks(result))}
    return out


def fdi_on_estimates_text(runs: dict) -> tuple[str, str]:
    rows = [[f'`{name}`', label, f'{run["detection"] * 1e3:.0f}',
             'yes' if run['isolated'] else 'no', 'yes' if run['false_alarm'] else 'no',
             f'{run["k_error"]:.3f}', 'yes' if run['tracks'] else 'no']
            for (name, label), run in runs.items()]
    table = render_table(['scenario', 'feedback', 'detection [ms]', 'isolation',
                          'false alarm', 'k_hat error (RMS, last 2 s)', 'tracks'], rows,
                         markdown=True)
    slower = max(runs[n, 'estimate']['detection'] - runs[n, 'true state']['detection']
                 for n in FDI_SCENARIOS)
    pace = ('as fast as on the true state' if slower <= 0.0 else
            f'at most {slower * 1e3:.0f} ms slower than on the true state')
    sentence = (f'**Fault detection on the estimated state is {pace}.** The fault EKF reads '
                'what the controller is given: with a state estimator, the estimate.')
    return table, sentence


def measure_state_estimation(config: ModelConfig) -> dict:
    """The section's numbers."""
    print('state estimation: the paper on the rig\'s sensors (in process)', flush=True)
    suite_from = load_scenario(SUITE_SCENARIO)
    truth = {name: simulate(load_scenario(name), config) for name in PAPER_SCENARIOS}
    estimated = {name: simulate(on_the_rig(load_scenario(name), suite_from), config)
                 for name in PAPER_SCENARIOS}
    imu, mocap = suite_from.suite.imu, suite_from.suite.mocap
    return {
        'errors': estimation_errors({**estimated,
                                     SUITE_SCENARIO: simulate(suite_from, config)}),
        'truth': {name: run_figures(result) for name, result in truth.items()},
        'estimate': {name: run_figures(result) for name, result in estimated.items()},
        'envelopes': envelopes(config, suite_from),
        'sensor_faults': sensor_faults(config, suite_from),
        'fdi': fdi_on_estimates(config, suite_from),
        'final_limit': FINAL_ERROR_LIMIT,
        'suite': {'imu_rate': imu.rate, 'gyro_noise': imu.gyro_noise,
                  'accel_noise': imu.accel_noise, 'mocap_rate': mocap.rate,
                  'position_noise': mocap.position_noise,
                  'attitude_noise': mocap.attitude_noise, 'latency': mocap.latency,
                  'dropout': mocap.dropout}}


def render_state_estimation(r: dict, drawn: set[str]) -> str:
    """The state-estimation section from its numbers (``measure_state_estimation``)."""
    suite = r['suite']
    claims_table, claims_text = claims(r['truth'], r['estimate'], r['final_limit'],
                                       suite['latency'])
    envelope_table, envelope_text = envelopes_text(r['envelopes'])
    faults_table, faults_text = sensor_faults_text(r['sensor_faults'])
    fdi_table, fdi_text = fdi_on_estimates_text(r['fdi'])
    return '\n\n'.join([
        '## On the rig\'s sensors: the state estimator in the loop',
        'The paper\'s scenarios flown on what a lab\'s vehicle has instead of the true state: '
        f'a {suite["imu_rate"] / 1000:g} kHz IMU (gyro {suite["gyro_noise"] * 1000:g} mrad/s '
        f'and accelerometer {suite["accel_noise"]:g} m/s^2 noise, biases) and a '
        f'{suite["mocap_rate"]:g} Hz motion capture ({suite["position_noise"] * 1000:g} mm, '
        f'{suite["attitude_noise"] * 1000:g} mrad, {suite["latency"] * 1000:g} ms late, '
        f'{suite["dropout"]:.0%} of poses lost), the sensors of '
        f'`{SUITE_SCENARIO}`, through the inertial EKF (docs/STATE_ESTIMATION.md); the DSF '
        'delays then act on its estimate. In process (the graph gives the same numbers: '
        f'tested, and the golden bag `{SUITE_SCENARIO}`).',
        '### The estimation error (from 0.5 s on; the largest axis)',
        errors_table(r['errors']),
        '### The paper\'s claims on the estimate', claims_table, claims_text,
        '### The fault envelope on the estimate', envelope_table, envelope_text,
        '### Sensor faults', faults_table, faults_text,
        '### Fault detection on estimated states', fdi_table, fdi_text])
