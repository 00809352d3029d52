"""Each node alone, as its own process on real DDS, fed and read by a test node."""

from __future__ import annotations

import json
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from quad_ftc_ros.core.controllers.host import ControllerHost
from quad_ftc_ros.core.delays import delay_vector, TABLE_I
from quad_ftc_ros.core.estimators.base import FaultEstimate
from quad_ftc_ros.core.estimators.host import reported_fault
from quad_ftc_ros.core.model import STATE_SIZE
from quad_ftc_ros.core.params import config_dir, load_yaml
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.qos import CONTRACT_QOS
from quad_ftc_ros.ros.run.params_files import node_parameters
from test.conftest import spin_until

PERIOD = 5_000_000
CONFIG = load_model_config()


class Probe:
    """A test node: one publisher, one subscription that collects what arrives."""

    def __init__(self, ros, name, pub_type, pub_topic, sub_type, sub_topic):
        self.node = ros.create_node(name)
        self.pub = self.node.create_publisher(pub_type, pub_topic, CONTRACT_QOS)
        self.received = []
        self.sub = self.node.create_subscription(sub_type, sub_topic, self.received.append,
                                                 CONTRACT_QOS)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def wait_matched(self, timeout=20.0):
        assert spin_until(self.executor, lambda: self.pub.get_subscription_count() > 0
                          and self.sub.get_publisher_count() > 0, timeout), 'node never matched'

    def exchange(self, msg, count, timeout=10.0):
        """Publish ``msg`` and wait until ``count`` messages have arrived in total."""
        self.pub.publish(msg)
        assert spin_until(self.executor, lambda: len(self.received) >= count, timeout)
        return self.received[-1]

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def probe(ros):
    made = []

    def make(*args):
        made.append(Probe(ros, f'probe_{len(made)}', *args))
        return made[-1]

    yield make
    for item in made:
        item.close()


def sample_state(k: int) -> np.ndarray:
    """A distinct, valid state per step (small angles so the Euler round trip is unique)."""
    base = np.array([1.0, 0.5, -2.0, 0.2, 3.0, -0.1, 0.05, 0.3, -0.04, 0.2, 0.3, 0.1])
    return base + 1e-3 * k * np.arange(1, STATE_SIZE + 1)


def test_delay_node_releases_each_component_exactly_tau_late(start_node, probe):
    node = start_node('quad_ftc_ros.ros.nodes.delay', {'delay': TABLE_I})
    test = probe(Odometry, '/quad/odom', Odometry, '/quad/odom_delayed')
    test.wait_matched()
    lags = np.round(delay_vector(TABLE_I) * 1e9 / PERIOD).astype(int)
    for k in range(90):
        out = test.exchange(conversions.odometry_from_state(sample_state(k), k * PERIOD), k + 1)
        assert conversions.ns_from_time(out.header.stamp) == k * PERIOD
        released = conversions.state_from_odometry(out)
        expected = np.array([sample_state(max(k - lag, 0))[i] for i, lag in enumerate(lags)])
        assert_allclose(released, expected, atol=1e-9, err_msg=f'step {k}')
    assert 'delays [s]: x=0.25' in node.output()


def test_fault_injector_scales_only_the_scheduled_rotor_from_its_step(start_node, probe):
    faults = [{'rotor': 3, 'k': 0.5, 'start': 0.1, 'end': 0.2}]
    start_node('quad_ftc_ros.ros.nodes.fault_injector', {'faults': json.dumps(faults)})
    test = probe(JointState, '/quad/thrust_cmd', JointState, '/quad/thrust_applied')
    test.wait_matched()
    command = [1.0, 2.0, 3.0, 4.0]
    for k in range(50):
        out = test.exchange(conversions.joint_state_from_thrusts(command, k * PERIOD), k + 1)
        expected = list(command)
        if 20 <= k < 40:
            expected[2] = 1.5
        assert list(out.effort) == expected, f'step {k}'
        assert list(out.name) == conversions.ROTOR_NAMES



