"""No silent success: every way a plug-in, a sensor, a bound or a file can be wrong that once
passed unseen is refused or failed here, in one line naming what, where and when."""

from __future__ import annotations

import dataclasses
from pathlib import Path
import re

import numpy as np
import pytest
import yaml

from quad_ftc_ros.campaigns.engine import chunk_rows
from quad_ftc_ros.campaigns.spec import parse_campaign
from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.controllers import registry as laws
from quad_ftc_ros.core.controllers.fallback import FallbackParams
from quad_ftc_ros.core.controllers.host import LawError
from quad_ftc_ros.core.errors import ConfigError, plain
from quad_ftc_ros.core.estimators.host import checked_estimate, EstimatorError
from quad_ftc_ros.core.estimators.registry import ESTIMATORS
from quad_ftc_ros.core.params import load_yaml
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.state_estimators.host import checked_state_estimate, StateEstimatorError
from quad_ftc_ros.core.state_estimators.registry import STATE_ESTIMATORS
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()
PLUGINS = 'test.plugins.quad_ftc_test_laws.quad_ftc_test_laws'
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def test_plugins(monkeypatch):
    """The test plug-in package's plug-ins of every kind, as if installed."""
    kinds = {laws.LAWS: {'batch_nan': 'BatchNan', 'bounded': 'Bounded'},
             ESTIMATORS: {'nan_decisions': 'NanDecisions'},
             STATE_ESTIMATORS: {'string_warnings': 'StringWarnings'}}
    for kind, plugins in kinds.items():
        monkeypatch.setattr(kind, 'plugins', lambda plugins=plugins: {
            name: f'{PLUGINS}:{attribute}' for name, attribute in plugins.items()})
        kind.cache_clear()
    yield
    for kind in kinds:
        kind.cache_clear()


def record(name: str, **changes) -> dict:
    """A bundled scenario's record (source dropped), with ``changes`` laid over it."""
    data = load_yaml(REPO / 'msg_configs' / 'scenarios' / f'{name}.yaml')
    data.update(changes)
    return data


def suite_record(**changes) -> dict:
    return record('hover_fault_suite', faults=[], **changes)


# -- a plug-in's output, in single and batch runs alike --------------------------------------

def test_nan_decisions_are_a_failure_not_a_false_alarm(test_plugins):
    scenario = parse_scenario(record('hover_fault_ekf', duration=2.0, estimator={
        'name': 'nan_decisions', 'params': {'after': 1.0}}), 'test')
    result = simulate(scenario, CONFIG)
    assert result.failures == [
        "estimator 'nan_decisions' failed at 1.000 s: decisions [nan, nan, nan, nan] are not "
        'each one of 0, 1, 2 (0 healthy, 1 loss of effectiveness, 2 stuck); its last good '
        'estimate was held from then on']
    assert not np.any(result.fault_decision)        # never read as declared
    rows = chunk_rows(([('run', scenario)], CONFIG))
    assert rows[0]['status'] == 'error' and 'decisions [nan' in rows[0]['error']


def test_a_decision_is_a_code_and_a_stuck_one_carries_its_thrust():
    k, std = np.array([1.0, 0.6, 1.0, 1.0]), np.full(4, 0.01)
    as_bools = checked_estimate('x', 5, (k, std, [False, True, False, False]))
    assert as_bools.decision.tolist() == [0, 1, 0, 0] and as_bools.faulty.tolist() == [
        False, True, False, False] and np.isnan(as_bools.stuck_thrust).all()
    stuck = checked_estimate('x', 5, (k, std, [0, 2, 0, 1], [9.0, 1.25, 9.0, 9.0]))
    assert stuck.decision.tolist() == [0, 2, 0, 1]
    assert np.isnan(stuck.stuck_thrust[[0, 2, 3]]).all() and stuck.stuck_thrust[1] == 1.25
    with pytest.raises(EstimatorError, match=r'decisions \[0, 3, 0, 0\] are not each one of '
                       r'0, 1, 2'):
        checked_estimate('x', 5, (k, std, [0, 3, 0, 0]))
    for thrust in (None, [np.nan] * 4, [0.0, -0.1, 0.0, 0.0]):
        with pytest.raises(EstimatorError, match=r'stuck thrust .* of the rotors declared '
                           r'stuck \(\[2\]\) is not finite and >= 0 N'):
            checked_estimate('x', 5, (k, std, [0, 2, 0, 0]) + ((thrust,) if thrust else ()))
    with pytest.raises(EstimatorError, match='of 4 rotors each'):
        checked_estimate('x', 5, (k, std, [0, 0, 0, 0], [1.0]))


