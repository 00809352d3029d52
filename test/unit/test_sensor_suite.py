"""The sensor suite in simulation and the inertial EKF on it, in process: timing, noise streams,
sensor faults, the estimate's accuracy, the warnings, the stale fallback and bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample, SensorSuite
from quad_ftc_ros.core.state_estimators.host import StateEstimatorError
from quad_ftc_ros.core.state_estimators.registry import STATE_ESTIMATORS
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import conversions

CONFIG = load_model_config()
G = CONFIG.vehicle.gravity
SUITE = {'imu': {'rate': 1000.0, 'gyro_noise': 0.005, 'gyro_bias': [0.01, -0.01, 0.0],
                 'accel_noise': 0.05, 'accel_bias': [0.0, 0.0, 0.1]},
         'mocap': {'rate': 100.0, 'latency': 0.012, 'position_noise': 0.001,
                   'attitude_noise': 0.002, 'dropout': 0.01}}


def scenario(**changes):
    data = {'name': 'suite_check', 'duration': 2.0, 'reference': {'z': 0.0},
            'sensors': SUITE, 'state_estimator': 'ekf', 'seed': 3}
    data.update(changes)
    return parse_scenario(data, 'test')


def perfect_suite(**mocap):
    model = scenario(sensors={'imu': {'rate': 1000.0},
                              'mocap': {'rate': 100.0, 'latency': 0.012, **mocap}}).suite
    return SensorSuite(model, seed=1, control_rate=200.0, gravity=G)


def test_imu_samples_are_taken_on_the_sub_steps_and_mocap_is_delivered_after_its_latency():
    suite = perfect_suite()
    hover = np.zeros(12)
    sampled = [(hover, (0.0, 0.0, 0.0))] * 5
    for k in range(12):
        step = suite.deliver(k, hover, sampled if k else [])
        t_k = k * 5_000_000
        assert [s.stamp_ns for s in step.imu] == ([t_k - 4_000_000 + j * 1_000_000
                                                   for j in range(5)] if k else [])
        for sample in step.imu:      # at rest: no rate, the specific force is +g on z
            assert sample.gyro == (0.0, 0.0, 0.0) and sample.accel == (0.0, 0.0, G)
        # a pose measured at t_j is published at the first t_k >= t_j + 12 ms
        assert [s.stamp_ns for s in step.mocap] == ([t_k - 15_000_000]
                                                    if k >= 3 and (k - 3) % 2 == 0 else [])


def test_the_suite_draws_its_own_stream_so_a_run_is_repeatable_and_the_seed_matters():
    a, b = simulate(scenario(), CONFIG), simulate(scenario(), CONFIG)
    np.testing.assert_array_equal(a.imu, b.imu)
    np.testing.assert_array_equal(a.state_estimate, b.state_estimate)
    other = simulate(scenario(seed=4), CONFIG)
    assert not np.array_equal(a.imu[:, 1:], other.imu[:, 1:])
    # 1 % of the poses lost (the first never), over 2 s at 100 Hz: 200 measured
    assert 190 <= len(a.mocap) <= 200 and a.mocap[0, 0] == 0.0


def test_dropout_loses_that_share_of_poses_and_never_publishes_them():
    suite = perfect_suite(dropout=0.3)
    delivered = []
    for k in range(2000):
        delivered += suite.deliver(k, np.zeros(12), []).mocap
    measured = 1000 - 6          # the last 6 steps' poses are still in flight
    assert 0.25 < 1 - len(delivered) / measured < 0.35
    stamps = [s.stamp_ns for s in delivered]
    assert stamps == sorted(set(stamps))


def test_the_ekf_estimates_the_state_from_the_suite_within_millimetres():
    result = simulate(load_scenario('hover_fault_suite'), CONFIG)
    error = (result.state_estimate - result.state)[100:]     # after 0.5 s
    rms = np.sqrt(np.mean(error ** 2, axis=0))
    assert np.all(rms[[0, 2, 4]] < 0.002)          # position [m]
    assert np.all(rms[[1, 3, 5]] < 0.01)           # velocity [m/s]
    assert np.all(rms[[6, 8, 10]] < 0.002)         # attitude [rad]
    assert np.all(rms[[7, 9, 11]] < 0.01)          # rates [rad/s]
    # the 1-sigma it claims is of the size of the errors it makes
    ratio = rms[[0, 2, 4]] / np.mean(result.state_std[100:, [0, 2, 4]], axis=0)
    assert np.all((0.3 < ratio) & (ratio < 3.0)), ratio
    assert not result.stale.any() and result.failures == []


def test_sensor_faults_act_on_their_windows():
    faults = [{'sensor': 'imu', 'kind': 'bias_step', 'channel': 'gyro_z', 'value': 0.05,
               'start': 0.5},
              {'sensor': 'mocap', 'kind': 'freeze', 'start': 0.8, 'end': 1.0},
              {'sensor': 'mocap', 'kind': 'outage', 'start': 1.2, 'end': 1.5}]
    result = simulate(scenario(sensors={**SUITE, 'faults': faults}), CONFIG)
    clean = simulate(scenario(), CONFIG)
    t_imu = result.imu[:, 0]
    step = result.imu[:, 3] - clean.imu[:, 3]     # gyro z: +0.05 from 0.5 s (same draws)
    assert np.all(np.abs(step[t_imu < 0.499]) < 1e-12)
    # the first sample of the step is measured on the same state (then the loop answers it)
    assert step[t_imu >= 0.5][0] == pytest.approx(0.05, abs=1e-12)
    t_mocap, poses = result.mocap[:, 0], result.mocap[:, 1:]
    frozen = (t_mocap >= 0.8) & (t_mocap < 1.0)
    assert frozen.sum() >= 18 and np.all(poses[frozen] == poses[frozen][0])
    assert not np.any((t_mocap >= 1.2) & (t_mocap < 1.5))
    warned = {name for w in result.sensor_warnings for name in w.split('|') if name}
    assert {'mocap_frozen', 'mocap_lost'} <= warned
    t = result.t
    lost = np.array(['mocap_lost' in w for w in result.sensor_warnings])
    assert lost[(t > 1.3) & (t < 1.5)].all() and not lost[(t > 0.2) & (t < 0.75)].any()
    assert not lost[t > 1.65].any()              # the stream is back, the warning gone


def test_a_long_outage_widens_the_estimate_until_the_controller_falls_back():
    faults = [{'sensor': 'mocap', 'kind': 'outage', 'start': 1.0}]
    result = simulate(scenario(duration=10.0, sensors={**SUITE, 'faults': faults}), CONFIG)
    sigma = result.state_std[:, [0, 2, 4]].max(axis=1)
    assert np.all(np.diff(sigma[result.t > 1.05]) >= -1e-12)       # it only widens
    first = int(np.argmax(result.stale))
    assert result.stale.any() and result.stale[first:].all()
    assert sigma[first] > 0.2 >= sigma[first - 1]
    fallback = 0.9 * CONFIG.vehicle.hover_thrust
    np.testing.assert_allclose(result.thrust_cmd[first:], fallback)
    assert not result.stale[result.t < 1.5].any()


def test_each_bad_suite_key_is_one_line_naming_it():
    cases = [
        ({'sensors': {**SUITE, 'imu': {'rate': 300.0}}}, 'sensors.imu.rate',
         'allowed: 200, 1000 Hz'),
        ({'sensors': {**SUITE, 'mocap': {'rate': 30.0}}}, 'sensors.mocap.rate',
         'does not divide'),
        ({'sensors': {**SUITE, 'mocap': {'latency': -0.01}}}, 'sensors.mocap.latency', '>= 0'),
        ({'sensors': {**SUITE, 'imu': {'gyro_noise': -1.0}}}, 'sensors.imu.gyro_noise', '>= 0'),
        ({'sensors': {**SUITE, 'noise': {'x': 0.01}}}, 'sensors.noise', 'do not go with'),
        ({'sensors': {'imu': SUITE['imu']}}, 'sensors.mocap', 'missing'),
        ({'sensors': {**SUITE, 'faults': [{'sensor': 'mocap', 'kind': 'bias_step',
                                            'channel': 'gyro_z', 'value': 1.0}]}},
         'sensors.faults[0].sensor', 'applies to imu'),
        ({'sensors': {**SUITE, 'faults': [{'sensor': 'imu', 'kind': 'bias_step',
                                            'channel': 'gyro_w', 'value': 1.0}]}},
         'sensors.faults[0].channel', 'gyro_z'),
        ({'sensors': {**SUITE, 'faults': [{'sensor': 'imu', 'kind': 'melt'}]}},
         'sensors.faults[0].kind', 'unknown sensor fault kind'),
        ({'state_estimator': 'kalman9'}, 'state_estimator', 'unknown state estimator'),
    ]
    for changes, key, words in cases:
        with pytest.raises(ConfigError) as caught:
            scenario(**changes)
        assert caught.value.key == key and words in str(caught.value), str(caught.value)
        assert '\n' not in str(caught.value)


def test_samples_that_cannot_be_used_are_refused_by_the_conversions():
    good = MocapSample(5, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    assert conversions.mocap_sample_from_message(conversions.pose_message(good)) == good
    for bad, words in [(good._replace(quaternion=(0.0, 0.0, 0.0, 2.0)), 'not a unit'),
                       (good._replace(position=(math.nan, 0.0, 0.0)), 'not finite')]:
        with pytest.raises(conversions.MessageError, match=words):
            conversions.mocap_sample_from_message(conversions.pose_message(bad))
    other = conversions.pose_message(good)
    other.header.frame_id = 'map'
    with pytest.raises(conversions.MessageError, match="frame_id 'map'"):
        conversions.mocap_sample_from_message(other)
    imu = ImuSample(5, (0.0, math.nan, 0.0), (0.0, 0.0, G))
    with pytest.raises(conversions.MessageError, match='not finite'):
        conversions.imu_sample_from_message(conversions.imu_message(imu))
    msg = conversions.imu_message(imu._replace(gyro=(0.1, 0.2, 0.3)))
    assert msg.orientation_covariance[0] == -1.0 and msg.header.frame_id == 'base_link'


class Failing:
    """A state estimator that fails at 0.5 s."""

    @dataclasses.dataclass(frozen=True)
    class Params:
        def validate(self):
            return None

    def __init__(self, vehicle, params, *, control_rate, initial_state):
        self.state = np.asarray(initial_state, dtype=float)

    def reset(self):
        pass

    def update(self, stamp_ns, imu, mocap):
        if stamp_ns >= 500_000_000:
            raise RuntimeError('matrix not positive definite')
        return self.state, np.full(12, 0.01), ()


def test_a_state_estimator_that_fails_mid_run_is_named_and_its_last_estimate_held(monkeypatch):
    monkeypatch.setitem(STATE_ESTIMATORS.builtin, 'failing',
                        'test.unit.test_sensor_suite:Failing')
    STATE_ESTIMATORS.cache_clear()
    try:
        result = simulate(scenario(state_estimator='failing'), CONFIG)
    finally:
        STATE_ESTIMATORS.cache_clear()
    assert result.failures == [
        "state estimator 'failing' failed at 0.500 s: update raised RuntimeError: matrix not "
        'positive definite; its last good estimate was held from then on, marked stale '
        '(infinite std): the fallback flew']
    assert np.all(result.state_estimate[100:] == result.state_estimate[99])


# Vehicles that differ in all a batch of runs on the rig's sensors may differ in: noise and
# biases, latency, dropout, seed, the rotor fault, and sensor faults (one goes stale and flies
# the fallback, one has its IMU frozen, one an accelerometer bias step).
BATCH_RUNS = (
    {'seed': 3},
    {'seed': 4, 'sensors': {**SUITE, 'faults': [{'sensor': 'mocap', 'kind': 'outage',
                                                 'start': 0.2}]}},
    {'seed': 5, 'faults': [{'rotor': 2, 'k': 0.7, 'start': 0.5}],
     'sensors': {**SUITE, 'faults': [{'sensor': 'imu', 'kind': 'freeze', 'start': 0.6,
                                      'end': 0.8}]}},
    {'seed': 6, 'sensors': {'imu': {**SUITE['imu'], 'gyro_noise': 0.01},
                            'mocap': {**SUITE['mocap'], 'latency': 0.02, 'dropout': 0.05},
                            'faults': [{'sensor': 'imu', 'kind': 'bias_step',
                                        'channel': 'accel_z', 'value': 1.0, 'start': 1.0}]}},
)
COMPARED = ('state', 'state_delayed', 'effort', 'thrust_cmd', 'thrust_applied',
            'state_estimate', 'state_std', 'imu', 'mocap')


def test_a_batch_on_the_rigs_sensors_equals_its_runs_flown_alone():
    runs = [scenario(duration=2.5, **changes) for changes in BATCH_RUNS]
    batch = simulate_batch(runs, CONFIG)
    for run, batched in zip(runs, batch):
        alone = simulate(run, CONFIG)
        for name in COMPARED:
            np.testing.assert_allclose(getattr(batched, name), getattr(alone, name), rtol=0,
                                       atol=1e-9, err_msg=name)
        np.testing.assert_array_equal(batched.sensor_warnings, alone.sensor_warnings)
        np.testing.assert_array_equal(batched.stale, alone.stale)
        assert batched.failures == alone.failures == []
    stale = [result.stale.any() for result in batch]
    assert stale == [False, True, False, False]      # the fallback flew for one vehicle alone
    fallback = 0.9 * CONFIG.vehicle.hover_thrust
    np.testing.assert_allclose(batch[1].thrust_cmd[batch[1].stale], fallback)
    assert np.isnan(batch[1].telemetry['surfaces'][batch[1].stale]).all()
    assert not np.isnan(batch[0].telemetry['surfaces']).any()
    warned = [{name for w in result.sensor_warnings for name in w.split('|') if name}
              for result in batch]
    assert 'imu_frozen' in warned[2] and 'imu_frozen' not in warned[0] | warned[1]


def test_a_batch_keeps_the_suites_samples_only_when_asked():
    """Without 'imu' and 'mocap' among the signals a batch keeps neither (a campaign reads
    neither; 256 runs of 5 s hold ~70 MB of IMU rows), and flies the same numbers."""
    runs = [scenario(duration=0.5, seed=seed) for seed in (3, 4)]
    everything = simulate_batch(runs, CONFIG)
    lean = simulate_batch(runs, CONFIG, signals=('state',))
    only_imu = simulate_batch(runs, CONFIG, signals=('state', 'imu'))
    for full, bare, imu in zip(everything, lean, only_imu):
        assert len(full.imu) > 400 and len(full.mocap) > 20
        assert bare.imu is None and bare.mocap is None and imu.mocap is None
        np.testing.assert_array_equal(imu.imu, full.imu)
        np.testing.assert_array_equal(bare.state_estimate, full.state_estimate)
        np.testing.assert_array_equal(bare.state, full.state)


def test_a_batch_of_suites_without_an_imu_equals_its_runs_alone():
    # each vehicle's suite on its own column (there are no IMU samples to take as arrays)
    mocap = {'mocap': SUITE['mocap']}
    runs = [scenario(duration=0.5, state_estimator=None, seed=seed, sensors=mocap)
            for seed in (3, 4)]
    for batched, run in zip(simulate_batch(runs, CONFIG), runs):
        alone = simulate(run, CONFIG)
        assert len(batched.mocap) > 20 and batched.imu.shape == (0, 7)
        np.testing.assert_allclose(batched.mocap, alone.mocap, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batched.state, alone.state, rtol=0, atol=1e-9)


def test_a_batch_shares_its_state_estimator_and_imu_rate():
    runs = [scenario(), scenario(state_estimator=None)]
    with pytest.raises(ValueError, match='state estimator ekf, a sensor suite.*estimators'):
        simulate_batch(runs, CONFIG)
    slow = scenario(sensors={**SUITE, 'imu': {**SUITE['imu'], 'rate': 200.0}})
    with pytest.raises(ValueError, match=r'IMU samples per step differ \(\[1, 5\]\)'):
        simulate_batch([scenario(), slow], CONFIG)


def test_a_state_estimator_that_fails_in_a_batch_raises_and_each_run_alone_says_it(
        monkeypatch):
    monkeypatch.setitem(STATE_ESTIMATORS.builtin, 'failing',
                        'test.unit.test_sensor_suite:Failing')
    STATE_ESTIMATORS.cache_clear()
    try:
        runs = [scenario(state_estimator='failing', seed=seed) for seed in range(3)]
        with pytest.raises(StateEstimatorError,
                           match="state estimator 'failing' at 0.500 s: update raised"):
            simulate_batch(runs, CONFIG)
        from quad_ftc_ros.evaluation.executor import evaluate_in_process
        said = evaluate_in_process(lambda result: result.failures, runs, CONFIG,
                                   signals=('state',), on_error=lambda s, exc: 'raised')
    finally:
        STATE_ESTIMATORS.cache_clear()
    # the batch raised, so each run was flown alone, and each says its own failure
    assert [len(lines) for lines in said] == [1, 1, 1]
    assert all("'failing' failed at 0.500 s" in lines[0] for lines in said)
