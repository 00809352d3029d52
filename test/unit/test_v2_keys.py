"""The v2 keys: fault kinds at their exact steps, the sensor model's and the gusts' statistics,
the disturbance's physics against an independent integration, and every new key validated."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from scipy.integrate import solve_ivp

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.disturbance import Disturbance, Wind
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.faults import Fault, FaultBatch, FaultSchedule
from quad_ftc_ros.core.model import dynamics, STATE_NAMES
from quad_ftc_ros.core.randomness import StepDraws, uniforms
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.sensors import SensorModel, Sensors
from quad_ftc_ros.core.timebase import seconds_to_ns
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros.run.golden import golden_dir
from quad_ftc_ros.ros.run.params_files import node_parameters

CONFIG = load_model_config()
PERIOD_NS = 5_000_000          # 200 Hz
STAMPS = np.arange(2000, dtype=np.int64) * PERIOD_NS
COMMAND = np.array([1.5, 1.6, 1.7, 1.8])


def states_at(faults, steps):
    table = FaultSchedule(faults).table(STAMPS)
    return {k: (table.k[k], None if table.stuck is None else table.stuck[k]) for k in steps}


def test_loss_of_effectiveness_acts_from_its_start_step_to_before_its_end_step():
    fault = Fault(rotor=2, k=0.6, start=1.0, end=2.0)
    k = FaultSchedule([fault]).effectiveness_table(STAMPS)[:, 1]
    assert_array_equal(np.nonzero(k != 1.0)[0], np.arange(200, 400))
    assert set(k[200:400]) == {0.6}


def test_a_ramp_falls_linearly_from_1_to_k_over_its_ramp_then_holds():
    fault = Fault(rotor=3, kind='ramp', k=0.5, start=1.0, ramp=2.0)   # 400 steps
    k = FaultSchedule([fault]).effectiveness_table(STAMPS)[:, 2]
    assert set(k[:200]) == {1.0}
    steps = np.arange(200, 601)
    assert_allclose(k[steps], 1.0 - 0.5 * (steps - 200) / 400, rtol=0, atol=1e-15)
    assert k[300] == 0.875 and k[600] == 0.5 and set(k[600:]) == {0.5}


def test_an_intermittent_rotor_is_at_k_for_duty_of_each_period_then_healthy():
    fault = Fault(rotor=4, kind='intermittent', k=0.0, start=3.0, end=9.0, period=1.0,
                  duty=0.3)
    k = FaultSchedule([fault]).effectiveness_table(np.arange(2000) * PERIOD_NS)[:, 3]
    # 200 steps per period, the first 60 of each at k; from 9 s (step 1800) healthy again.
    low = np.nonzero(k == 0.0)[0]
    expected = np.concatenate([np.arange(600 + 200 * p, 660 + 200 * p) for p in range(6)])
    assert_array_equal(low, expected)
    assert set(k[np.setdiff1d(np.arange(2000), low)]) == {1.0}


def test_a_stuck_rotor_produces_its_thrust_whatever_is_commanded_and_reports_it():
    schedule = FaultSchedule([Fault(rotor=2, kind='stuck', thrust=1.2, start=0.5, end=1.0)])
    assert schedule.has_stuck
    before, during, after = (schedule.state(seconds_to_ns(t)) for t in (0.495, 0.5, 1.0))
    assert_array_equal(during.apply(COMMAND), [1.5, 1.2, 1.7, 1.8])
    assert_array_equal(during.apply(COMMAND * 0.0), [0.0, 1.2, 0.0, 0.0])
    assert_array_equal(during.k, [1.0, 0.0, 1.0, 1.0])
    assert np.isnan(during.stuck[[0, 2, 3]]).all() and during.stuck[1] == 1.2
    for healthy in (before, after):
        assert_array_equal(healthy.apply(COMMAND), COMMAND)
        assert np.isnan(healthy.stuck).all()


def test_the_injector_the_table_and_the_batch_share_one_evaluation():
    faults = [Fault(rotor=1, kind='intermittent', k=0.2, start=0.13, period=0.35, duty=0.4),
              Fault(rotor=2, kind='stuck', thrust=0.9, start=1.0, end=4.0),
              Fault(rotor=3, kind='ramp', k=0.3, start=0.5, ramp=1.3, end=7.5),
              Fault(rotor=4, k=0.7, start=2.0)]
    schedule = FaultSchedule(faults)
    table = schedule.table(STAMPS)
    batch = FaultBatch([FaultSchedule(), schedule])
    for step in range(0, 2000, 7):
        alone, together = schedule.state(int(STAMPS[step])), batch.state(int(STAMPS[step]))
        assert_array_equal(alone.k, table.k[step])
        assert_array_equal(together.k[:, 1], table.k[step])
        assert_array_equal(together.k[:, 0], np.ones(4))
        assert_array_equal(alone.stuck, table.stuck[step])
        assert_array_equal(together.stuck[:, 1], table.stuck[step])


def test_the_draws_of_a_step_depend_on_the_seed_and_the_step_only():
    whole = uniforms(11, 0, 1000)
    draws = StepDraws(11)
    for step in (999, 3, 512, 0, 255, 256):     # any order, across chunk boundaries
        assert_array_equal(draws(step), whole[step])
        assert_array_equal(uniforms(11, step, 1)[0], whole[step])
    assert not np.array_equal(uniforms(12, 0, 1000), whole)
    assert 0.0 < whole.min() and whole.max() < 1.0


def test_sensor_noise_has_the_bias_as_mean_and_its_std_and_drops_at_its_rate():
    noise = np.zeros(12)
    noise[[0, 4, 6]] = (0.05, 0.01, 0.002)
    bias = np.zeros(12)
    bias[[4, 10]] = (0.02, -0.1)
    sensors = Sensors.of(SensorModel(noise=noise, bias=bias, dropout=0.1))
    draws = StepDraws(5)
    state = np.linspace(-1.0, 1.0, 12)
    samples = np.array([sensors.measure(draws(k), state) for k in range(20000)])
    errors = samples - state
    kept = np.concatenate([[True], np.any(samples[1:] != samples[:-1], axis=1)])
    assert abs((1.0 - kept.mean()) - 0.1) < 0.01          # dropout rate 10 %, 20 000 samples
    fresh = errors[kept]
    standard_error = noise / np.sqrt(len(fresh))
    assert np.all(np.abs(fresh.mean(axis=0) - bias) <= 4 * standard_error + 1e-12)
    assert_allclose(fresh.std(axis=0), noise, rtol=0.03, atol=1e-12)
    assert_allclose(errors[:, noise == 0.0], np.broadcast_to(bias[noise == 0.0], (20000, 9)),
                    rtol=0, atol=1e-12)


def test_a_dropped_sample_is_the_previous_measurement_and_the_first_is_never_dropped():
    sensors = Sensors.of(SensorModel(noise=np.full(12, 0.1), dropout=0.5))
    draws = StepDraws(8)
    samples = [sensors.measure(draws(k), np.full(12, float(k))) for k in range(200)]
    assert np.all(np.abs(samples[0] - 0.0) < 1.0)
    for k in range(1, 200):
        dropped = draws(k)[12] < 0.5
        assert np.array_equal(samples[k], samples[k - 1]) == dropped


def test_gusts_have_their_std_and_correlation_time():
    period, tau = 0.005, 0.5
    wind = Wind.of(Disturbance(force=(0.3, 0.0, -0.1), gust_std=(0.2, 0.1, 0.0), tau=tau),
                   period)
    draws = StepDraws(21)
    forces = np.array([wind.force(draws(k)) for k in range(400_000)])   # 2000 s, 4000 tau
    gust = forces - (0.3, 0.0, -0.1)
    assert_allclose(gust.std(axis=0), (0.2, 0.1, 0.0), rtol=0.05, atol=1e-15)
    assert abs(gust[:, 0].mean()) < 0.2 * 0.05
    lag = round(tau / period)                        # one tau: correlation 1/e
    x = gust[:, 0] - gust[:, 0].mean()
    correlation = np.dot(x[:-lag], x[lag:]) / np.dot(x, x)
    assert abs(correlation - np.exp(-1.0)) < 0.03
    # the correlation time from the data: where the autocorrelation crosses 1/e
    lags = np.arange(1, 3 * lag)
    curve = np.array([np.dot(x[:-j], x[j:]) for j in lags]) / np.dot(x, x)
    measured = lags[np.argmax(curve < np.exp(-1.0))] * period
    assert abs(measured - tau) < 0.05 * tau


def test_one_step_of_the_golden_bag_matches_an_independent_integration_with_its_force():
    bag = read_bag(golden_dir() / 'fig4_real_world')
    scenario = load_scenario('fig4_real_world')
    plant = scenario.plant_vehicle(CONFIG.vehicle)
    assert plant.mass == 0.70 and plant.inertia_z == 0.014
    states = bag['/quad/odom'].values['state']
    applied = bag['/quad/thrust_applied'].values['effort']
    wrench = bag['/quad/disturbance'].values['wrench']
    assert_array_equal(bag['/quad/disturbance'].stamp_ns, bag['/quad/odom'].stamp_ns)
    assert_array_equal(wrench[:, 3:], 0.0)
    assert np.all(np.abs(wrench[:, :2]).max(axis=0) > 0.2)    # gusts on top of 0.2, -0.1 N
    for k in (0, 1234, 2450, 3999 - 1):        # the stuck window is 2400..2599
        force = wrench[k, :3]

        def rhs(t, x):
            rates = dynamics(t, x, applied[k], plant)   # undisturbed body, then F / m
            rates[[1, 3, 5]] += force / plant.mass
            return rates
        exact = solve_ivp(rhs, (0.0, 0.005), states[k], method='DOP853', rtol=1e-12,
                          atol=1e-13).y[:, -1]
        assert_allclose(states[k + 1], exact, rtol=0, atol=1e-9, err_msg=f'step {k}')
        without = solve_ivp(lambda t, x: dynamics(t, x, applied[k], plant), (0.0, 0.005),
                            states[k], method='DOP853', rtol=1e-12, atol=1e-13).y[:, -1]
        assert np.max(np.abs(states[k + 1] - without)) > 1e-6    # the force did act


def test_the_bag_records_the_seed_and_the_v2_keys_and_reads_back_to_the_scenario():
    bag = read_bag(golden_dir() / 'fig4_real_world')
    record = json.loads(bag.custom_data['quad_ftc_ros.scenario'])
    assert record['seed'] == 2026
    assert record['plant'] == {'mass': 0.70, 'inertia_z': 0.014}
    again = parse_scenario({k: v for k, v in record.items() if k != 'source'}, 'bag')
    assert again.record() == {**record, 'source': 'bag'}
    assert_array_equal(simulate(again).state, simulate(load_scenario('fig4_real_world')).state)


def test_a_scenario_without_v2_keys_records_as_before():
    record = load_scenario('paper_fig4_dsf').record()
    assert not {'seed', 'sensors', 'disturbance', 'plant'} & set(record)
    assert record['faults'] == [{'rotor': 1, 'k': 0.75, 'start': 2.0, 'end': None}]


def test_the_seed_changes_the_noise_and_nothing_else():
    base = load_scenario('fig4_real_world')
    short = dataclasses.replace(base, duration=1.0)
    one, same, other = (simulate(dataclasses.replace(short, seed=seed))
                        for seed in (1, 1, 2))
    assert_array_equal(one.state, same.state)
    assert not np.array_equal(one.state_delayed, other.state_delayed)
    quiet = dataclasses.replace(short, sensors=SensorModel(), disturbance=Disturbance())
    assert_array_equal(simulate(dataclasses.replace(quiet, seed=1)).state,
                       simulate(dataclasses.replace(quiet, seed=2)).state)


def test_the_plant_flies_the_plant_keys_and_the_controller_keeps_the_nominal_vehicle(tmp_path):
    scenario = load_scenario('fig4_real_world')
    params = node_parameters(scenario, CONFIG, tmp_path / 'bag', realtime=False)
    assert params['plant']['ros__parameters']['vehicle']['mass'] == 0.70
    assert params['plant']['ros__parameters']['vehicle']['inertia_z'] == 0.014
    assert params['smc_controller']['ros__parameters']['vehicle']['mass'] == 0.65
    assert params['plant']['ros__parameters']['seed'] == 2026
    assert params['delay']['ros__parameters']['seed'] == 2026
    assert params['plant']['ros__parameters']['min_subscribers']['disturbance'] == 1
    # in process: a heavier plant sinks at first, the controller's U1 is the nominal hover
    hover = parse_scenario({'name': 'h', 'duration': 0.5, 'plant': {'mass': 0.7}}, 'test')
    result = simulate(hover)
    assert result.effort[0, 0] == pytest.approx(0.65 * 9.81)
    assert result.state[-1, 4] < -1e-3


GOOD = {'name': 't', 'duration': 1.0, 'seed': 3,
        'faults': [{'rotor': 1, 'kind': 'stuck', 'thrust': 1.0, 'start': 0.5}],
        'sensors': {'noise': {'x': 0.01}, 'bias': {'z': 0.1}, 'dropout': 0.1},
        'disturbance': {'force': [0.1, 0.0, 0.0], 'gust': {'std': [0.1, 0.1, 0.0], 'tau': 1.0}},
        'plant': {'mass': 0.7}}


def changed(path: str, value):
    """GOOD with the value at a dotted path (faults.0.kind) replaced; None deletes it."""
    data = {**GOOD, 'faults': [dict(GOOD['faults'][0])], 'sensors': dict(GOOD['sensors']),
            'disturbance': {**GOOD['disturbance'], 'gust': dict(GOOD['disturbance']['gust'])}}
    *parents, last = path.split('.')
    target = data
    for key in parents:
        target = target[int(key)] if key.isdigit() else target[key]
    index = int(last) if last.isdigit() else last
    if value is None:
        del target[index]
    else:
        target[index] = value
    return data


BAD = [
    ('faults.0.kind', 'wobbly', 'faults[0].kind', "unknown fault kind 'wobbly'"),
    ('faults.0.thrust', 2.6, 'faults[0].thrust', r'within \[0, 2.54\] N'),
    ('faults.0.thrust', -0.1, 'faults[0].thrust', r'within \[0, 2.54\] N'),
    ('faults.0.thrust', None, 'faults[0].thrust',
     r'missing required key \(kind stuck needs rotor, thrust\)'),
    ('faults.0.k', 0.5, 'faults[0].k', 'unknown key for kind stuck'),
    ('faults.0', {'rotor': 2, 'kind': 'ramp', 'k': 0.5, 'ramp': 0.0}, 'faults[0].ramp',
     '> 0 s'),
    ('faults.0', {'rotor': 2, 'kind': 'intermittent', 'k': 0.5, 'period': 1.0, 'duty': 0.0},
     'faults[0].duty', r'within \(0, 1\]'),
    ('faults.0', {'rotor': 2, 'kind': 'intermittent', 'k': 0.5, 'period': 1.0, 'duty': 1.5},
     'faults[0].duty', r'within \(0, 1\]'),
    ('faults.0', {'rotor': 2, 'kind': 'intermittent', 'k': 0.5, 'period': -1.0, 'duty': 0.5},
     'faults[0].period', '> 0 s'),
    ('faults.0', {'rotor': 2, 'kind': 'intermittent', 'k': 0.5, 'duty': 0.5},
     'faults[0].period', 'missing required key .kind intermittent'),
    ('faults', [{'rotor': 1, 'kind': 'stuck', 'thrust': 1.0, 'start': 0.5},
                {'rotor': 1, 'k': 0.5, 'start': 0.8, 'end': 0.9}], 'faults[1]',
     r'overlaps faults\[0\] on rotor 1'),
    ('sensors.noise', {'x': -0.1}, 'sensors.noise.x', '>= 0'),
    ('sensors.noise', {'q': 0.1}, 'sensors.noise.q', 'unknown state'),
    ('sensors.bias', {'z': 'high'}, 'sensors.bias.z', 'expected a number'),
    ('sensors.dropout', 1.0, 'sensors.dropout', r'within \[0, 1\)'),
    ('sensors.dropout', -0.01, 'sensors.dropout', r'within \[0, 1\)'),
    ('sensors.delay', 0.1, 'sensors.delay', 'unknown key'),
    ('disturbance.force', [0.1, 0.0], 'disturbance.force', r'expected \[x, y, z\]'),
    ('disturbance.gust.std', [0.1, -0.1, 0.0], 'disturbance.gust.std[1]', '>= 0'),
    ('disturbance.gust.tau', 0.0, 'disturbance.gust.tau', '> 0 s'),
    ('disturbance.gust.sigma', 0.1, 'disturbance.gust.sigma', 'unknown key'),
    ('plant', {'weight': 0.7}, 'plant.weight', 'unknown vehicle parameter'),
    ('plant', {'mass': -0.7}, 'plant.mass', '> 0'),
    ('seed', -1, 'seed', 'integer in'),
    ('seed', 1.5, 'seed', 'integer in'),
]


@pytest.mark.parametrize('path, value, key, reason', BAD, ids=[f'{c[0]}={c[1]}' for c in BAD])
def test_every_v2_key_is_validated_naming_its_key(path, value, key, reason):
    parse_scenario(GOOD, 'good')
    with pytest.raises(ConfigError, match=reason) as info:
        parse_scenario(changed(path, value), 'scenario.yaml')
    assert (info.value.source, info.value.key) == ('scenario.yaml', key)


@pytest.mark.slow
def test_a_bad_v2_key_is_one_line_and_exit_2_for_sim_and_run(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('name: bad\nduration: 1.0\nsensors: {dropout: 1.0}\n')
    for command in (['sim', str(path)], ['run', str(path), '--bag', str(tmp_path / 'bag')]):
        done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', *command],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and 'sensors.dropout' in lines[0] and str(path) in lines[0]
    assert not (tmp_path / 'bag').exists()


def test_every_state_name_is_a_sensor_key():
    noise = {name: 0.001 for name in STATE_NAMES}
    scenario = parse_scenario({'name': 'n', 'duration': 1.0, 'sensors': {'noise': noise}}, 't')
    assert_array_equal(scenario.sensors.noise, np.full(12, 0.001))
    assert scenario.random and scenario.record()['seed'] == 0


def test_the_sweeps_batch_the_v2_world_and_judge_it_as_each_run_alone():
    from quad_ftc_ros.evaluation.criteria import tracks, TRACKS_SIGNALS
    from quad_ftc_ros.evaluation.executor import evaluate_runs
    base = dataclasses.replace(load_scenario('fig4_real_world'), duration=8.0)
    variants = [dataclasses.replace(base, seed=seed, plant=(('mass', mass),))
                for seed, mass in ((1, 0.65), (2, 0.75), (3, 0.95), (4, 1.2))]
    together = evaluate_runs(tracks, variants, CONFIG, signals=TRACKS_SIGNALS, workers=1)
    alone = [tracks(simulate(s)) for s in variants]
    assert together == alone and True in alone and False in alone


@pytest.mark.parametrize('force', [(0.3, 0.0, 0.0), (0.0, -0.2, 0.0), (0.0, 0.0, 0.13)])
def test_a_disturbance_force_accelerates_the_vehicle_by_f_over_m(force):
    from quad_ftc_ros.core.plant import Plant

    vehicle = dataclasses.replace(CONFIG.vehicle, mass=0.7)
    period = 0.005
    plant = Plant(vehicle, CONFIG.rotor, substeps=5, initial_state=np.zeros(12))
    calm = Plant(vehicle, CONFIG.rotor, substeps=5, initial_state=np.zeros(12))
    hover = np.full(4, vehicle.mass * vehicle.gravity / 4)
    pushed = plant.step(hover, period, force=np.array(force))
    still = calm.step(hover, period)
    # Level and at rest the force is the only difference: v = F / m t, p = F / (2 m) t^2.
    velocity = (pushed - still)[[1, 3, 5]]
    position = (pushed - still)[[0, 2, 4]]
    assert_allclose(velocity, np.array(force) / vehicle.mass * period, rtol=1e-9, atol=1e-15)
    assert_allclose(position, np.array(force) / vehicle.mass * period ** 2 / 2, rtol=1e-9,
                    atol=1e-15)