def test_a_warning_given_as_a_string_is_a_failure(test_plugins):
    scenario = parse_scenario(suite_record(duration=1.0, state_estimator={
        'name': 'string_warnings', 'params': {'after': 0.5}}), 'test')
    result = simulate(scenario, CONFIG)
    assert result.failures == [
        "state estimator 'string_warnings' failed at 0.500 s: warnings must be a sequence of "
        "names (strings), got 'mocap_lost'; its last good estimate was held from then on, "
        'marked stale (infinite std): the fallback flew']
    assert set(result.sensor_warnings[:100]) == {''}    # no characters taken for names


def test_a_batch_checks_each_vehicle_and_its_bad_run_alone_is_the_error_row(test_plugins):
    base = dataclasses.replace(load_scenario('nominal', controller='batch_nan'), duration=1.0)
    runs = [dataclasses.replace(base, reference=dataclasses.replace(base.reference, x=x))
            for x in (0.0, 7.0, 0.0)]
    with pytest.raises(LawError, match=r"'batch_nan' at 0\.500 s: non-finite efforts "
                                       r'\[nan, nan, nan, nan\] for a finite state \(vehicle 1'):
        simulate_batch(runs, CONFIG)
    rows = chunk_rows(([(f'r{i}', s) for i, s in enumerate(runs)], CONFIG))
    assert [row['status'] for row in rows] == ['ok', 'error', 'ok']
    assert 'non-finite efforts [nan, nan, nan, nan]' in rows[1]['error']


def test_failure_lines_show_plain_numbers():
    assert plain(np.array([1.0, np.nan, 0.5])) == '[1, nan, 0.5]'
    assert plain(np.float64(0.25)) == '0.25'
    error = LawError('x', 0, f'non-finite efforts {plain(np.array([np.inf, 1.0]))}')
    assert 'np.float64' not in str(error) and '[inf, 1]' in str(error)


# -- a state estimate goes stale when its inputs stop ----------------------------------------

def first_stale(result, after: float) -> float:
    t = result.t
    return float(t[np.argmax(result.stale & (t >= after))])


def fallback_flown(result, k: int) -> bool:
    hover = CONFIG.vehicle.hover_thrust * FallbackParams().thrust
    return bool(np.allclose(result.thrust_cmd[k], hover))


@pytest.mark.parametrize('kind', ['outage', 'freeze'])
def test_an_imu_that_stops_or_freezes_makes_the_controller_fall_back(kind):
    """Today's rule: within 0.25 s after the last usable sample (position 1-sigma over 0.2 m
    0.2 s after it), not a frozen estimate flown into the ground."""
    scenario = parse_scenario(suite_record(duration=4.0, sensors={
        **load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault_suite.yaml')['sensors'],
        'faults': [{'sensor': 'imu', 'kind': kind, 'start': 2.0}]}), 'test')
    result = simulate(scenario, CONFIG)
    onset = first_stale(result, 2.0)
    assert 2.15 <= onset <= 2.25, onset
    k = int(round(onset * 200))
    assert result.stale[k:].all() and fallback_flown(result, k) and fallback_flown(result, -1)
    assert not result.stale[:400].any()
    tilt = np.degrees(np.hypot(result.state[:, 6], result.state[:, 8]))
    assert tilt.max() < 5.0, tilt.max()
    std = result.state_std
    assert std[k, 0] > 0.2 and np.all(np.diff(std[k:, 0]) > 0)     # it keeps growing


