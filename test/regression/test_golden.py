"""Golden bags as the oracle: the graph reproduces them, each node reproduces its part, and a
changed parameter is caught and located."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest

from quad_ftc_ros.bags.diff import first_divergence
from quad_ftc_ros.bags.reader import describe, read_bag
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.run.golden import (
    compare_with_golden,
    golden_dir,
    GOLDEN_SCENARIOS,
    scenario_topics,
)
from quad_ftc_ros.ros.run.params_files import nodes_of_run, optional_roles
from quad_ftc_ros.ros.run.replay import node_io, replay_node
from test.conftest import joint_state_names, REPO

GOLDEN = golden_dir()


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', *args], capture_output=True,
                          text=True, timeout=600, env=env)


@pytest.fixture(scope='module')
def heavier_config(tmp_path_factory) -> dict:
    """Environment whose configuration is a copy with the mass 1 % higher."""
    folder = tmp_path_factory.mktemp('config') / 'msg_configs'
    shutil.copytree(REPO / 'msg_configs', folder)
    vehicle = folder / 'vehicles' / 'os4.yaml'
    vehicle.write_text(vehicle.read_text().replace('mass: 0.65 ', 'mass: 0.6565 '))
    assert '0.6565' in vehicle.read_text()
    return {**os.environ, 'QUAD_FTC_CONFIG_DIR': str(folder)}


def test_every_paper_scenario_has_a_golden_bag():
    assert GOLDEN == REPO / 'bags' / 'golden'
    for scenario in GOLDEN_SCENARIOS:
        assert (GOLDEN / scenario / 'metadata.yaml').is_file(), scenario
        info = describe(GOLDEN / scenario)
        assert 'Complete:     yes' in info
        assert f'Controller:   {load_scenario(scenario).controller.name}\n' in info + '\n'


@pytest.mark.parametrize('scenario', GOLDEN_SCENARIOS)
def test_goldens_are_read_by_the_mcap_reader(scenario):
    counts: dict[str, int] = {}
    with open(GOLDEN / scenario / f'{scenario}.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    topics = scenario_topics(scenario)
    steps = load_scenario(scenario).steps
    assert {t: counts.get(t) for t in topics} == {t: steps for t in topics}


@pytest.mark.parametrize('scenario', GOLDEN_SCENARIOS)
def test_whole_graph_reproduces_its_golden_bag(scenario):
    reports = compare_with_golden(scenario, GOLDEN / scenario)
    assert first_divergence(reports) is None, first_divergence(reports)
    assert [r.topic for r in reports] == scenario_topics(scenario)


def replayable(golden: str) -> list[str]:
    """The nodes of the golden's run that have per-step outputs."""
    scenario = load_scenario(golden)
    ran = nodes_of_run(estimated=scenario.estimator is not None,
                       state_estimated=scenario.state_estimator is not None)
    return [node for node in graph.REPLAYABLE if node in ran]


@pytest.mark.parametrize('node, golden', [
    *((node, 'paper_fig4_dsf') for node in replayable('paper_fig4_dsf')),
    # the controller node hosting each other built-in law (aftsmc reads the fault state too)
    (graph.CONTROLLER, 'paper_fig4_lqr'), (graph.CONTROLLER, 'paper_fig4_aftsmc'),
    # the v2 keys: the sensor model in the delay node, the fault kinds, the wind in the plant
    *((node, 'fig4_real_world') for node in replayable('fig4_real_world')),
    # the fault estimator, and the active law flown on its estimate
    ('fault_estimator', 'hover_fault_ekf'), (graph.CONTROLLER, 'hover_fault_ekf'),
    ('fault_estimator', 'hover_fault_mm'), (graph.CONTROLLER, 'hover_fault_mm'),
    # the sensor suite, the state estimator on it, and the loop on its estimate
    *((node, 'hover_fault_suite') for node in replayable('hover_fault_suite'))])
def test_each_node_replays_its_golden_inputs_into_its_golden_outputs(node, golden):
    reports, failures = replay_node(GOLDEN / golden, node, load_model_config())
    assert failures == []
    assert first_divergence(reports) is None, first_divergence(reports)
    scenario = load_scenario(golden)
    assert [r.topic for r in reports] == node_io(
        node, optional=optional_roles(scenario), estimated=scenario.estimator is not None,
        state_estimated=scenario.state_estimator is not None)[1]


def test_regression_catches_a_one_percent_mass_change_and_names_the_topic(heavier_config):
    done = cli('regress', 'paper_fig4_ftsmc', env=heavier_config)
    assert done.returncode == 1, done.stdout + done.stderr
    line = done.stdout.strip().splitlines()[-1]
    # The controller's thrust is the first thing the mass changes: U1 = m (g + ...) at t = 0.
    assert line.startswith('FAIL paper_fig4_ftsmc: first divergence: /quad/control_effort '
                           'force.z at stamp 0.000 s'), line


@pytest.mark.parametrize('node, verdict', [
    ('smc_controller', 'FAIL smc_controller: first divergence from {bag}: /quad/control_effort '
                       'force.z at stamp 0.000 s'),
    ('plant', 'FAIL plant: first divergence from {bag}: /quad/odom state.'),
    ('delay', 'PASS delay: /quad/odom_delayed match {bag}'),
])
def test_replay_locates_the_mass_change_in_the_nodes_that_use_it(heavier_config, node, verdict):
    bag = GOLDEN / 'paper_fig4_ftsmc'
    done = cli('replay', str(bag), '--node', node, env=heavier_config)
    assert done.stdout.startswith(verdict.format(bag=bag)), done.stdout + done.stderr
    assert done.returncode == (0 if verdict.startswith('PASS') else 1)


def test_bless_records_and_reports_what_changed(tmp_path, heavier_config):
    scenario = tmp_path / 'blessed.yaml'
    scenario.write_text('name: blessed\nduration: 1.0\nreference: {x: 1.0}\n'
                        'faults: [{rotor: 2, k: 0.8, start: 0.5}]\ndelays: table1\n')
    golden = tmp_path / 'golden'
    first = cli('bless', str(scenario), '--golden', str(golden))
    assert first.returncode == 0 and 'new golden bag' in first.stdout, first.stderr
    again = cli('bless', str(scenario), '--golden', str(golden))
    assert '/quad/odom             max abs diff 0' in again.stdout, again.stdout
    changed = cli('bless', str(scenario), '--golden', str(golden), env=heavier_config)
    diffs = {line.split()[0]: float(line.split()[-1]) for line in changed.stdout.splitlines()
             if 'max abs diff' in line}
    assert diffs['/quad/odom'] > 1e-4 and diffs['/clock'] == 0.0
    assert len(read_bag(golden / 'blessed')['/quad/odom']) == 200


@pytest.mark.parametrize('golden', GOLDEN_SCENARIOS)
def test_every_joint_state_of_a_golden_bag_is_named(golden):
    """A plot by joint (Foxglove, PlotJuggler) needs the names on every message."""
    names = joint_state_names(GOLDEN / golden)
    assert {'/quad/thrust_cmd', '/quad/thrust_applied', '/quad/fault_state'} <= set(names)
    for topic, found in names.items():
        expected = ('imu', 'mocap') if topic == '/quad/sensors_sent' else (
            'rotor_1', 'rotor_2', 'rotor_3', 'rotor_4')
        assert found == {expected}, (topic, found)