def test_fault_injector_publishes_a_stuck_rotors_thrust_and_reports_it(start_node, probe):
    faults = [{'rotor': 2, 'kind': 'stuck', 'thrust': 1.2, 'start': 0.05, 'end': 0.1},
              {'rotor': 4, 'k': 0.25, 'start': 0.0}]
    start_node('quad_ftc_ros.ros.nodes.fault_injector', {'faults': json.dumps(faults)})
    test = probe(JointState, '/quad/thrust_cmd', JointState, '/quad/thrust_applied')
    reports = []
    heard = test.node.create_subscription(JointState, '/quad/fault_state', reports.append,
                                          CONTRACT_QOS)
    test.wait_matched()
    assert spin_until(test.executor, lambda: heard.get_publisher_count() > 0, 20.0)
    command = [1.0, 2.0, 0.5, 2.0]
    for k in range(30):
        out = test.exchange(conversions.joint_state_from_thrusts(command, k * PERIOD), k + 1)
        stuck = 10 <= k < 20
        assert list(out.effort) == [1.0, 1.2 if stuck else 2.0, 0.5, 0.5], f'step {k}'
    assert spin_until(test.executor, lambda: len(reports) == 30, 20.0)
    for k, report in enumerate(reports):
        stuck = 10 <= k < 20
        assert list(report.position) == [1.0, 0.0 if stuck else 1.0, 1.0, 0.25], f'step {k}'
        # a schedule with a stuck kind reports a thrust per rotor every step, nan where free
        assert [f if stuck and i == 1 else math.isnan(f) for i, f in enumerate(report.effort)
                ] == [True, 1.2 if stuck else True, True, True], f'step {k}'


def test_controller_alone_remapped_to_a_sensor_topic(start_node, probe):
    scenario = load_scenario('paper_fig4_ftsmc')
    params = node_parameters(scenario, CONFIG, 'unused', realtime=False)
    controller_params = params['smc_controller']['ros__parameters']
    controller_params.update(min_subscribers={'effort': 0, 'thrust_cmd': 0})
    start_node('quad_ftc_ros.ros.nodes.smc_controller', controller_params,
               ros_args=['-r', '/quad/odom_delayed:=/sensor/odom'])
    test = probe(Odometry, '/sensor/odom', JointState, '/quad/thrust_cmd')
    test.wait_matched()
    setpoint = test.node.create_publisher(PoseStamped, '/quad/reference', CONTRACT_QOS)
    assert spin_until(test.executor, lambda: setpoint.get_subscription_count() > 0, 20.0)
    reference = ControllerHost(scenario.controller, CONFIG.vehicle, control_rate=200.0)
    target = scenario.reference
    for k in range(30):
        if k == 15:      # a new setpoint on the topic replaces the parameters'
            target = Reference(x=-3.0, y=1.0, z=2.0, yaw=0.5)
            setpoint.publish(conversions.pose_from_reference(target, k * PERIOD))
            spin_until(test.executor, lambda: False, 0.3)
        state = sample_state(k)
        out = test.exchange(conversions.odometry_from_state(state, k * PERIOD), k + 1)
        measured = conversions.state_from_odometry(conversions.odometry_from_state(state, 0))
        expected = reference.step(k * PERIOD, measured, target).thrusts
        assert conversions.ns_from_time(out.header.stamp) == k * PERIOD
        assert_allclose(out.effort, expected, rtol=0, atol=1e-12, err_msg=f'step {k}')


def test_plant_alone_steps_only_on_the_command_of_its_stamp(start_node, probe, ros):
    steps = 12
    start_node('quad_ftc_ros.ros.nodes.plant', {'duration': steps * PERIOD / 1e9,
                                            'step_timeout': 30.0,
                                            'min_subscribers': {'state_in': 1, 'clock': 1}})
    test = probe(JointState, '/quad/thrust_applied', Odometry, '/quad/odom')
    clocks = []
    test.node.create_subscription(Clock, '/clock', clocks.append, CONTRACT_QOS)
    test.wait_matched()
    assert spin_until(test.executor, lambda: len(test.received) >= 1, 10.0)
    reference = Plant(CONFIG.vehicle, CONFIG.rotor, substeps=CONFIG.substeps,
                      initial_state=np.zeros(STATE_SIZE))
    thrusts = np.array([1.7, 1.6, 1.5, 1.62])
    stale = conversions.joint_state_from_thrusts(thrusts * 0.0, 999 * PERIOD)
    test.pub.publish(stale)                       # a stamp that is not t_k: ignored
    for k in range(steps):
        odom = test.received[k]
        assert conversions.ns_from_time(odom.header.stamp) == k * PERIOD
        assert_allclose(conversions.state_from_odometry(odom), reference.state, atol=1e-12)
        reference.step(thrusts, PERIOD / 1e9)
        if k + 1 < steps:
            test.exchange(conversions.joint_state_from_thrusts(thrusts, k * PERIOD), k + 2)
    assert spin_until(test.executor, lambda: len(clocks) >= steps, 10.0)
    assert [conversions.ns_from_time(c.clock) for c in clocks[:steps]] == [
        k * PERIOD for k in range(steps)]
    assert_array_equal(len(test.received), steps)


