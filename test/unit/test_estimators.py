"""Fault estimation in process: the EKF detects, isolates and estimates a rotor's loss from the
delayed feedback and the commands alone, the active law flies on it, and every bad estimator
or key is one line."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators import registry
from quad_ftc_ros.core.estimators.base import FaultEstimate
from quad_ftc_ros.core.estimators.host import reported_fault
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.params import config_dir, load_yaml
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.sensors import SensorModel
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.fdi import fdi_metrics, result_fdi_metrics
from quad_ftc_ros.evaluation.metrics import hold_time, result_metrics

CONFIG = load_model_config()
LEVEL_1 = {'x': 0.01, 'y': 0.01, 'z': 0.01, 'vx': 0.02, 'vy': 0.02, 'vz': 0.02,
           'roll': 0.002, 'pitch': 0.002, 'yaw': 0.002, 'roll_rate': 0.01,
           'pitch_rate': 0.01, 'yaw_rate': 0.01}


def ekf_run(name: str, duration: float = 4.0, *, law: str | None = None, rotor: int | None = None,
            k: float | None = None, level: float = 0.0, seed: int = 0):
    scenario = load_scenario(name)
    faults = scenario.faults
    if rotor is not None:
        faults = (dataclasses.replace(faults[0], rotor=rotor, k=k),)
    scenario = dataclasses.replace(
        scenario, duration=duration, faults=faults, seed=seed,
        estimator=parse_estimator('ekf', 'test'),
        sensors=SensorModel(noise=np.array([LEVEL_1[n] * level for n in LEVEL_1])))
    if law is not None:
        scenario = scenario.with_controller(parse_controller(law, 'test'))
    return simulate(scenario, CONFIG)


@pytest.mark.parametrize('rotor, k', [(1, 0.7), (2, 0.8), (3, 0.6), (4, 0.75)])
def test_the_ekf_finds_the_rotor_and_its_loss_within_50_ms_without_noise(rotor, k):
    result = ekf_run('hover_fault', rotor=rotor, k=k)
    figures = result_fdi_metrics(result)
    assert figures.detection_time <= 0.05 and figures.convergence_time <= 0.05, figures
    assert figures.isolated == 1.0 and not figures.false_alarm
    np.testing.assert_allclose(result.fault_estimate[-1], [k if i == rotor - 1 else 1.0
                                                           for i in range(4)], atol=1e-3)


def test_under_noise_it_still_isolates_and_a_healthy_noisy_run_raises_no_alarm():
    faulty = result_fdi_metrics(ekf_run('paper_fig4_dsf', level=1.0, rotor=2, k=0.75))
    assert faulty.isolated == 1.0 and faulty.detection_time < 0.3 and not faulty.false_alarm
    for seed in range(3):
        healthy = result_fdi_metrics(ekf_run('nominal', level=1.0, seed=seed))
        assert not healthy.false_alarm and math.isnan(healthy.detection_time)


def test_the_estimate_of_a_step_uses_the_commands_up_to_the_step_before():
    result = ekf_run('hover_fault', duration=1.2)
    onset = int(round(1.0 * 200))
    # the fault acts from step 200; the first command it changes is answered at step 201
    assert np.all(result.fault_estimate[:onset + 1] == 1.0)
    assert result.fault_estimate[onset + 2, 0] < 1.0


def test_the_active_law_on_the_ekf_keeps_most_of_the_oracles_advantage():
    passive = result_metrics(ekf_run('hover_fault', duration=6.0))
    estimated = result_metrics(ekf_run('hover_fault', duration=6.0, law='aftsmc'))
    oracle = result_metrics(simulate(dataclasses.replace(
        load_scenario('hover_fault'), duration=6.0).with_controller(
        parse_controller('aftsmc', 't')), CONFIG))
    dips = [m.axes['z'].max_deviation for m in (passive, estimated, oracle)]
    assert dips[2] <= dips[1] < dips[0] / 10, dips


def test_the_scenario_key_and_its_errors():
    base = {'name': 't', 'duration': 1.0}
    assert parse_scenario({**base, 'estimator': 'oracle'}, 's').estimator is None
    spec = parse_scenario({**base, 'estimator': {'name': 'ekf', 'params': {'threshold': 0.2}}},
                          's').estimator
    assert spec.name == 'ekf' and spec.params.threshold == 0.2
    assert parse_scenario({**base, 'estimator': 'ekf'}, 's').record()['estimator']['name'] == 'ekf'
    for value, message in [('kalman', r"estimator: 'kalman': unknown estimator \(known: oracle, "
                                      r'ekf'),
                           ({'name': 'ekf', 'params': {'gain': 1}}, 'estimator.params.gain: '
                            r'unknown key .*\(estimator ekf\)'),
                           ({'name': 'ekf', 'params': {'threshold': 'high'}},
                            'estimator.params.threshold: expected a number'),
                           ({'name': 'ekf', 'params': {'release': 0.5}},
                            r'estimator.params.release: must be within \[0, threshold\)')]:
        with pytest.raises(ConfigError, match=message):
            parse_scenario({**base, 'estimator': value}, 's')


def test_a_batch_steps_one_ekf_as_arrays_and_equals_each_run_alone():
    base = dataclasses.replace(load_scenario('paper_fig4_aftsmc_ekf'), duration=3.0)
    scenarios = [dataclasses.replace(
        base, seed=seed, faults=(dataclasses.replace(base.faults[0], rotor=rotor, k=k,
                                                     start=1.0),),
        delays=base.delays * scale,
        sensors=SensorModel(noise=np.array([LEVEL_1[n] * level for n in LEVEL_1])))
        for seed, rotor, k, scale, level in ((1, 1, 0.7, 1.0, 0.0), (2, 3, 0.8, 0.5, 1.0),
                                             (3, 2, 0.65, 0.0, 0.5))]
    batch = simulate_batch(scenarios, CONFIG)
    for scenario, batched in zip(scenarios, batch):
        alone = simulate(scenario, CONFIG)
        for name in ('fault_estimate', 'fault_std', 'fault_decision', 'thrust_cmd', 'state'):
            np.testing.assert_allclose(getattr(batched, name), getattr(alone, name), rtol=0,
                                       atol=1e-9, err_msg=name)
        assert result_fdi_metrics(batched).isolated == 1.0


def test_the_ekf_of_a_batch_is_each_vehicles_filter_alone_through_gaps_and_a_rotor_lag():
    """EkfBatch against one EffectivenessEkf per vehicle on the feedback of three faulty runs
    with their own delays, with a rotor lag, a stamp answered twice and 30 ms of feedback lost:
    every estimate, std and decision equal, step by step (and each vehicle declares its own
    rotor, so the updates are not all skipped)."""
    from quad_ftc_ros.core.estimators.ekf import EffectivenessEkf, EkfBatch, EkfParams
    vehicle = dataclasses.replace(CONFIG.vehicle, motor_time_constant=0.02)
    runs = [ekf_run('hover_fault', rotor=rotor, k=0.6, duration=2.0, level=1.0, seed=rotor)
            for rotor in (1, 3, 4)]
    delays = np.stack([run.scenario.delays * scale for run, scale in zip(runs, (1.0, 0.5, 2.0))],
                      axis=1)
    params = dataclasses.replace(EkfParams(), confidence=1.0)
    batch = EffectivenessEkf(vehicle, params, control_rate=200.0, delays=delays)
    assert isinstance(batch, EkfBatch)
    alone = [EffectivenessEkf(vehicle, params, control_rate=200.0, delays=delays[:, b])
             for b in range(3)]
    period = runs[0].scenario.period_ns
    last = np.full((4, 3), vehicle.hover_thrust)
    for k in range(runs[0].scenario.steps):
        state = np.stack([run.state_delayed[k] for run in runs], axis=1)
        stamps = [] if 200 <= k < 206 else [k * period] + ([k * period + 1000] if k == 50 else [])
        for stamp in stamps:
            got = batch.update(stamp, state, last)
            for b, ekf in enumerate(alone):
                one = ekf.update(stamp, state[:, b], last[:, b])
                for part, mine in zip(one[:3], got[:3]):
                    np.testing.assert_allclose(np.asarray(mine)[:, b], part, rtol=0, atol=1e-9,
                                               err_msg=f'step {k}')
        last = np.stack([run.thrust_cmd[k] for run in runs], axis=1)
    assert got.decision[:, 0].tolist() == [True, False, False, False]
    assert got.decision[:, 1].tolist() == [False, False, True, False]
    assert got.decision[:, 2].tolist() == [False, False, False, True]


def test_a_failing_estimator_in_a_batch_raises_and_each_run_alone_holds_its_estimate(
        monkeypatch):
    from quad_ftc_ros.core.estimators.ekf import EkfBatch
    from quad_ftc_ros.core.estimators.host import EstimatorError
    scenario = dataclasses.replace(load_scenario('hover_fault_ekf'), duration=0.5)
    for cls in (registry.ESTIMATORS.factory('ekf'), EkfBatch):      # one vehicle; a batch
        def failing(self, stamp_ns, state, last_thrusts, original=cls.update):
            if stamp_ns >= 200_000_000:
                raise RuntimeError('diverged')
            return original(self, stamp_ns, state, last_thrusts)
        monkeypatch.setattr(cls, 'update', failing)
    with pytest.raises(EstimatorError, match='diverged'):
        simulate_batch([scenario, scenario], CONFIG)
    alone = simulate(scenario, CONFIG)
    assert alone.estimator_failure is not None and 'at 0.200 s' in alone.estimator_failure


def test_the_metrics_count_from_the_onset_to_where_the_decision_stays():
    t = np.arange(10) * 0.1
    truth = np.ones((10, 4))
    truth[3:, 0] = 0.5
    k_hat = truth.copy()
    decision = np.zeros((10, 4))
    decision[4, 0] = decision[6:, 0] = 1      # declared, released, declared for good
    fault = load_scenario('hover_fault').faults[0]
    fault = dataclasses.replace(fault, start=0.3, k=0.5)
    figures = fdi_metrics(t, [fault], truth, k_hat, np.full((10, 4), 0.1), decision)
    assert figures.detection_time == pytest.approx(0.3)
    assert figures.isolated == 1.0 and not figures.false_alarm and figures.nees == 0.0
    decision[1, 2] = 1                        # rotor 3, healthy, declared once
    assert fdi_metrics(t, [fault], truth, k_hat, np.full((10, 4), 0.1), decision).false_alarm


def test_a_declaration_held_after_its_fault_is_a_late_release_not_a_false_alarm():
    t = np.arange(20) * 0.1
    truth = np.ones((20, 4))
    truth[3:8, 0] = 0.5                       # a fault from 0.3 s to 0.8 s
    decision = np.zeros((20, 4))
    decision[4:11, 0] = 1                     # declared during it, released 0.3 s after it
    fault = dataclasses.replace(load_scenario('hover_fault').faults[0], start=0.3, end=0.8,
                                k=0.5)
    figures = fdi_metrics(t, [fault], truth, truth, np.full((20, 4), 0.1), decision)
    assert not figures.false_alarm and figures.late_release == pytest.approx(0.3)
    decision[14:16, 0] = 1                    # declared again while healthy
    again = fdi_metrics(t, [fault], truth, truth, np.full((20, 4), 0.1), decision)
    assert again.false_alarm and again.late_release == pytest.approx(0.3)
    decision[:, 0] = 0
    decision[2:5, 0] = 1                      # begun before the onset: a false alarm
    early = fdi_metrics(t, [fault], truth, truth, np.full((20, 4), 0.1), decision)
    assert early.false_alarm and early.late_release == 0.0


@pytest.mark.parametrize('kind, thrust, code, wrong', [
    ('loe', None, 1, 0.0), ('loe', None, 2, 1.0), ('stuck', 0.8, 2, 0.0),
    ('stuck', 0.8, 1, 1.0), ('stuck', 0.0, 1, 0.0), ('stuck', 0.0, 2, 1.0)])
def test_the_kind_of_a_declaration_is_judged_at_its_end(kind, thrust, code, wrong):
    t = np.arange(10) * 0.1
    truth = np.ones((10, 4))
    truth[3:, 1] = 0.5
    decision = np.zeros((10, 4))
    decision[4:, 1] = 3 - code                # first the other kind, then the one judged
    decision[7:, 1] = code
    fault = dataclasses.replace(load_scenario('hover_fault').faults[0], rotor=2, start=0.3,
                                k=0.5 if kind == 'loe' else 0.0, kind=kind, thrust=thrust)
    figures = fdi_metrics(t, [fault], truth, truth, np.full((10, 4), 0.1), decision)
    assert figures.misclassified == wrong
    decision[:, 1] = 0
    assert math.isnan(fdi_metrics(t, [fault], truth, truth, np.full((10, 4), 0.1),
                                  decision).misclassified)


def test_the_kind_time_counts_to_the_first_declaration_of_the_right_kind():
    t = np.arange(10) * 0.1
    truth = np.ones((10, 4))
    decision = np.zeros((10, 4))
    decision[4:, 1] = 1                       # a loss from 0.4 s, stuck from 0.7 s
    decision[7:, 1] = 2
    fault = dataclasses.replace(load_scenario('hover_fault').faults[0], rotor=2, start=0.3,
                                k=0.0, kind='stuck', thrust=0.8)
    figures = fdi_metrics(t, [fault], truth, truth, np.full((10, 4), 0.1), decision)
    assert figures.detection_time == pytest.approx(0.1)
    assert figures.kind_time == pytest.approx(0.4)
    decision[7:, 1] = 1                       # a loss to the end: never the right kind
    assert fdi_metrics(t, [fault], truth, truth, np.full((10, 4), 0.1),
                       decision).kind_time == math.inf


def test_a_ramp_is_timed_from_where_its_loss_reaches_a_tenth():
    t = np.arange(40) * 0.05
    fault = dataclasses.replace(load_scenario('hover_fault').faults[0], rotor=1, start=0.5,
                                k=0.5, kind='ramp', ramp=1.0)
    truth = np.ones((40, 4))
    truth[:, 0] = np.clip(1.0 - 0.5 * (t - 0.5), 0.5, 1.0)    # loss 0.1 at 0.7 s
    decision = np.zeros((40, 4))
    decision[18:, 0] = 1                      # from 0.9 s
    figures = fdi_metrics(t, [fault], truth, truth, np.full((40, 4), 0.1), decision)
    assert figures.detection_time == pytest.approx(0.2)
    decision[12:, 0] = 1                      # from 0.6 s: before the onset, counted as 0
    assert fdi_metrics(t, [fault], truth, truth, np.full((40, 4), 0.1),
                       decision).detection_time == 0.0


def test_two_rotors_failing_together_are_isolated_only_when_both_are_declared():
    t = np.arange(10) * 0.1
    truth = np.ones((10, 4))
    truth[3:, [0, 3]] = 0.6
    base = load_scenario('hover_fault').faults[0]
    faults = [dataclasses.replace(base, rotor=1, start=0.3, k=0.6),
              dataclasses.replace(base, rotor=4, start=0.3, k=0.6)]
    decision = np.zeros((10, 4))
    decision[5:, 0] = 1

    def isolated_all() -> float:
        return fdi_metrics(t, faults, truth, truth, np.full((10, 4), 0.1),
                           decision).isolated_all
    assert isolated_all() == 0.0 and fdi_metrics(t, faults, truth, truth,
                                                 np.full((10, 4), 0.1), decision).isolated == 1.0
    decision[6:, 3] = 1
    assert isolated_all() == 1.0
    decision[8:, 2] = 1                       # a healthy rotor as well
    assert isolated_all() == 0.0


def test_a_false_alarm_says_when_it_began():
    t = np.arange(10) * 0.1
    truth = np.ones((10, 4))
    decision = np.zeros((10, 4))
    figures = fdi_metrics(t, [], truth, truth, np.full((10, 4), 0.1), decision)
    assert not figures.false_alarm and figures.false_alarm_time == math.inf
    decision[6:8, 2] = decision[3, 1] = 1
    assert fdi_metrics(t, [], truth, truth, np.full((10, 4), 0.1),
                       decision).false_alarm_time == pytest.approx(0.3)


def test_an_intermittent_faults_parts_are_each_judged_on_their_first_300_ms():
    t = np.arange(100) * 0.01                 # 1 s; faulty 0.2-0.6, healthy 0.6-1.0
    truth = np.ones((100, 4))
    truth[20:60, 2] = 0.5
    fault = dataclasses.replace(load_scenario('hover_fault').faults[0], rotor=3, start=0.2,
                                end=0.6, k=0.5, kind='intermittent', period=0.8, duty=0.5)
    decision = np.zeros((100, 4))

    def parts(declared: slice) -> tuple[float, float]:
        decision[:, 2] = 0
        decision[declared, 2] = 1
        figures = fdi_metrics(t, [fault], truth, truth, np.full((100, 4), 0.1), decision)
        return figures.parts, figures.parts_ok
    assert parts(slice(30, 75)) == (2.0, 2.0)     # declared 100 ms in, released 150 ms after
    assert parts(slice(52, 75)) == (2.0, 1.0)     # declared 320 ms in: too late
    assert parts(slice(30, 95)) == (2.0, 1.0)     # released 350 ms after: too late
    assert parts(slice(0, 0)) == (2.0, 1.0)       # never declared: the healthy part is fine


def test_the_estimators_are_found_by_name_as_laws_are():
    assert registry.ESTIMATORS.known()[:2] == ['oracle', 'ekf']
    assert registry.ESTIMATORS.group == 'quad_ftc_ros.estimators'


def test_the_ekf_counts_steps_by_their_stamps():
    """A stamp already answered changes nothing; a lost one leaves a gap, not a shift: the
    filter after it is the filter that saw every step but with no measurement at the gap."""
    from quad_ftc_ros.core.estimators.ekf import EffectivenessEkf
    vehicle = CONFIG.vehicle
    result = ekf_run('hover_fault', rotor=2, k=0.7, duration=1.5)
    period = result.scenario.period_ns

    def fed(skip: set[int]) -> EffectivenessEkf:
        ekf = EffectivenessEkf(vehicle, EffectivenessEkf.Params(), control_rate=200.0,
                               delays=np.zeros(12))
        last = np.full(4, vehicle.hover_thrust)
        for k, (state, thrusts) in enumerate(zip(result.state_delayed, result.thrust_cmd)):
            if k not in skip:
                ekf.update(k * period, state, last)
            last = thrusts
        return ekf

    every, gapped = fed(set()), fed({250})
    np.testing.assert_allclose(every.k_hat, result.fault_estimate[-1], atol=1e-12)
    assert gapped.step == every.step and abs(gapped.k_hat[1] - 0.7) < 0.01
    assert np.trace(gapped.P) != np.trace(every.P)
    again = gapped.update(gapped.step * period + 1000, result.state_delayed[-1],
                          result.thrust_cmd[-1])
    np.testing.assert_array_equal(again.k_hat, gapped.k_hat)


def test_a_runs_threshold_sweep_predicts_what_each_threshold_would_have_declared():
    """The sweep recorded once must match the EKF flown again at another threshold: its first
    declaration of the faulty rotor, and whether a healthy rotor was ever declared."""
    from quad_ftc_ros.evaluation.fdi import result_threshold_sweep, THRESHOLDS

    def flown(threshold: float, level: float):
        scenario = load_scenario('paper_fig4_dsf')
        scenario = dataclasses.replace(
            scenario, duration=4.0, seed=3,
            faults=(dataclasses.replace(scenario.faults[0], rotor=2, k=0.8, start=1.5),),
            estimator=parse_estimator({'name': 'ekf', 'params': {'threshold': threshold,
                                                                 'release': 0.02}}, 'test'),
            sensors=SensorModel(noise=np.array([LEVEL_1[n] * level for n in LEVEL_1])))
        return simulate(scenario, CONFIG)

    recorded = result_threshold_sweep(flown(0.12, 2.0))    # a passive law: the same flight
    compared = 0
    for threshold in (0.04, 0.08, 0.1, 0.16):
        result = flown(threshold, 2.0)
        i = THRESHOLDS.index(threshold)
        declared = result.fault_decision[:, 1] > 0.5
        onset = int(np.searchsorted(result.t, 1.5 - 1e-9))
        first = onset + int(np.argmax(declared[onset:]))
        if not declared[onset - 1]:         # declared before the onset, it stays declared
            assert math.isclose(recorded.detection_at[i], result.t[first] - 1.5,
                                abs_tol=1e-9), threshold
        healthy_declared = bool((result.fault_decision[:, [0, 2, 3]] > 0.5).any()
                                or declared[:onset].any())
        assert healthy_declared == (recorded.alarm_level > threshold), threshold
        compared += not declared[onset - 1]
    assert compared >= 2 and recorded.alarm_level > 0.04


def test_a_campaign_chunk_of_estimator_runs_has_the_rows_of_each_run_alone():
    """Batched in a chunk, with only the signals a row reads, the FDI columns are still there."""
    from quad_ftc_ros.campaigns.engine import campaign_row, chunk_rows
    base = dataclasses.replace(load_scenario('paper_fig4_aftsmc_ekf'), duration=3.0)
    scenarios = [dataclasses.replace(base, faults=(dataclasses.replace(
        base.faults[0], rotor=rotor, k=0.7, start=1.0),)) for rotor in (1, 3)]
    rows = chunk_rows(([(f'r{i}', s) for i, s in enumerate(scenarios)], CONFIG))
    for row, scenario in zip(rows, scenarios):
        alone = campaign_row(simulate(scenario, CONFIG))
        assert math.isfinite(row['detection_time']) and row['isolated'] == 1.0, row
        for key, value in alone.items():
            if isinstance(value, float):      # a batch's arrays are views: sums may differ in ulp
                assert math.isclose(row[key], value, rel_tol=1e-12) or (
                    math.isnan(value) and math.isnan(row[key])), key
            else:
                assert row[key] == value, key


def test_runs_flown_side_by_side_keep_their_fault_estimates():
    from quad_ftc_ros.campaigns.laws import fly
    base = dataclasses.replace(load_scenario('hover_fault_ekf'), duration=2.0)
    runs = fly([base, dataclasses.replace(base, seed=5)], CONFIG)
    for run in runs:
        assert result_fdi_metrics(run.result).isolated == 1.0


def test_an_active_law_is_given_a_stuck_rotors_thrust_only_where_it_is_declared_stuck():
    estimate = FaultEstimate(np.array([1.0, 0.6, 0.3, 0.9]), np.zeros(4), np.array([0, 1, 2, 0]),
                             np.array([1.2, np.nan, 2.1, 0.4]))    # 1.2, 0.4: not declared
    k, stuck, decided = reported_fault(estimate)
    assert k.tolist() == [1.0, 0.6, 0.3, 1.0] and decided.tolist() == [False, True, True, False]
    assert np.isnan(stuck[[0, 1, 3]]).all() and stuck[2] == 2.1
    for none_stuck in (estimate._replace(decision=np.array([0, 1, 0, 0])),
                       estimate._replace(stuck_thrust=None)):
        assert reported_fault(none_stuck)[1] is None      # mixed as on losses alone
    batch = FaultEstimate(np.ones((4, 2)), np.zeros((4, 2)), np.array([[0, 0]] * 3 + [[2, 0]]),
                          np.full((4, 2), 2.1))
    assert np.isnan(reported_fault(batch)[1]).sum() == 7


def hover_stuck(law: str, estimator: str | None = None, **changes):
    record = load_yaml(config_dir() / 'scenarios' / 'hover_stuck.yaml')
    return parse_scenario({**record, 'controller': law, **changes,
                           **({'estimator': estimator} if estimator else {})}, 'hover_stuck')


def test_the_active_law_on_mm_holds_a_stuck_rotor_as_long_as_told_it():
    """Rotor 4 stuck at 2.1 N in hover (issue's target): on mm the active law stays in the hold
    ball at least twice as long as the passive law, at least 1.5 s and at least 90 % as long as
    on the oracle, with rotor 4 declared stuck throughout."""
    runs = [simulate(scenario, CONFIG) for scenario in (
        hover_stuck('ftsmc'), hover_stuck('aftsmc'), hover_stuck('aftsmc', 'mm'))]
    passive, told, on_mm = (hold_time(r) for r in runs)
    assert passive < 1.0 and on_mm >= max(2.0 * passive, 1.5, 0.9 * min(told, 5.0))
    decision = runs[2].fault_decision[runs[2].t >= 1.1]
    assert np.all(decision[:, 3] == 2) and not decision[:, :3].any()


def test_a_batch_with_a_stuck_rotor_beside_a_loss_equals_each_run_alone():
    scenarios = [hover_stuck('aftsmc', 'mm', duration=2.0),
                 hover_stuck('aftsmc', 'mm', duration=2.0,
                             faults=[{'rotor': 2, 'k': 0.6, 'start': 1.0}])]
    for batched, scenario in zip(simulate_batch(scenarios, CONFIG), scenarios):
        alone = simulate(scenario, CONFIG)
        for name in ('fault_decision', 'fault_stuck_thrust', 'thrust_cmd', 'state'):
            np.testing.assert_allclose(getattr(batched, name), getattr(alone, name), rtol=0,
                                       atol=1e-9, err_msg=name)
    assert (batched.fault_decision[:, 1] == 1).any() and (alone.fault_decision != 2).all()


def test_the_nees_weighs_only_estimates_that_state_an_uncertainty_of_an_effectiveness():
    t = np.arange(4) * 0.1
    truth = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, 0.5, 1.0, 0.0], [1.0, 0.5, 1.0, 0.0],
                      [1.0, 0.5, 1.0, 0.0]])
    k_hat = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, 0.6, 1.0, 0.4], [1.0, 0.4, 1.0, 0.4],
                      [1.0, 0.5, 1.0, 0.4]])
    std = np.zeros((4, 4))
    std[1:, 1] = 0.1                               # rotor 2: a loss with its 1-sigma
    std[1:, 3] = 1e-3                              # rotor 4: declared stuck, k_hat a ratio
    decision = np.zeros((4, 4))
    decision[1:, 1], decision[1:, 3] = 1, 2
    assert fdi_metrics(t, [], truth, k_hat, std, decision).nees == pytest.approx(2.0 / 3.0)
    decision[1:, 3] = 1                            # read as a loss: its error counts
    assert fdi_metrics(t, [], truth, k_hat, std, decision).nees > 1e4
    none = fdi_metrics(t, [], truth, k_hat, np.zeros((4, 4)), decision)
    assert math.isnan(none.nees) and ('NEES of k_hat', '-') in none.rows()