def test_a_failed_state_estimator_is_stale_from_its_failure_on(test_plugins):
    scenario = parse_scenario(suite_record(duration=1.0, state_estimator={
        'name': 'string_warnings', 'params': {'after': 0.5}}), 'test')
    result = simulate(scenario, CONFIG)
    assert not result.stale[:100].any() and result.stale[100:].all()
    assert np.all(np.isinf(result.state_std[100:])) and fallback_flown(result, 100)


@pytest.mark.parametrize('entry, value', [('state', np.nan), ('state', np.inf),
                                          ('std', np.nan), ('std', np.inf), ('std', -1e-9)])
def test_a_state_estimate_not_finite_or_with_a_negative_std_is_a_failure(entry, value):
    estimate = {'state': np.zeros(12), 'std': np.ones(12)}
    estimate[entry][7] = value
    with pytest.raises(StateEstimatorError, match=r"state estimator 'se' at 0\.250 s: non-finite "
                       r'estimate .* or negative std'):
        checked_state_estimate('se', 250_000_000, (estimate['state'], estimate['std'], ()))
    fine = checked_state_estimate('se', 0, (np.zeros(12), np.zeros(12), ['imu_lost']))
    assert fine.warnings == ('imu_lost',) and not fine.std.any()


def test_noise_free_sensors_raise_no_warning():
    """A noise-free sensor on a vehicle at rest repeats itself: good data, not a freeze."""
    quiet = {'imu': {'rate': 1000.0}, 'mocap': {'rate': 100.0, 'latency': 0.012}}
    result = simulate(parse_scenario(suite_record(duration=3.0, sensors=quiet), 'test'), CONFIG)
    assert set(result.sensor_warnings) == {''}
    assert result.state_std[-1, 0] < 0.01 and not result.stale.any()


def test_a_freeze_is_still_seen_on_noisy_sensors():
    sensors = load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault_suite.yaml')['sensors']
    for sensor, start in (('imu', 1.0), ('mocap', 1.0)):
        scenario = parse_scenario(suite_record(duration=1.5, sensors={**sensors, 'faults': [
            {'sensor': sensor, 'kind': 'freeze', 'start': start}]}), 'test')
        warnings = simulate(scenario, CONFIG).sensor_warnings
        assert f'{sensor}_frozen' not in '|'.join(warnings[:200])
        assert f'{sensor}_frozen' in warnings[205], warnings[205]


# -- bounds where the scenario is read -------------------------------------------------------

@pytest.mark.parametrize('params, key, reason', [
    ({'dwell': -0.5}, 'estimator.params.dwell', 'must be >= 0'),
    ({'confidence': -50.0}, 'estimator.params.confidence', 'must be >= 0'),
    ({'release': 0.2}, 'estimator.params.release', r'within \[0, threshold\)'),
    ({'threshold': 1.5}, 'estimator.params.threshold', r'within \(0, 1\)'),
])
def test_an_estimator_parameter_out_of_its_bounds_is_refused(params, key, reason):
    with pytest.raises(ConfigError, match=reason) as info:
        parse_scenario(record('hover_fault_ekf', estimator={'name': 'ekf', 'params': params}),
                       'file.yaml')
    assert info.value.key == key


def test_a_plugin_parameter_over_its_declared_high_is_refused(test_plugins):
    with pytest.raises(ConfigError, match=r'controller.params.gain: must be within \[0, 1\], '
                                          'got 2.0'):
        parse_scenario(record('nominal', controller={'name': 'bounded',
                                                     'params': {'gain': 2.0}}), 'file.yaml')
    assert parse_scenario(record('nominal', controller={'name': 'bounded', 'params': {
        'gain': 1.0}}), 'file.yaml').controller.params.gain == 1.0


