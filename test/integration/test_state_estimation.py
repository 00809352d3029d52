"""The rig's sensor path in the real graph: the plant publishes the sensor suite, the
state_estimator node turns it into /quad/odom_est, the delay node and the controller fly on
it, and every number is the library's; a sensor fault is said on /diagnostics."""

from __future__ import annotations

import math
import re
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Imu, JointState
import yaml

from quad_ftc_ros.bags.reader import decoded_messages, read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.params import load_yaml
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.qos import CONTRACT_QOS
from test.conftest import spin_until, strip_topics

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
CONFIG = load_model_config()


def test_the_graph_on_the_sensor_suite_equals_the_library_and_says_its_sensor_faults(tmp_path):
    data = load_yaml(load_scenario('hover_fault_suite').source)
    data.update(name='suite_faults', duration=3.0)
    data['sensors']['faults'] = [
        {'sensor': 'imu', 'kind': 'bias_step', 'channel': 'gyro_z', 'value': 0.05,
         'start': 1.5},
        {'sensor': 'mocap', 'kind': 'freeze', 'start': 2.0, 'end': 2.3}]
    scenario_file = tmp_path / 'suite_faults.yaml'
    scenario_file.write_text(yaml.safe_dump(data))
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    recorded = read_bag(bag)
    result = simulate(load_scenario(str(scenario_file)), CONFIG)
    assert len(recorded['/quad/odom_est']) == 600
    assert_allclose(recorded['/quad/odom_est'].values['state'], result.state_estimate,
                    rtol=0, atol=1e-9)
    assert_allclose(recorded['/quad/odom_est'].values['std'], result.state_std, rtol=0,
                    atol=1e-9)
    assert_allclose(recorded['/quad/odom'].values['state'], result.state, rtol=0, atol=1e-9)
    assert_allclose(recorded['/quad/thrust_cmd'].values['effort'], result.thrust_cmd, rtol=0,
                    atol=1e-9)
    imu, mocap = recorded['/imu'], recorded['/mocap/pose']
    assert len(imu) == len(result.imu) == 5 * 599 and len(mocap) == len(result.mocap)
    assert_allclose(imu.stamp_ns / 1e9, result.imu[:, 0], rtol=0, atol=1e-12)
    assert_allclose(imu.values['imu'], result.imu[:, 1:], rtol=0, atol=1e-9)
    assert_allclose(mocap.values['pose'], result.mocap[:, 1:], rtol=0, atol=1e-9)
    sent = recorded['/quad/sensors_sent'].values['position']
    assert sent[:, 0].sum() == len(imu) and sent[:, 1].sum() == len(mocap)
    # the frozen mocap is said on /diagnostics, WARN while it lasts, OK after
    messages = decoded_messages(bag, '/diagnostics')
    said = [(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, status.level,
             status.message) for msg in messages for status in msg.status
            if status.name == 'state_estimator: sensors']
    frozen = [t for t, level, message in said if level == 1 and 'mocap_frozen' in message]
    assert frozen and 2.0 <= frozen[0] <= 2.05
    assert said[-1][1] == 0 and said[-1][0] > 2.3       # fused again: OK
    assert recorded.failures == []
    assert 'state estimation (ekf), from the bag' in done.stdout
    assert re.search(r'warning mocap_frozen +from 2\.015 s, 0\.300 s in all', done.stdout), \
        done.stdout
    # the estimator needs nothing but the sensors: replayed from a bag without the truth
    blind = tmp_path / 'without_the_truth'
    strip_topics(bag, blind, ['/quad/odom', '/quad/odom_delayed'])
    replayed = subprocess.run(CLI + ['replay', str(blind), '--node', 'state_estimator',
                                     '--against', str(bag)], capture_output=True, text=True,
                              timeout=300)
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr
    assert replayed.stdout.startswith('PASS state_estimator: /quad/odom_est match') and \
        '(max abs diff 0)' in replayed.stdout, replayed.stdout


