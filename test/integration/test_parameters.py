"""A running graph seen as the ros2 CLI sees it: `ros2 param list/describe/get/set` are these
rclpy service clients (the ros2 command line itself is not on PyPI)."""

from __future__ import annotations

import math
import signal
import subprocess
import sys

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from quad_ftc_ros.ros.run.domains import DomainLease
from quad_ftc_ros.ros.run.params_files import nodes_of_run
from test.conftest import parameter_client, spin_until, stop_process

SCENARIO = 'name: long\nduration: 120.0\nreference: {x: 1.0}\ndelays: table1\n'
RCLPY_OWN = {'use_sim_time', 'start_type_description_service'}   # declared by rclpy itself


@pytest.fixture
def running_graph(tmp_path):
    """`quad-ftc run` on a domain of its own (no node of this test process is there, so the
    run's check for strangers on a chosen --domain finds none); returns it and the domain."""
    scenario = tmp_path / 'long.yaml'
    scenario.write_text(SCENARIO)
    lease = DomainLease()
    proc = subprocess.Popen([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', str(scenario),
                             '--bag', str(tmp_path / 'bag'), '--domain', str(lease.domain)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    yield proc, lease.domain
    stop_process(proc)
    lease.release()


@pytest.fixture
def clients(running_graph):
    """Parameter clients on the run's domain: a context of their own, as `ros2 param` is."""
    import rclpy

    _, domain = running_graph
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('param_cli', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    # the nodes of this run: the fault estimator only runs where a scenario names one
    made = {name: parameter_client(node, executor, name) for name in nodes_of_run()}

    def call(future):
        assert spin_until(executor, future.done, 20.0), 'no answer'
        return future.result()

    yield made, call
    executor.shutdown()
    node.destroy_node()
    context.try_shutdown()


def test_every_parameter_is_described_and_the_cli_rules_hold(clients):
    made, call = clients
    for name, client in made.items():
        names = [n for n in call(client.list_parameters([], 10)).result.names
                 if n not in RCLPY_OWN]
        assert names, name
        for descriptor in call(client.describe_parameters(names)).descriptors:
            assert descriptor.description, f'{name}: {descriptor.name} has no description'
    plant, delay = made['plant'], made['delay']
    mass, = call(plant.describe_parameters(['vehicle.mass'])).descriptors
    assert mass.read_only and mass.description == 'mass m [kg]'
    assert (mass.floating_point_range[0].from_value, mass.floating_point_range[0].to_value) == (
        0.0, math.inf)
    tau, = call(delay.describe_parameters(['delay.x'])).descriptors
    assert not tau.read_only and tau.floating_point_range[0].from_value == 0.0
    assert '[s]' in tau.description
    gain, = call(made['smc_controller'].describe_parameters(['ftsmc.z.boundary'])).descriptors
    assert gain.floating_point_range and not gain.read_only
    assert call(made['recorder'].describe_parameters(['bag_path'])).descriptors[0].read_only

    # get
    assert call(plant.get_parameters(['vehicle.mass'])).values[0].double_value == 0.65
    # set: read-only and out-of-range are refused by rclpy itself, the rest by the node
    read_only = call(plant.set_parameters([Parameter('vehicle.mass', value=1.0)])).results[0]
    assert not read_only.successful and 'read-only' in read_only.reason
    outside = call(delay.set_parameters([Parameter('delay.x', value=-0.1)])).results[0]
    assert not outside.successful and 'out of range' in outside.reason
    inside = call(delay.set_parameters([Parameter('delay.x', value=0.3)])).results[0]
    assert inside.successful, inside.reason
    assert call(delay.get_parameters(['delay.x'])).values[0].double_value == 0.3
    checked = call(made['smc_controller'].set_parameters(
        [Parameter('ftsmc.z.boundary', value=0.0)])).results[0]      # in range, must be > 0
    assert not checked.successful and 'ftsmc.z.boundary: must be > 0' in checked.reason
    recorder = call(made['recorder'].set_parameters(
        [Parameter('compression', value='zstd')])).results[0]
    assert not recorder.successful and 'read-only' in recorder.reason


def test_the_run_survives_the_calls_and_stops_on_sigint(clients, running_graph):
    made, call = clients
    assert call(made['delay'].set_parameters([Parameter('delay.y', value=0.4)])).results[0] \
        .successful
    proc, _ = running_graph
    proc.send_signal(signal.SIGINT)
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, output