@pytest.mark.parametrize('changes, key, reason', [
    ({'faults': [{'rotor': 1, 'k': 0.5, 'start': 30.0}]}, 'faults[0].start',
     'at or after the end of the run'),
    ({'duration': 8.0, 'faults': [{'rotor': 1, 'k': 0.5, 'start': 8.0}]}, 'faults[0].start',
     r'8 s is at or after the end of the run \(8 s\)'),
])
def test_a_fault_after_the_end_of_the_run_is_refused(changes, key, reason):
    with pytest.raises(ConfigError, match=reason) as info:
        parse_scenario(record('hover_fault', **{'duration': 8.0, **changes}), 'file.yaml')
    assert info.value.key == key


def suite_faults(*faults, duration: float = 5.0) -> dict:
    sensors = load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault_suite.yaml')['sensors']
    return suite_record(duration=duration, sensors={**sensors, 'faults': list(faults)})


@pytest.mark.parametrize('faults, key, reason', [
    ([{'sensor': 'mocap', 'kind': 'outage', 'start': 10.0}], 'sensors.faults[0].start',
     'at or after the end of the run'),
    ([{'sensor': 'mocap', 'kind': 'freeze', 'start': 1.0, 'end': 3.0},
      {'sensor': 'mocap', 'kind': 'outage', 'start': 2.0}], 'sensors.faults[1]',
     r'overlaps sensors.faults\[0\] \(freeze of mocap\)'),
    ([{'sensor': 'imu', 'kind': 'bias_step', 'channel': 'gyro_z', 'value': 0.1, 'start': 1.0},
      {'sensor': 'imu', 'kind': 'bias_step', 'channel': 'gyro_z', 'value': 0.2, 'start': 2.0}],
     'sensors.faults[1]', r'overlaps sensors.faults\[0\] \(bias_step of imu gyro_z\)'),
])
def test_sensor_faults_after_the_end_or_contradicting_are_refused(faults, key, reason):
    with pytest.raises(ConfigError, match=reason) as info:
        parse_scenario(suite_faults(*faults), 'file.yaml')
    assert info.value.key == key


def test_sensor_faults_that_do_not_contradict_are_kept():
    scenario = parse_scenario(suite_faults(
        {'sensor': 'mocap', 'kind': 'freeze', 'start': 1.0, 'end': 2.0},
        {'sensor': 'mocap', 'kind': 'outage', 'start': 2.0},
        {'sensor': 'imu', 'kind': 'freeze', 'start': 1.5},
        {'sensor': 'imu', 'kind': 'bias_step', 'channel': 'gyro_x', 'value': 0.1, 'start': 1.0},
        {'sensor': 'imu', 'kind': 'bias_step', 'channel': 'gyro_z', 'value': 0.1, 'start': 1.0}),
        'file.yaml')
    assert len(scenario.suite.faults) == 5


def test_a_detection_delay_beside_an_estimator_is_refused():
    given = record('hover_fault_ekf', controller={'name': 'aftsmc',
                                                  'params': {'detection_delay': 0.05}})
    with pytest.raises(ConfigError, match=r'0.05 s applies to the oracle only: with estimator '
                                          "'ekf'") as info:
        parse_scenario(given, 'file.yaml')
    assert info.value.key == 'controller.params.detection_delay'
    scenario = parse_scenario(record('hover_fault_ekf'), 'file.yaml')
    again = {k: v for k, v in scenario.record().items() if k != 'source'}
    assert parse_scenario(again, 'record').controller == scenario.controller
    assert parse_scenario(record('hover_fault', controller={'name': 'aftsmc', 'params': {
        'detection_delay': 0.05}}), 'oracle').controller.params.detection_delay == 0.05


@pytest.mark.parametrize('sensors, key', [
    ({'mocap': {'rate': 1e-320}}, 'sensors.mocap.rate'),
    ({'imu': {'rate': 1e300}}, 'sensors.imu.rate'),
])
def test_absurd_sensor_rates_are_refused_by_a_range(sensors, key):
    data = suite_record(sensors={'imu': {'rate': 1000.0}, 'mocap': {'rate': 100.0}, **sensors})
    with pytest.raises(ConfigError, match=r'must be within \[0.1, 1e\+06\] Hz') as info:
        parse_scenario(data, 'file.yaml')
    assert info.value.key == key