def test_a_state_estimator_beside_the_v2_noise_model_is_refused_in_one_line(tmp_path):
    data = load_yaml(load_scenario('hover_fault_suite').source)
    data['sensors']['noise'] = {'x': 0.01}
    scenario_file = tmp_path / 'both.yaml'
    scenario_file.write_text(yaml.safe_dump(data))
    done = subprocess.run(CLI + ['run', str(scenario_file), '--bag', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'sensors.noise' in lines[0] and 'state_estimator' in lines[0]
    assert not (tmp_path / 'bag').exists()


def test_sim_out_keeps_the_suite_samples_and_the_estimate(tmp_path):
    out = tmp_path / 'run.npz'
    done = subprocess.run(CLI + ['sim', 'hover_fault_suite', '--out', str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    arrays = np.load(out)
    assert arrays['state_estimate'].shape == (1000, 12)
    assert arrays['imu'].shape == (5 * 999, 7) and arrays['mocap'].shape[1] == 8


def test_the_node_waits_for_announced_samples_and_refuses_unusable_ones_by_name(start_node,
                                                                               ros):
    """The state_estimator alone: a step is answered once its announced samples have all come
    (whatever the order across topics), a NaN IMU sample and a non-unit quaternion are
    counted, refused and said (imu_invalid, mocap_invalid), and the estimate stays finite."""
    start_node('quad_ftc_ros.ros.nodes.state_estimator',
               {'min_subscribers': {'state_estimate': 0, 'diagnostics': 0}})
    node = ros.create_node('sensor_probe')
    imu = node.create_publisher(Imu, '/imu', CONTRACT_QOS)
    pose = node.create_publisher(PoseStamped, '/mocap/pose', CONTRACT_QOS)
    sent = node.create_publisher(JointState, '/quad/sensors_sent', CONTRACT_QOS)
    estimates, said = [], []
    node.create_subscription(Odometry, '/quad/odom_est', estimates.append, CONTRACT_QOS)
    node.create_subscription(DiagnosticArray, '/diagnostics', said.append, CONTRACT_QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    g = CONFIG.vehicle.gravity
    try:
        assert spin_until(executor, lambda: min(p.get_subscription_count()
                                                for p in (imu, pose, sent)) > 0, 20.0)
        sent.publish(conversions.sensors_sent_message(0, 0, 1))       # announced first
        assert not spin_until(executor, lambda: estimates, 0.5)       # its pose not yet come
        pose.publish(conversions.pose_message(MocapSample(0, (0.0, 0.0, 0.0),
                                                          (0.0, 0.0, 0.0, 1.0))))
        assert spin_until(executor, lambda: len(estimates) == 1, 10.0)
        for j in range(1, 6):                       # step 1: 5 IMU samples, one of them NaN
            accel = (0.0, 0.0, math.nan if j == 3 else g)
            imu.publish(conversions.imu_message(ImuSample(j * 1_000_000, (0.0,) * 3, accel)))
        bad = conversions.pose_message(MocapSample(5_000_000, (0.0,) * 3, (0.0, 0.0, 0.0, 2.0)))
        pose.publish(bad)
        sent.publish(conversions.sensors_sent_message(5_000_000, 5, 1))
        assert spin_until(executor, lambda: len(estimates) == 2, 10.0)
        assert conversions.ns_from_time(estimates[1].header.stamp) == 5_000_000
        state = conversions.state_from_odometry(estimates[1])
        assert np.all(np.isfinite(state)) and abs(state[4]) < 1e-6
        assert spin_until(executor, lambda: any(
            'imu_invalid' in s.message and 'mocap_invalid' in s.message
            and s.level == DiagnosticStatus.WARN
            for msg in said for s in msg.status), 10.0)
    finally:
        executor.shutdown()
        node.destroy_node()


@pytest.mark.parametrize('fault', [{'sensor': 'mocap', 'kind': 'outage', 'start': 0.5},
                                   {'sensor': 'imu', 'kind': 'outage', 'start': 1.5},
                                   {'sensor': 'imu', 'kind': 'freeze', 'start': 1.5}],
                         ids=['mocap lost', 'imu lost', 'imu frozen'])
def test_a_stale_estimate_makes_the_graph_fly_the_fallback_where_the_library_does(tmp_path,
                                                                                   fault):
    data = load_yaml(load_scenario('hover_fault_suite').source)
    data.update(name='suite_stale', duration=5.0 if fault['sensor'] == 'mocap' else 2.5,
                faults=[])
    data['sensors']['faults'] = [fault]
    scenario_file = tmp_path / 'suite_stale.yaml'
    scenario_file.write_text(yaml.safe_dump(data))
    result = simulate(load_scenario(str(scenario_file)), CONFIG)
    assert result.stale.any() and not result.stale[result.t < 1.0].any()
    first = int(np.argmax(result.stale))
    assert_allclose(result.thrust_cmd[first:], 0.9 * CONFIG.vehicle.hover_thrust, rtol=0,
                    atol=1e-12)
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', str(scenario_file), '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    recorded = read_bag(bag)
    assert_allclose(recorded['/quad/thrust_cmd'].values['effort'], result.thrust_cmd, rtol=0,
                    atol=1e-9)
    assert re.search(rf'stale \(fallback flown\) +{result.stale.sum() * 0.005:.3f} s',
                     done.stdout), done.stdout
    log = (bag / 'run' / 'smc_controller.log').read_text()
    assert f'at {result.t[first]:.3f} s: /quad/odom_delayed position 1-sigma' in log, log[-2000:]


def test_the_suite_on_the_real_time_plant_is_estimated_as_in_lockstep(tmp_path):
    bag = tmp_path / 'bag'
    done = subprocess.run(CLI + ['run', 'hover_fault_suite', '--realtime', '--bag', str(bag)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    line = re.search(r'position error RMS / peak \[mm\] +([\d. ]+) / ([\d. ]+)', done.stdout)
    assert line, done.stdout
    rms, peak = (np.array(group.split(), dtype=float) for group in line.groups())
    assert np.all(rms < 1.0) and np.all(peak < 3.0), done.stdout     # lockstep: 0.34, 0.96
    assert len(read_bag(bag)['/quad/odom_est']) == 1000
