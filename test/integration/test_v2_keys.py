"""The v2 keys through the graph: sensor noise, dropout, gusts, fault kinds and a heavier plant
give the library's numbers to 1e-9, in separate processes and composed, passive and active."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario

SCENARIO = '''\
name: world
duration: 3.0
seed: 77
reference: {x: 2.0, y: -1.0, z: 0.5, yaw: 0.2}
faults:
  - {rotor: 1, kind: intermittent, k: 0.5, start: 0.2, end: 2.0, period: 0.3, duty: 0.5}
  - {rotor: 2, kind: stuck, thrust: 1.65, start: 1.0, end: 1.3}
  - {rotor: 4, kind: ramp, k: 0.7, start: 0.5, ramp: 1.0}
delays: table1
sensors:
  noise: {x: 0.02, y: 0.02, z: 0.01, vx: 0.05, roll: 0.003, yaw_rate: 0.01}
  bias: {z: 0.03, pitch: 0.001}
  dropout: 0.05
disturbance:
  force: [0.2, 0.1, -0.05]
  gust: {std: [0.3, 0.2, 0.1], tau: 0.4}
plant: {mass: 0.69, inertia_x: 0.008}
'''


@pytest.fixture(scope='module')
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp('world') / 'world.yaml'
    path.write_text(SCENARIO)
    return path


@pytest.mark.parametrize('mode, law', [('separate', 'ftsmc'), ('composed', 'aftsmc')])
def test_graph_and_library_agree_to_1e9_in_the_v2_world(scenario_file, tmp_path, mode, law):
    bag = tmp_path / 'bag'
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', str(scenario_file),
                           '--bag', str(bag), '--controller', law,
                           *(['--composed'] if mode == 'composed' else [])],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'on each of the 8 per-step topics' in done.stdout
    data = read_bag(bag)
    result = simulate(load_scenario(str(scenario_file), controller=law))
    assert result.scenario.controller.name == law
    pairs = {('/quad/odom', 'state'): result.state,
             ('/quad/odom_delayed', 'state'): result.state_delayed,
             ('/quad/thrust_cmd', 'effort'): result.thrust_cmd,
             ('/quad/thrust_applied', 'effort'): result.thrust_applied,
             ('/quad/fault_state', 'position'): result.fault_k,
             ('/quad/fault_state', 'effort'): result.fault_stuck}
    for (topic, key), expected in pairs.items():
        assert_allclose(data[topic].values[key], expected, rtol=0, atol=1e-9,
                        err_msg=f'{topic} {key}')
    wrench = data['/quad/disturbance'].values['wrench']
    assert_array_equal(data['/quad/disturbance'].stamp_ns, result.stamps_ns)
    assert_allclose(wrench[:, :3], result.disturbance, rtol=0, atol=1e-12)
    assert_array_equal(wrench[:, 3:], 0.0)
    # the world was really on: noise and dropped samples in the feedback, a stuck rotor
    seen, true = result.state_delayed, result.state
    assert np.std(seen[:, 0] - np.roll(true[:, 0], 0)) > 0.005
    stuck = data['/quad/fault_state'].values['effort'][:, 1]
    assert_array_equal(np.nonzero(stuck == 1.65)[0], np.arange(200, 260))
    assert_array_equal(data['/quad/thrust_applied'].values['effort'][200:260, 1], 1.65)
