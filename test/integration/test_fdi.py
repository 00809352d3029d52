"""Fault detection and isolation in the real graph: the fault_estimator node gives the library's
numbers, the active law flies on them, and the node needs nothing a vehicle lacks (its replay
from a bag without the truth topics gives the same output)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
from numpy.testing import assert_allclose
import pytest
import yaml

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.params import config_dir, load_yaml
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.metrics import hold_time
from test.conftest import (
    estimates_as_paired,
    joint_state_names,
    play_golden_into_no_plant,
    REPO,
    strip_topics,
)

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
CONFIG = load_model_config()
NOISY_GUSTY = textwrap.dedent('''\
    name: fdi_check
    duration: 4.0
    reference: {x: 1.0, y: -0.5, z: 0.3}
    faults:
      - {rotor: 2, k: 0.7, start: 1.0}
    delays: table1
    controller: aftsmc
    estimator: ESTIMATOR
    seed: 7
    sensors:
      noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
              pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}
    disturbance:
      gust: {std: [0.2, 0.2, 0.05], tau: 1.0}
    ''')
TRUTH = ['/quad/fault_state', '/quad/thrust_applied', '/quad/odom']


@pytest.mark.parametrize('estimator', ['{name: ekf, params: {threshold: 0.15}}', 'mm'])
def test_the_estimator_in_the_graph_equals_the_library_and_replays_without_the_truth(
        tmp_path, estimator):
    scenario_file = tmp_path / 'fdi_check.yaml'
    scenario_file.write_text(NOISY_GUSTY.replace('ESTIMATOR', estimator))
    name = 'ekf' if 'ekf' in estimator else estimator
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f'fault estimation ({name}), from the bag' in done.stdout
    assert ('recoverable: yes (from 1.000 s: rotor 2 loe k 0.7; a level hover holding the '
            'heading is attainable)') in done.stdout                 # from the bag's record
    assert '800 on each of the 9 per-step topics' in done.stdout       # + the disturbance's
    data = read_bag(bag)
    result = simulate(load_scenario(str(scenario_file)), CONFIG)
    assert result.fault_decision[:, 1].any()               # the loss was found
    estimate = data['/quad/fault_estimate']
    assert len(estimate) == 800
    assert_allclose(estimate.values['position'], result.fault_estimate, rtol=0, atol=1e-9)
    assert_allclose(estimate.values['effort'], result.fault_std, rtol=0, atol=1e-9)
    assert_allclose(estimate.values['velocity'], result.fault_decision, rtol=0, atol=0)
    assert_allclose(data['/quad/odom'].values['state'], result.state, rtol=0, atol=1e-9)
    assert_allclose(data['/quad/thrust_cmd'].values['effort'], result.thrust_cmd, rtol=0,
                    atol=1e-9)
    # /diagnostics: the decisions, every second and at each change
    assert len(data['/diagnostics']) >= 5 and data.failures == []
    names = joint_state_names(bag)
    rotors = ('rotor_1', 'rotor_2', 'rotor_3', 'rotor_4')
    assert {'/quad/fault_estimate', '/quad/thrust_cmd', '/quad/thrust_applied',
            '/quad/fault_state'} <= set(names)
    assert all(found == {rotors} for found in names.values()), names
    blind = tmp_path / 'without_the_truth'
    strip_topics(bag, blind, TRUTH)
    assert not set(TRUTH) & set(read_bag(blind).topics)
    for node in ('fault_estimator', 'smc_controller'):
        replayed = subprocess.run(CLI + ['replay', str(blind), '--node', node, '--against',
                                         str(bag)], capture_output=True, text=True, timeout=300)
        assert replayed.returncode == 0, replayed.stdout + replayed.stderr
        assert replayed.stdout.startswith(f'PASS {node}: ') and '(max abs diff 0)' in \
            replayed.stdout, replayed.stdout


def test_an_unknown_estimator_is_refused_before_any_node_starts(tmp_path):
    scenario_file = tmp_path / 'bad.yaml'
    scenario_file.write_text(NOISY_GUSTY.replace('ESTIMATOR', '{name: kalman}'))
    for command in ('run', 'sim'):
        done = subprocess.run(CLI + [command, str(scenario_file), '--bag', str(tmp_path / 'b')]
                              if command == 'run' else CLI + [command, str(scenario_file)],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stdout + done.stderr
        assert done.stderr.startswith(f'quad-ftc {command}: error: {scenario_file}: '
                                      "estimator.name: 'kalman': unknown estimator"), done.stderr
        assert 'ROS_DOMAIN_ID' not in done.stdout


def test_the_estimator_on_the_wall_clock_pairs_each_odometry_with_the_command_that_acted(
        tmp_path):
    """On the wall clock the simulated plant applies a command at its next tick, so the node
    pairs the odometry of t_k with the command stamped t_(k-2) (a pairing one step off declares
    every rotor faulty and spins the vehicle by radians), waiting for that command however late
    a starved machine delivers it. Judged on the stamps: every estimate is the library's on the
    same pairs. How well the fault is found when the machine keeps the pace is a figure of
    benchmarks/bench_realtime_fdi.py (a starved plant flies older commands than the ones it
    was sent, which no estimator on the commands can know)."""
    scenario_file = REPO / 'msg_configs' / 'scenarios' / 'fdi_realtime.yaml'
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--realtime', '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    estimate = read_bag(bag)['/quad/fault_estimate']
    assert len(estimate) == 600
    stamps, k_hat, decided = estimates_as_paired(bag, scenario_file, lag=2)
    assert np.array_equal(estimate.stamp_ns, stamps)
    assert_allclose(estimate.values['position'], k_hat, rtol=0, atol=1e-9)
    assert_allclose(estimate.values['velocity'], decided, rtol=0, atol=0)
    _, one_off, _ = estimates_as_paired(bag, scenario_file, lag=1)
    assert np.max(np.abs(one_off - k_hat)) > 1e-3      # the pairing is what is judged


def test_a_golden_bag_played_into_the_no_plant_graph_is_diagnosed_as_recorded(tmp_path):
    """The rig's case: odometry from outside, the estimator on received messages only."""
    golden, play, run, bag = play_golden_into_no_plant('hover_fault_ekf', tmp_path)
    assert play.returncode == 0 and 'played 4000 messages' in play.stdout, play.stderr
    assert run.returncode == 0, run.stdout + run.stderr
    recorded, expected = read_bag(bag), read_bag(golden)
    got, want = recorded['/quad/fault_estimate'], expected['/quad/fault_estimate']
    keep = np.isin(got.stamp_ns, want.stamp_ns)
    assert keep.sum() == len(want) == 4000       # one estimate per odometry, none lost
    # Paired by stamps, whatever the arrival times: the odometry of t_k with the command of
    # t_(k-1) (the stale-input fallback, stamped by the wall clock, is no such command).
    scenario_file = tmp_path / 'hover_fault_ekf_play.yaml'
    stamps, k_hat, decided = estimates_as_paired(bag, scenario_file, lag=1)
    assert np.array_equal(got.stamp_ns, stamps)
    assert_allclose(got.values['position'], k_hat, rtol=0, atol=1e-9)
    assert_allclose(got.values['velocity'], decided, rtol=0, atol=0)
    # On the wall clock the controller may answer before the estimate of its stamp has come,
    # so its commands are not the recorded ones to the bit; and the played odometry does not
    # answer them (open loop): only the thrust each rotor produced is observable, not k_hat
    # alone (k_hat may wander along k_hat_1 F_1 = const, and be released where it nears 1).
    # A healthy rotor commanded more than the recorded flight's may so be declared (on a
    # starved machine the law flies an older estimate: measured with another graph running).
    # So: the same first declaration, of rotor 1 alone, and k_hat_1 times this run's command
    # 0.7 times the command that flew, over the last 2 s.
    declared = got.values['velocity'][keep] > 0.5
    onset = int(np.argmax(want.values['velocity'][:, 0] > 0.5))
    first = int(np.argmax(declared.any(axis=1)))
    assert declared[first, 0] and abs(first - onset) <= 2, (first, onset)
    assert not declared[first, 1:].any()
    commands, flown = recorded['/quad/thrust_cmd'], expected['/quad/thrust_cmd']
    command_at = dict(zip(commands.stamp_ns.tolist(), commands.values['effort'][:, 0]))
    estimate_at = dict(zip(got.stamp_ns.tolist(), got.values['position'][:, 0]))
    last = [(stamp, thrust) for stamp, thrust in zip(flown.stamp_ns[-400:].tolist(),
                                                     flown.values['effort'][-400:, 0])
            if stamp in command_at]
    assert len(last) >= 390, len(last)         # a stalled player may cost a few fallbacks
    produced = np.array([estimate_at[stamp] * command_at[stamp] for stamp, _ in last])
    error = np.abs(produced - 0.7 * np.array([thrust for _, thrust in last]))
    assert np.mean(error < 1e-3) >= 0.97, np.max(error)


