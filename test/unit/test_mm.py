"""The multiple-model estimator: its test's false-alarm rate against the rate it is set for,
and each of its rules (the common mode, isolation of one and two rotors, the sign of a second
loss, warm-up, release, kinds), each on the side it must hold and the side it must not."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators.base import LOSS, STUCK
from quad_ftc_ros.core.estimators.channels import FeedbackChannels
from quad_ftc_ros.core.estimators.mm import (
    coupling_columns,
    gain_column,
    healthy_fit,
    healthy_threshold,
    hypothesis,
    MmParams,
    MultipleModel,
    with_priors,
)
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import load_yaml
from quad_ftc_ros.core.scenario import parse_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.fdi import result_fdi_metrics
from test.conftest import REPO

CONFIG = load_model_config()
VEHICLE = CONFIG.vehicle
PERIOD_NS = 5_000_000
# the model's accelerations of the thrusts made, as a plant
PLANT = FeedbackChannels(VEHICLE, control_rate=200.0, delays=np.zeros(12))
LEVEL_1 = {'x': 0.01, 'y': 0.01, 'z': 0.01, 'vx': 0.02, 'vy': 0.02, 'vz': 0.02, 'roll': 0.002,
           'pitch': 0.002, 'yaw': 0.002, 'roll_rate': 0.01, 'pitch_rate': 0.01,
           'yaw_rate': 0.01}


def hover_noise(seconds: float, params: MmParams, seed: int = 1,
                vehicles: int = 10) -> MultipleModel:
    """The estimator of ``vehicles`` hovering vehicles (a batch, ``seconds`` of flight in all)
    fed their feedback: white noise of level 1 on the rates and velocities, the hover command:
    its model is exact, its noise Gaussian."""
    estimator = MultipleModel(VEHICLE, params, control_rate=200.0,
                              delays=np.zeros((12, vehicles)))
    rng = np.random.default_rng(seed)
    std = np.array([LEVEL_1[name] if name.endswith(('_rate', 'vx', 'vy', 'vz')) else 0.0
                    for name in STATE_NAMES])[:, None]
    hover = np.full((4, vehicles), VEHICLE.hover_thrust)
    for k in range(int(seconds * 200 / vehicles)):
        estimator.update(k * PERIOD_NS, rng.standard_normal((12, vehicles)) * std, hover)
    return estimator


def test_the_test_rejects_a_healthy_vehicle_at_the_rate_it_is_set_for():
    """Known answer: on Gaussian residuals of an exact model, the share of blocks in which
    healthy is rejected is false_alarm_rate x block (within a factor of 2)."""
    rate = 0.5
    estimator = hover_noise(200.0, MmParams(false_alarm_rate=rate, model_error=0.0))
    seconds = np.sum(estimator.tested - estimator.warmup_blocks) * 0.05
    measured = estimator.rejections.sum() / seconds
    assert 0.5 * rate <= measured <= 2.0 * rate, (estimator.rejections, seconds)
    # the noise is estimated from the data: 2 sigma^2 / dt^2 per block sum
    variance, dof = estimator._noise()
    np.testing.assert_allclose(variance.mean(axis=1), [8.0, 8.0, 8.0, 32.0], rtol=0.35)
    assert np.all(dof > 20)


def test_a_lower_rate_raises_the_threshold_and_fewer_alarms():
    low = hover_noise(100.0, MmParams(false_alarm_rate=0.01, model_error=0.0))
    high = hover_noise(100.0, MmParams(false_alarm_rate=0.5, model_error=0.0))
    assert low.rejections.sum() < high.rejections.sum()
    assert healthy_threshold(0.0005, 3, np.inf) > healthy_threshold(0.025, 3, np.inf)
    # a noise known from fewer blocks is trusted less
    assert healthy_threshold(0.0005, 3, 10.0) > healthy_threshold(0.0005, 3, np.inf)


def run(**changes):
    record = {**load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault.yaml'),
              'duration': 3.0, 'estimator': 'mm', **changes}
    return simulate(parse_scenario(record, 'test'), CONFIG)


@pytest.mark.parametrize('rotor, k', [(1, 0.7), (2, 0.8), (3, 0.6), (4, 0.75)])
def test_a_loss_is_found_on_its_rotor_with_its_size(rotor, k):
    result = run(faults=[{'rotor': rotor, 'k': k, 'start': 1.0}])
    figures = result_fdi_metrics(result)
    assert figures.detection_time <= 0.1 and figures.isolated == 1.0, figures
    assert not figures.false_alarm and figures.misclassified == 0.0
    wanted = np.where(np.arange(4) == rotor - 1, k, 1.0)
    np.testing.assert_allclose(result.fault_estimate[-1], wanted, atol=0.005)
    assert result.fault_decision[-1].tolist() == [LOSS if i == rotor - 1 else 0
                                                  for i in range(4)]


def test_a_heavier_vehicle_is_the_common_mode_not_four_faults():
    result = run(faults=[], plant={'mass': 1.15 * VEHICLE.mass})
    assert not result.fault_decision.any()
    lost = run(faults=[{'rotor': 2, 'k': 0.7, 'start': 1.0}], plant={'mass': 1.15 * VEHICLE.mass})
    assert result_fdi_metrics(lost).isolated == 1.0
    np.testing.assert_allclose(lost.fault_estimate[-1], [1.0, 0.7, 1.0, 1.0], atol=0.005)


def test_two_rotors_failing_together_are_both_declared():
    result = run(faults=[{'rotor': 1, 'k': 0.7, 'start': 1.0},
                         {'rotor': 2, 'k': 0.75, 'start': 1.0}])
    assert result.fault_decision[-1].tolist() == [LOSS, LOSS, 0, 0]
    np.testing.assert_allclose(result.fault_estimate[-1], [0.7, 0.75, 1.0, 1.0], atol=0.005)


def test_two_opposite_rotors_losing_alike_are_two_losses_not_the_other_two_making_more():
    """Rotors 2 and 4 (one spin, opposite) at the same k: a common loss with rotors 1 and 3
    making more fits as well; a pair is two losses."""
    result = run(faults=[{'rotor': 2, 'k': 0.7, 'start': 1.0},
                         {'rotor': 4, 'k': 0.7, 'start': 1.0}])
    assert result.fault_decision[-1].tolist() == [0, LOSS, 0, LOSS]
    np.testing.assert_allclose(result.fault_estimate[-1], [1.0, 0.7, 1.0, 0.7], atol=0.005)


def test_under_heavy_noise_a_second_rotor_needs_evidence_beyond_the_first_ones_model():
    """Level 4: a loss of rotor 1 looks, but for the yaw channel, like rotor 3 making more;
    once rotor 1 is declared, its model (not healthy) is what a block must reject. Isolated
    on one block, so that rotor 1 is declared on both seeds (with isolation_lead, seed 2
    declares nothing in the 3 s after the onset)."""
    noise = {name: 4 * value for name, value in LEVEL_1.items()}
    for seed in (1, 2):
        result = run(duration=4.0, seed=seed, sensors={'noise': noise},
                     estimator={'name': 'mm', 'params': {'isolation_lead': 0.0}},
                     faults=[{'rotor': 1, 'k': 0.7, 'start': 1.0}])
        assert result.fault_decision[-1, 0] == LOSS
        assert not result.fault_decision[:, 1:].any(), seed


# fdi_tune's run c05r09: rotor 1 at k = 0.7 under noise level 2, whose first rejected block
# fits rotor 3 best (a healthy rotor declared at 1.755 s when isolating on one block)
LEAD_RUN = {'duration': 3.0, 'delays': 'table1', 'plant': {'mass': 0.6987821726627531},
            'faults': [{'rotor': 1, 'k': 0.7, 'start': 1.711577931408617}],
            'sensors': {'noise': {name: 2 * value for name, value in LEVEL_1.items()}},
            'seed': 2145234552760790694}


def isolating(**params):
    record = {**load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault_ekf.yaml'),
              **LEAD_RUN, 'estimator': {'name': 'mm', 'params': params}}
    return result_fdi_metrics(simulate(parse_scenario(record, 'test'), CONFIG))


def test_a_first_rotor_is_declared_once_its_summed_fit_leads_the_next():
    alone = isolating(isolation_lead=0.0)           # the first rejected block's best
    assert alone.isolated == 0.0 and alone.false_alarm, alone
    led = isolating(isolation_lead=0.5)
    assert led.isolated == 1.0 and not led.false_alarm, led
    assert led.detection_time <= 0.1, led
    # held for one block at most, the lead is never waited for
    once = isolating(isolation_lead=0.5, isolation_blocks=1)
    assert once.isolated == 0.0 and once.detection_time == alone.detection_time, once


def test_a_lead_never_reached_declares_the_leader_after_the_blocks_in_a_row():
    # a lead no fit reaches: the leader of isolation_blocks rejected blocks in a row (a block
    # healthy explains starts the count again: summed across such gaps it came at 0.34 s)
    never = isolating(isolation_lead=1e6)
    assert never.isolated == 1.0 and 0.5 < never.detection_time < 1.0, never


# fdi_tune_inertia's run c0r25: rotor 1 at k = 0.51, no noise, gusts, the Table I delays x1.37,
# the plant's roll and pitch inertias 15 % below the model's: the loss shows larger in the
# angular accelerations than in the thrust, and without the angular gain a pair fits better
# (rotor 3 declared beside rotor 1)
INERTIA_RUN = {'duration': 5.0, 'seed': 241329730521837322,
               'delays': {'x': 0.34, 'vx': 0.015, 'y': 0.48, 'vy': 0.015, 'z': 0.135,
                          'vz': 0.015, 'roll': 0.06, 'roll_rate': 0.0, 'pitch': 0.06,
                          'pitch_rate': 0.0, 'yaw': 0.005, 'yaw_rate': 0.0},
               'disturbance': {'gust': {'std': [0.2, 0.2, 0.05], 'tau': 1.0}},
               'plant': {'mass': 0.7065471419605743, 'inertia_x': 0.00626514642028185,
                         'inertia_y': 0.006425498633915859,
                         'inertia_z': 0.011802789131415864},
               'faults': [{'rotor': 1, 'k': 0.5064120877363902, 'start': 2.0980475396779417}]}


def flown(run_record: dict, **params):
    """A run of fdi_tune_inertia (its record) on mm with ``params``: its FDI metrics."""
    record = {**load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault_ekf.yaml'),
              **run_record, 'estimator': {'name': 'mm', 'params': params}}
    return result_fdi_metrics(simulate(parse_scenario(record, 'test'), CONFIG))


def inertia_run(**params):
    return flown(INERTIA_RUN, **params)


def test_a_gain_on_the_angular_accelerations_keeps_an_inertia_error_from_a_second_rotor():
    without = inertia_run(angular_error=0.0, coupling_error=0.0)
    assert without.isolated == 0.0 and without.false_alarm, without
    fitted = inertia_run(coupling_error=0.0)                # angular_error 0.05
    assert fitted.isolated == 1.0 and not fitted.false_alarm, fitted
    assert fitted.detection_time == without.detection_time <= 0.1


def test_the_gains_prior_keeps_it_from_explaining_a_loss_away():
    # the gain scales what the rotors are predicted to make, as a loss does once the
    # controller has answered it: unbounded, it takes the loss for an inertia error
    loose = result_fdi_metrics(run(faults=[{'rotor': 3, 'k': 0.6, 'start': 1.0}],
                                   estimator={'name': 'mm', 'params': {'angular_error': 0.5}}))
    assert loose.isolated == 0.0, loose
    bounded = result_fdi_metrics(run(faults=[{'rotor': 3, 'k': 0.6, 'start': 1.0}]))
    assert bounded.isolated == 1.0 and bounded.detection_time <= 0.1, bounded


# fdi_tune_inertia's run c0r15: rotor 1 at k = 0.53, no noise, gusts, the Table I delays
# x0.46, the plant 14 % heavier than the model, its roll inertia 12 % below, pitch 10 % above
# and yaw 9 % below. The active law gives up the yaw, the vehicle spins up to 7 rad/s, and
# without the coupling's correction the inertias' wrong coupling of the rates is read, 1.9 s
# after the onset, as a loss of rotor 4 beside rotor 1
def test_a_correction_of_the_inertias_coupling_keeps_a_spinning_vehicle_from_a_second_rotor():
    spinning = next(run.record for run in load_campaign('fdi_tune_inertia').runs()
                    if run.run_id == 'c0r15')
    without = flown(spinning, coupling_error=0.0)
    assert without.isolated == 0.0 and without.false_alarm, without
    corrected = flown(spinning)                             # coupling_error 0.3
    assert corrected.isolated == 1.0 and not corrected.false_alarm, corrected
    assert corrected.detection_time == without.detection_time <= 0.1


def test_the_couplings_prior_keeps_it_from_explaining_a_loss_away():
    # loosened, the correction takes up what the loss makes of the rates once the vehicle
    # turns: INERTIA_RUN's loss is then never declared
    loose = inertia_run(coupling_error=5.0)
    assert loose.detection_time == math.inf, loose
    bounded = inertia_run()
    assert bounded.isolated == 1.0 and bounded.detection_time <= 0.1, bounded


def test_the_healthy_fit_in_closed_form_is_the_least_squares_fit():
    rng = np.random.default_rng(3)
    y, jac = rng.standard_normal((6, 4)), rng.standard_normal((6, 4, 4))
    full = np.ones((4, 6), dtype=bool)
    products = rng.standard_normal((6, 4))
    for angular, coupling in ((0.0, 0.0), (0.05, 0.0), (0.05, 0.3), (0.0, 0.3)):
        wy, wj, wg, wfull = y, jac, jac, full
        if angular:
            wy, wj, wg, wfull = with_priors(wy, wj, wg, wfull, gain_column(wj), angular)
        if coupling:
            wy, wj, wg, wfull = with_priors(wy, wj, wg, wfull,
                                            coupling_columns(products, wy.shape[1]), coupling)
        want = [hypothesis(wy[n], wj[n], wg[n], (), ())[0] for n in range(6)]
        np.testing.assert_allclose(healthy_fit(wy, wj), want, rtol=1e-12)
    # the gain's column is the angular rows of sum J, its prior the fifth row
    _, wj, _, wfull = with_priors(y, jac, jac, full, gain_column(jac), 0.05)
    np.testing.assert_allclose(wj[:, :3, 4], jac.sum(axis=2)[:, :3])
    assert np.all(wj[:, 3, 4] == 0.0) and np.all(wj[:, 4, 4] == 20.0) and wfull.all()
    # each coupling correction's column is its channel's rate products on its own row, after
    # the gain's prior row; its prior the row after
    _, wj, _, wfull = with_priors(*with_priors(y, jac, jac, full, gain_column(jac), 0.05),
                                  coupling_columns(products, 5), 0.3)
    np.testing.assert_allclose(wj[:, :3, 5:8], products[:, :3, None] * np.eye(3))
    assert np.all(wj[:, 3:5, 5:8] == 0.0) and wfull.shape == (8, 6) and wfull.all()
    np.testing.assert_allclose(wj[:, 5:8, 5:8], np.broadcast_to(np.eye(3) / 0.3, (6, 3, 3)))


def test_the_healthy_fit_without_a_measured_common_mode_is_the_least_squares_fit():
    # a vehicle whose rows measure no rotor (its J zero where not a prior's): the common mode
    # is held at 0, as the minimum-norm fit holds it, and the priors' parameters still fit
    rng = np.random.default_rng(4)
    y, jac = rng.standard_normal((2, 4)), rng.standard_normal((2, 4, 4))
    jac[0] = 0.0
    products = rng.standard_normal((2, 4))
    wy, wj, wg, wfull = with_priors(*with_priors(y, jac, jac, np.ones((4, 2), dtype=bool),
                                                 gain_column(jac), 0.05),
                                    coupling_columns(products, 5), 0.3)
    want = [hypothesis(wy[n], wj[n], wg[n], (), ())[0] for n in range(2)]
    got = healthy_fit(wy, wj)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert got[0] < np.sum(wy[0] ** 2)             # the correction fits part of it


def test_nothing_is_declared_in_the_warmup():
    result = run(faults=[{'rotor': 3, 'k': 0.6, 'start': 0.0}])
    declared = np.flatnonzero(result.fault_decision[:, 2])
    warmup = MmParams().warmup
    assert declared[0] * 0.005 >= warmup and declared[0] * 0.005 <= warmup + 0.1
    shorter = run(faults=[{'rotor': 3, 'k': 0.6, 'start': 0.0}],
                  estimator={'name': 'mm', 'params': {'warmup': 0.2}})
    assert np.flatnonzero(shorter.fault_decision[:, 2])[0] * 0.005 < warmup


@pytest.mark.parametrize('blocks', [2, 6])
def test_a_fault_that_ends_is_released_after_the_blocks_it_must_hold(blocks):
    result = run(faults=[{'rotor': 4, 'k': 0.6, 'start': 1.0, 'end': 2.0}],
                 estimator={'name': 'mm', 'params': {'release_blocks': blocks}})
    figures = result_fdi_metrics(result)
    assert not figures.false_alarm and figures.isolated == 1.0
    # released no sooner than its blocks after the end (and the feedback's last block)
    assert blocks * 0.05 - 0.01 <= figures.late_release <= blocks * 0.05 + 0.1, figures
    assert not result.fault_decision[-1].any()


def test_a_ramp_is_a_loss_once_its_thrust_settles_and_a_thrust_above_the_command_is_stuck():
    ramp = run(duration=3.5, faults=[{'rotor': 4, 'kind': 'ramp', 'k': 0.7, 'ramp': 1.0,
                                      'start': 1.0}])
    assert ramp.fault_decision[-1].tolist() == [0, 0, 0, LOSS]
    assert result_fdi_metrics(ramp).misclassified == 0.0
    # a stuck thrust fitting better by any margin and ratio: the ramp reads as stuck
    loose = run(duration=3.5, faults=[{'rotor': 4, 'kind': 'ramp', 'k': 0.7, 'ramp': 1.0,
                                       'start': 1.0}],
                estimator={'name': 'mm', 'params': {'kind_margin': 0.0, 'kind_ratio': 1.0}})
    assert STUCK in loose.fault_decision[:, 3]


def test_a_rotor_that_makes_more_than_its_command_is_stuck_with_its_thrust():
    """Just past the onset (before the law has moved the command to its limit): the fit's
    thrust above the command is what no loss does."""
    estimator = MultipleModel(VEHICLE, MmParams(), control_rate=200.0, delays=np.zeros(12))
    hover = np.full(4, VEHICLE.hover_thrust)
    extra = 0.4                                          # [N] rotor 2 makes this much more
    made = np.where(np.arange(4) == 1, 1.0 + extra / VEHICLE.hover_thrust, 1.0)
    state = np.zeros(12)
    rates = [STATE_NAMES.index(n) for n in ('roll_rate', 'pitch_rate', 'yaw_rate', 'vz')]
    decision = None
    for k in range(int(1.3 * 200)):
        if k > 200:      # the model's own accelerations of the thrusts made (channels.predict)
            for index, (_, output) in zip(rates, ((0, 3), (0, 4), (0, 5), (0, 2))):
                acceleration, _ = PLANT.predict(made, hover, (0.0, 0.0, 0.0),
                                                tuple(state[rates[:3]]), output)
                state[index] += acceleration * 0.005
        decision = estimator.update(k * PERIOD_NS, state, hover)
    assert decision.decision.tolist() == [0, STUCK, 0, 0]
    assert decision.stuck_thrust[1] == pytest.approx(VEHICLE.hover_thrust + extra, abs=0.01)


def test_a_stuck_rotor_commanded_nothing_stays_stuck_with_its_thrust():
    """An active law told of a stuck rotor commands it nothing and allocates around it: the
    stuck thrust is fitted by the model's derivative at no less than the hover thrust, not at
    the zero command, so the rotor stays declared with its thrust (with J_i / F_i, zero at a
    zero command, a stuck thrust explained nothing and the rotor was released)."""
    estimator = MultipleModel(VEHICLE, MmParams(), control_rate=200.0, delays=np.zeros(12))
    hover = np.full(4, VEHICLE.hover_thrust)
    state = np.zeros(12)
    rates = [STATE_NAMES.index(n) for n in ('roll_rate', 'pitch_rate', 'yaw_rate', 'vz')]
    command, codes = hover, []
    for k in range(int(2.5 * 200)):
        made = command if k <= 200 else np.where(np.arange(4) == 1, 2.1, command)
        for index, output in zip(rates, (3, 4, 5, 2)):
            acceleration, _ = PLANT.predict(np.ones(4), made, (0.0, 0.0, 0.0),
                                            tuple(state[rates[:3]]), output)
            state[index] += acceleration * 0.005
        decision = estimator.update(k * PERIOD_NS, state, command)
        codes.append(decision.decision.tolist())
        if decision.decision[1] == STUCK:   # level, its weight: 2.1 N on rotor 4 as well
            command = np.array([(4 * VEHICLE.hover_thrust - 4.2) / 2, 0.0,
                                (4 * VEHICLE.hover_thrust - 4.2) / 2, 2.1])
    first = codes.index([0, STUCK, 0, 0])
    assert first < 200 + 20 and all(c == [0, STUCK, 0, 0] for c in codes[first:])
    # within 1.5 %: the rotor speed's gyroscopic part is linearised at the hover thrust, and
    # the vehicle still rolls at 0.7 rad/s from before the law balanced it
    assert decision.stuck_thrust[1] == pytest.approx(2.1, abs=0.035)


def test_a_gap_in_the_feedback_is_passed_over_not_waited_for():
    """On the wall clock a stretch of odometry may never come: the blocks it held are skipped,
    and a fault after it is still found."""
    estimator = MultipleModel(VEHICLE, MmParams(), control_rate=200.0, delays=np.zeros(12))
    hover = np.full(4, VEHICLE.hover_thrust)
    made = np.where(np.arange(4) == 0, 0.7, 1.0)
    state = np.zeros(12)
    rates = [STATE_NAMES.index(n) for n in ('roll_rate', 'pitch_rate', 'yaw_rate', 'vz')]
    decision = None
    for k in range(int(1.6 * 200)):
        if 150 <= k < 175:
            continue                          # 125 ms of feedback lost
        if k > 250:
            for index, output in zip(rates, (3, 4, 5, 2)):
                acceleration, _ = PLANT.predict(made, hover, (0.0, 0.0, 0.0),
                                                tuple(state[rates[:3]]), output)
                state[index] += acceleration * 0.005
        decision = estimator.update(k * PERIOD_NS, state, hover)
    assert decision.decision.tolist() == [LOSS, 0, 0, 0]
    assert estimator.tested >= int(1.6 * 200 / 10) - 4


@pytest.mark.parametrize('key, value', [('false_alarm_rate', 0.0), ('block', 0.0),
                                        ('memory', 0.0), ('release_level', 0.0),
                                        ('release_blocks', 0), ('kind_ratio', 0.5),
                                        ('isolation_lead', -0.1), ('isolation_blocks', 0),
                                        ('angular_error', -0.1), ('angular_error', 1.5),
                                        ('coupling_error', -0.1),
                                        ('coupling_error', 10.5)])
def test_bad_parameters_are_refused_where_the_scenario_is_read(key, value):
    record = {**load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault.yaml'),
              'estimator': {'name': 'mm', 'params': {key: value}}}
    with pytest.raises(ConfigError, match=f'estimator.params.{key}'):
        parse_scenario(record, 'test')


def test_the_bundled_defaults_are_the_class_defaults():
    assert MmParams(**load_yaml(REPO / 'msg_configs' / 'estimators' / 'mm.yaml')) == MmParams()
    assert dataclasses.fields(MmParams)


def test_a_batch_steps_one_estimator_with_the_numbers_of_each_run_alone():
    """Vehicles of a batch with their own delays, noise, gusts and faults: one estimator for
    all (its arrays' last axis the vehicle), each vehicle's estimate that of its run alone."""
    base = {**load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault.yaml'),
            'duration': 2.5, 'estimator': 'mm'}
    scenarios = []
    for i in range(4):
        noise = {n: (i % 3) * v for n, v in LEVEL_1.items()}
        record = dict(base, seed=i, sensors={'noise': noise},
                      delays={n: 0.005 * ((i * 7 + j * 3) % 5) for j, n in enumerate(LEVEL_1)},
                      faults=[{'rotor': 1 + i, 'k': 0.6, 'start': 1.0}] if i else [])
        if i % 2:
            record['disturbance'] = {'gust': {'std': [0.2, 0.2, 0.05], 'tau': 1.0}}
        scenarios.append(parse_scenario(record, f'vehicle {i}'))
    together = simulate_batch(scenarios, CONFIG)
    for scenario, batched in zip(scenarios, together):
        alone = simulate(scenario, CONFIG)
        np.testing.assert_allclose(batched.fault_estimate, alone.fault_estimate, atol=1e-9,
                                   rtol=0)
        assert np.array_equal(batched.fault_decision, alone.fault_decision), scenario.name
    assert together[3].fault_decision[-1].tolist() == [0, 0, 0, LOSS]