@pytest.mark.parametrize('rate', [1e-320, 0.5, 1e6])
def test_absurd_control_rates_are_refused_by_a_range(rate):
    with pytest.raises(ConfigError, match=r'control_rate: must be within \[1, 100000\] Hz'):
        parse_scenario(record('nominal', control_rate=rate), 'file.yaml')


def test_a_zero_timeout_of_the_state_ekf_is_refused():
    for key in ('mocap_timeout', 'imu_timeout'):
        with pytest.raises(ConfigError, match=f'{key}: must be > 0 s'):
            parse_scenario(suite_record(state_estimator={'name': 'ekf', 'params': {key: 0}}),
                           'file.yaml')


# -- the commands: refused before anything runs ----------------------------------------------

def scenario_file(tmp_path, data) -> Path:
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize('command', [['sim'], ['run', '--composed'], ['run']])
def test_a_bound_broken_is_exit_2_before_any_node_starts(tmp_path, capsys, monkeypatch,
                                                         command):
    from quad_ftc_ros.cli import main

    monkeypatch.chdir(tmp_path)
    path = scenario_file(tmp_path, record('hover_fault_ekf', estimator={
        'name': 'ekf', 'params': {'dwell': -0.5}}))
    assert main([command[0], str(path), *command[1:]]) == 2
    err = capsys.readouterr().err
    assert err == (f'quad-ftc {command[0]}: error: {path}: estimator.params.dwell: must be >= 0, '
                   'got -0.5 (estimator ekf)\n'), err
    assert not (tmp_path / 'bags').exists()


def test_compare_refuses_a_bound_broken_before_it_flies(tmp_path, capsys):
    from quad_ftc_ros.cli import main

    path = scenario_file(tmp_path, record('hover_fault_ekf', estimator={
        'name': 'ekf', 'params': {'confidence': -50.0}}))
    assert main(['compare', '--laws', 'aftsmc', '--scenarios', str(path)]) == 2
    assert 'estimator.params.confidence: must be >= 0' in capsys.readouterr().err


def test_sim_out_into_a_folder_it_cannot_write_is_refused_before_the_run(capsys):
    from quad_ftc_ros.cli import main

    assert main(['sim', 'paper_fig4_dsf', '--out', '/proc/arrays.npz']) == 2
    out, err = capsys.readouterr()
    assert err.startswith('quad-ftc sim: error: --out /proc/arrays.npz: cannot write into '
                          '/proc (') and err.count('\n') == 1, err
    assert 'steps' not in out                     # the run never started


def test_a_campaign_too_large_for_memory_is_refused_in_a_moment(tmp_path, capsys):
    from quad_ftc_ros.cli import main

    path = tmp_path / 'huge.yaml'
    path.write_text(yaml.safe_dump({'name': 'huge', 'base': 'nominal', 'set': {
        'duration': 1.0}, 'random': {'n': 1_000_000_000, 'vary': {
            'plant.mass': {'uniform': [0.6, 0.7]}}}}))
    assert main(['campaign', str(path), '--out', str(tmp_path / 'out')]) == 2
    err = capsys.readouterr().err
    assert 'random.n: 1,000,000,000 runs take about' in err and 'GB of memory are free' in err
    assert not (tmp_path / 'out').exists()
    small = parse_campaign({'name': 's', 'base': 'nominal', 'random': {
        'n': 3, 'vary': {'plant.mass': {'uniform': [0.6, 0.7]}}}}, 'small.yaml')
    assert len(small.runs()) == 3


def test_two_roles_on_one_topic_are_refused_at_start():
    from quad_ftc_ros.ros.topics import parse_topic_map

    data = load_yaml(REPO / 'msg_configs' / 'topics' / 'sim.yaml')
    data['topics']['fault_estimate']['name'] = '/quad/thrust_cmd'
    with pytest.raises(ConfigError, match=r'topics.fault_estimate.name: /quad/thrust_cmd is '
                                          'the topic of role thrust_cmd already'):
        parse_topic_map(data, 'map.yaml')