@pytest.mark.parametrize('estimator', ['mm', 'oracle'])
def test_the_active_law_allocates_around_a_stuck_rotor_in_the_graph_as_in_the_library(
        tmp_path, estimator):
    """hover_stuck, the relaxed hover: on mm the estimator's stuck thrust goes over
    /quad/fault_stuck_thrust on every step that declares rotor 4 stuck, on the oracle the
    injector's over /quad/fault_state; the controller allocates around it, the heading turns,
    the position holds, and graph and library agree to 1e-9; the controller replays from the
    bag alone."""
    base = load_yaml(config_dir() / 'scenarios' / 'hover_stuck.yaml')
    scenario_file = tmp_path / 'stuck.yaml'
    scenario_file.write_text(yaml.safe_dump({**base, 'name': 'stuck', 'duration': 3.0,
                                             'estimator': estimator}))
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'recoverable: without yaw (from 1.000 s: rotor 4 stuck at 2.1 N' in done.stdout
    data = read_bag(bag)
    result = simulate(load_scenario(str(scenario_file)), CONFIG)
    if estimator == 'mm':
        declared = np.any(result.fault_decision == 2, axis=1)
        assert declared.sum() > 300 and np.all(result.fault_decision[declared, 3] == 2)
        stuck = data['/quad/fault_stuck_thrust']
        assert_allclose(stuck.stamp_ns, data['/quad/fault_estimate'].stamp_ns[declared])
        assert_allclose(stuck.values['effort'], result.fault_stuck_thrust[declared], rtol=0,
                        atol=1e-9)
    else:
        declared = result.t > 1.0 + 0.0075         # told one control period late
        assert '/quad/fault_stuck_thrust' not in data.topics or not len(
            data['/quad/fault_stuck_thrust'])
    assert_allclose(data['/quad/thrust_cmd'].values['effort'], result.thrust_cmd, rtol=0,
                    atol=1e-9)
    assert_allclose(data['/quad/odom'].values['state'][:, :6], result.state[:, :6], rtol=0,
                    atol=1e-9)
    assert np.all(result.thrust_cmd[declared, 3] == 0.0)     # around rotor 4, not with it
    assert hold_time(result) == math.inf and abs(result.state[-1, 11]) > 5.0   # it turns
    replayed = subprocess.run(CLI + ['replay', str(bag), '--node', 'smc_controller',
                                     '--against', str(bag)],
                              capture_output=True, text=True, timeout=300)
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr
    assert '(max abs diff 0)' in replayed.stdout, replayed.stdout


def test_an_estimator_named_on_the_command_line_replaces_the_scenarios_in_the_bag(tmp_path):
    scenario_file = tmp_path / 'fdi_check.yaml'
    scenario_file.write_text(NOISY_GUSTY.replace('ESTIMATOR', 'ekf'))
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--estimator', 'mm', '--bag',
                                 str(bag)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'fault estimation (mm), from the bag' in done.stdout
    data = read_bag(bag)
    assert json.loads(data.custom_data['quad_ftc_ros.scenario'])['estimator']['name'] == 'mm'
    result = simulate(load_scenario(str(scenario_file), estimator='mm'), CONFIG)
    assert_allclose(data['/quad/fault_estimate'].values['position'], result.fault_estimate,
                    rtol=0, atol=1e-9)