def test_plant_gives_the_first_step_the_startup_time_and_later_steps_the_step_timeout(
        start_node, probe):
    node = start_node('quad_ftc_ros.ros.nodes.plant', {
        'duration': 1.0, 'step_timeout': 0.5, 'startup_timeout': 5.0,
        'min_subscribers': {'state_in': 1, 'clock': 0}})
    test = probe(JointState, '/quad/thrust_applied', Odometry, '/quad/odom')
    test.wait_matched()
    assert spin_until(test.executor, lambda: len(test.received) >= 1, 10.0)
    # a first answer slower than step_timeout (a downstream reader still being discovered)
    assert not spin_until(test.executor, lambda: node.proc.poll() is not None, 1.5)
    thrusts = [1.6] * 4
    test.exchange(conversions.joint_state_from_thrusts(thrusts, 0), 2)
    assert spin_until(test.executor, lambda: node.proc.poll() is not None, 5.0)
    assert node.proc.returncode == 1
    assert 'watchdog: no /quad/thrust_applied stamped 0.005 s within 0.5 s' in node.output()


def test_real_time_plant_starts_its_clock_on_the_first_command(start_node, probe):
    node = start_node('quad_ftc_ros.ros.nodes.plant', {
        'duration': 0.1, 'realtime': True, 'min_subscribers': {'state_in': 1}})
    test = probe(JointState, '/quad/thrust_applied', Odometry, '/quad/odom')
    test.wait_matched()
    assert spin_until(test.executor, lambda: len(test.received) >= 1, 10.0)
    # the loop has not answered: the first state stays the only one
    assert not spin_until(test.executor, lambda: len(test.received) > 1, 1.0)
    test.pub.publish(conversions.joint_state_from_thrusts([1.6] * 4, 0))
    assert spin_until(test.executor, lambda: node.proc.poll() is not None, 10.0)
    assert node.proc.returncode == 0, node.output()
    spin_until(test.executor, lambda: len(test.received) >= 20, 2.0)
    assert len(test.received) == 20                  # 0.1 s of 5 ms steps, the first included