def test_string_parameters_are_written_quoted(tmp_path):
    from quad_ftc_ros.ros.run.params_files import write_params_file

    path = tmp_path / 'params.yaml'
    write_params_file(path, {'n': {'ros__parameters': {'mode': 'nan', 'flag': 'true',
                                                       'number': 1e5, 'names': ['on', 'x']}}})
    text = path.read_text()
    assert "mode: 'nan'" in text and "flag: 'true'" in text and "- 'on'" in text, text
    assert 'number: 100000.0' in text and 'ros__parameters:' in text
    assert yaml.safe_load(text)['n']['ros__parameters']['mode'] == 'nan'


def test_a_fault_estimate_message_is_named_even_when_preallocated_bare():
    from sensor_msgs.msg import JointState

    from quad_ftc_ros.core.estimators.host import HEALTHY
    from quad_ftc_ros.ros.conversions import fault_estimate_message, ROTOR_NAMES

    msg = fault_estimate_message(HEALTHY, 5_000_000, out=JointState())
    assert list(msg.name) == list(ROTOR_NAMES) == ['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4']
    assert msg.header.frame_id == 'base_link' and len(msg.position) == 4


def test_the_decision_codes_go_over_the_topics_with_their_kind():
    from quad_ftc_ros.ros.conversions import (
        decision_diagnostics,
        fault_estimate_from_message,
        fault_estimate_message,
        MessageError,
        stuck_thrust_from_message,
        stuck_thrust_message,
    )

    estimate = checked_estimate('mm', 5, (np.array([1.0, 0.5, 1.0, 0.9]), np.full(4, 0.01),
                                          [0, 2, 0, 1], [np.nan, 0.75, np.nan, np.nan]))
    msg = fault_estimate_message(estimate, 5_000_000)
    assert list(msg.velocity) == [0.0, 2.0, 0.0, 1.0]
    stamp, k_hat, codes = fault_estimate_from_message(msg)
    assert stamp == 5_000_000 and codes.tolist() == [0, 2, 0, 1]
    # the stuck rotor's thrust, beside the estimate that declares it
    stuck = stuck_thrust_message(estimate.stuck_thrust, 5_000_000)
    assert stuck_thrust_from_message(stuck)[0] == 5_000_000
    assert np.isnan(stuck_thrust_from_message(stuck)[1][[0, 2, 3]]).all()
    assert stuck_thrust_from_message(stuck)[1][1] == 0.75
    for effort, why in (([np.nan] * 4, 'one a thrust'), ([np.nan, -0.1, np.nan, np.nan], '>= 0'),
                        ([np.nan, np.inf, np.nan, np.nan], '>= 0'), ([0.75] * 3, '3 entries')):
        stuck.effort = effort
        with pytest.raises(MessageError, match=re.escape(why)):
            stuck_thrust_from_message(stuck)
    msg.velocity = [0.0, 3.0, 0.0, 0.0]
    with pytest.raises(MessageError, match=r'velocity \(the decisions\) \[0, 3, 0, 0\]: each '
                       r'must be one of 0, 1, 2'):
        fault_estimate_from_message(msg)
    status = decision_diagnostics('fault_estimator', estimate, 5_000_000).status
    assert [s.message for s in status] == ['healthy', 'declared faulty: stuck', 'healthy',
                                           'declared faulty: loss of effectiveness']
    assert {v.key: v.value for v in status[1].values}['stuck_thrust'] == '0.7500'
    assert 'stuck_thrust' not in {v.key for v in status[3].values}


def test_a_campaign_value_out_of_its_bounds_is_refused_when_the_file_is_read():
    with pytest.raises(ConfigError, match=r'grid.estimator.params.dwell = -0.5: '
                                          r'estimator.params.dwell: must be >= 0'):
        parse_campaign({'name': 'c', 'base': 'hover_fault_ekf',
                        'grid': {'estimator.params.dwell': [0.02, -0.5]}}, 'c.yaml')
