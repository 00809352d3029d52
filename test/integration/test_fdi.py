"""Fault detection and isolation in the real graph: the fault_estimator node gives the library's
numbers, the active law flies on them, and the node needs nothing a vehicle lacks (its replay
from a bag without the truth topics gives the same output)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from numpy.testing import assert_allclose

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.params import load_model_config
from quad_ftc_ros.core.scenario import load_scenario
from test.conftest import strip_topics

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
    estimator: {name: ekf, params: {threshold: 0.15}}
    seed: 7
    sensors:
      noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
              pitch: 0.002, yaw: 0.002, roll_rate: 0.01, pitch_rate: 0.01, yaw_rate: 0.01}
    disturbance:
      gust: {std: [0.2, 0.2, 0.05], tau: 1.0}
    ''')
TRUTH = ['/quad/fault_state', '/quad/thrust_applied', '/quad/odom']


def test_the_estimator_in_the_graph_equals_the_library_and_replays_without_the_truth(tmp_path):
    scenario_file = tmp_path / 'fdi_check.yaml'
    scenario_file.write_text(NOISY_GUSTY)
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'fault estimation (ekf), from the bag' in done.stdout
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
    scenario_file.write_text(NOISY_GUSTY.replace('name: ekf', 'name: kalman'))
    for command in ('run', 'sim'):
        done = subprocess.run(CLI + [command, str(scenario_file), '--bag', str(tmp_path / 'b')]
                              if command == 'run' else CLI + [command, str(scenario_file)],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stdout + done.stderr
        assert done.stderr.startswith(f'quad-ftc {command}: error: {scenario_file}: '
                                      "estimator.name: 'kalman': unknown estimator"), done.stderr
        assert 'ROS_DOMAIN_ID' not in done.stdout