def test_fault_estimator_on_the_wall_clock_waits_for_its_command_by_events(start_node, probe):
    """The odometry of t_k is answered with the command of t_(k-1) once it has come; a later
    command (stamped at or before the newest odometry) ends the wait at once, a fallback
    stamped by the wall clock far from the odometry's stamps does not; a command that never
    comes is given up ``command_wait`` after its odometry came, and each is said."""
    import time

    scenario = load_scenario('hover_fault_ekf')
    params = node_parameters(scenario, CONFIG, 'unused', realtime=True)['fault_estimator']
    params = {**params['ros__parameters'], 'command_lag': 1, 'command_wait': 2.0,
              'min_subscribers': {'fault_estimate': 1, 'diagnostics': 0}}
    node = start_node('quad_ftc_ros.ros.nodes.fault_estimator', params)
    test = probe(Odometry, '/quad/odom_delayed', JointState, '/quad/fault_estimate')
    commands = test.node.create_publisher(JointState, '/quad/thrust_cmd', CONTRACT_QOS)
    test.wait_matched()
    assert spin_until(test.executor, lambda: commands.get_subscription_count() > 0, 20.0)
    hover = [CONFIG.vehicle.hover_thrust] * 4
    state = np.zeros(STATE_SIZE)

    def odometry(k):
        return conversions.odometry_from_state(state, k * PERIOD)

    def command(stamp_ns):
        commands.publish(conversions.joint_state_from_thrusts(hover, stamp_ns))

    def stamps():
        return [conversions.ns_from_time(m.header.stamp) // PERIOD for m in test.received]

    test.exchange(odometry(0), 1)                      # the first: on hover thrust
    command(0)
    test.exchange(odometry(1), 2)                      # its command had come
    command(10**6 * 10**9)                             # a fallback on the wall clock
    test.pub.publish(odometry(2))
    assert not spin_until(test.executor, lambda: len(test.received) > 2, 1.0), \
        'a fallback stamped past every odometry ended the wait for the command of t_1'
    command(PERIOD)
    assert spin_until(test.executor, lambda: len(test.received) == 3, 20.0)
    command(3 * PERIOD)                                # the command of t_2 never comes
    test.exchange(odometry(3), 4, timeout=20.0)        # the later one says so at once
    test.exchange(odometry(4), 5, timeout=20.0)        # t_3's had come
    published = time.monotonic()
    test.pub.publish(odometry(5))                      # t_4's never comes, nor a later one
    assert spin_until(test.executor, lambda: len(test.received) == 6, 30.0)
    assert time.monotonic() - published >= 2.0, 'given up before command_wait'
    assert stamps() == [0, 1, 2, 3, 4, 5]
    assert 'no command stamped 0.010 s came before a later one' in node.output()
    assert spin_until(test.executor, lambda: 'no command stamped 0.020 s within 2 s'
                      in node.output(), 10.0), node.output()


def test_controller_on_an_estimator_allocates_around_a_stuck_rotor_once_its_thrust_came(
        start_node, probe):
    """In lockstep the active law flown on an estimator answers an estimate that declares a
    rotor stuck only once that stamp's /quad/fault_stuck_thrust has come, and allocates
    around that thrust (the stuck rotor commanded nothing), as the library does."""
    scenario = parse_scenario({**load_yaml(config_dir() / 'scenarios' / 'hover_stuck.yaml'),
                               'estimator': 'mm'}, 'hover_stuck on mm')
    params = node_parameters(scenario, CONFIG, 'unused', realtime=False)
    controller_params = params['smc_controller']['ros__parameters']
    controller_params.update(min_subscribers={'effort': 0, 'thrust_cmd': 0, 'diagnostics': 0})
    start_node('quad_ftc_ros.ros.nodes.smc_controller', controller_params)
    test = probe(Odometry, '/quad/odom_delayed', JointState, '/quad/thrust_cmd')
    estimates = test.node.create_publisher(JointState, '/quad/fault_estimate', CONTRACT_QOS)
    stuck_pub = test.node.create_publisher(JointState, '/quad/fault_stuck_thrust', CONTRACT_QOS)
    test.wait_matched()
    assert spin_until(test.executor, lambda: estimates.get_subscription_count() > 0
                      and stuck_pub.get_subscription_count() > 0, 20.0)
    library = ControllerHost(scenario.controller, CONFIG.vehicle, control_rate=200.0)
    healthy = FaultEstimate(np.ones(4), np.zeros(4), np.zeros(4, dtype=int),
                            np.full(4, np.nan))
    stuck = FaultEstimate(np.array([1.0, 1.0, 1.0, 0.0]), np.zeros(4), np.array([0, 0, 0, 2]),
                          np.array([np.nan, np.nan, np.nan, 2.1]))
    for k in range(4):
        estimate = healthy if k < 2 else stuck
        state = sample_state(k)
        estimates.publish(conversions.fault_estimate_message(estimate, k * PERIOD))
        if k == 2:
            test.pub.publish(conversions.odometry_from_state(state, k * PERIOD))
            assert not spin_until(test.executor, lambda: len(test.received) > k, 1.0), \
                'a stuck rotor was declared and its thrust had not come: no answer yet'
            stuck_pub.publish(conversions.stuck_thrust_message(estimate.stuck_thrust,
                                                               k * PERIOD))
            assert spin_until(test.executor, lambda: len(test.received) > k, 10.0)
            out = test.received[k]
        else:
            if k == 3:
                stuck_pub.publish(conversions.stuck_thrust_message(estimate.stuck_thrust,
                                                                   k * PERIOD))
            out = test.exchange(conversions.odometry_from_state(state, k * PERIOD), k + 1)
        measured = conversions.state_from_odometry(conversions.odometry_from_state(state, 0))
        expected = library.step(k * PERIOD, measured, scenario.reference,
                                *reported_fault(estimate)).thrusts
        assert_allclose(out.effort, expected, rtol=0, atol=1e-12, err_msg=f'step {k}')
    assert out.effort[3] == 0.0 and out.effort[1] > 0.0     # around rotor 4, not with it
