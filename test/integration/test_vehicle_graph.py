"""A vehicle the project does not ship, flown through the graph: every node takes it from the
scenario's parameters, the bag equals the library to 1e-9, the markers draw its rotors."""

from __future__ import annotations

import subprocess
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from numpy.testing import assert_allclose
import pytest
import yaml

from quad_ftc_ros.bags.messages import efforts_from_wrench_rows
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario
from test.conftest import H_FRAME

# The tests' H frame (conftest) with a rotor lag, flown by the active law on the
# effectiveness EKF, so that the plant, the controller, its mixer and the fault estimator all
# read it.
VEHICLE = {**H_FRAME, 'name': 'graph_h', 'motor_time_constant': 0.01}


def run_graph(folder, scenario: dict):
    path = folder / f'{scenario["name"]}.yaml'
    path.write_text(yaml.safe_dump(scenario))
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', str(path),
                           '--bag', str(folder / 'bag')], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return folder / 'bag', load_scenario(str(path))


@pytest.fixture(scope='module')
def h_frame_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp('vehicle_graph')
    (folder / 'graph_h.yaml').write_text(yaml.safe_dump(VEHICLE))
    return run_graph(folder, {
        'name': 'h_step', 'duration': 3.0, 'vehicle': str(folder / 'graph_h.yaml'),
        'reference': {'x': 1.0, 'y': -1.0, 'z': 0.5}, 'controller': 'aftsmc',
        'estimator': 'ekf', 'faults': [{'rotor': 3, 'k': 0.7, 'start': 1.0}]})


@pytest.fixture(scope='module')
def x450_run(tmp_path_factory):
    """x450_hover (PWM curve, 13.6 ms rotor lag), its first 3 s."""
    record = load_scenario('x450_hover').record()
    record.pop('source')
    return run_graph(tmp_path_factory.mktemp('x450_graph'), {**record, 'duration': 3.0})


def assert_graph_is_library(bag_path, scenario):
    bag = read_bag(bag_path)
    result = simulate(scenario)
    topics = [('/quad/odom', 'state', result.state),
              ('/quad/thrust_cmd', 'effort', result.thrust_cmd),
              ('/quad/thrust_applied', 'effort', result.thrust_applied)]
    if scenario.estimator is not None:
        topics.append(('/quad/fault_estimate', 'position', result.fault_estimate))
    for topic, field, expected in topics:
        assert_allclose(bag[topic].values[field], expected, rtol=0, atol=1e-9, err_msg=topic)
    efforts = efforts_from_wrench_rows(bag['/quad/control_effort'].values['wrench'],
                                       result.config.vehicle.arm_length)
    assert_allclose(efforts, result.effort, rtol=0, atol=1e-9)
    return result


def test_graph_equals_library_on_a_vehicle_from_a_file(h_frame_run):
    result = assert_graph_is_library(*h_frame_run)
    assert result.config.vehicle.name == 'graph_h'
    assert result.fault_decision[-1].tolist() == [0.0, 0.0, 1.0, 0.0]


def test_graph_equals_library_on_the_x450(x450_run):
    result = assert_graph_is_library(*x450_run)
    assert result.config.vehicle.name == 'rflymad_x450'


def test_the_markers_in_the_bag_draw_the_files_rotors(h_frame_run):
    bag_path, _ = h_frame_run
    positions = [tuple(rotor['position']) for rotor in VEHICLE['rotors']]
    seen = 0
    with open(next(bag_path.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, _, _, decoded in reader.iter_decoded_messages(topics=['/quad/markers']):
            _, _, rotors, _ = decoded.markers
            assert [(p.x, p.y, p.z) for p in rotors.points] == positions
            seen += 1
    assert seen == 60         # every 10th of 600 steps
