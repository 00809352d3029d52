"""A flight log through the graph: the fault-estimator node, a real process on real DDS, given
the inputs ``quad-ftc fdi --bag`` wrote for a RflyMAD HIL log, gives the estimates and decisions
fdi made in process: replayed in lockstep, and played on the wall clock by ``quad-ftc play``."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from quad_ftc_ros import cli
from quad_ftc_ros.bags.diff import first_divergence
from quad_ftc_ros.bags.flight_log import import_log
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros.run.domains import DomainLease, ros_environment
from quad_ftc_ros.ros.run.params_files import node_parameters, write_params_file
from quad_ftc_ros.ros.run.processes import ProcessGroup
from quad_ftc_ros.ros.run.replay import replay_node, scenario_from_bag
from test.conftest import processes_on_domain, REPO

LOG = REPO / 'data' / 'rflymad' / 'hil_hover_motor1_k0.0.ulg'
CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
NODE = 'fault_estimator'

# What a consumer of the node's estimates hears: every /quad/fault_estimate, until it has as
# many as the odometries played (each is answered once), saved for the test.
LISTENER = '''
import sys, time
import numpy as np
import rclpy
from sensor_msgs.msg import JointState
from quad_ftc_ros.ros.conversions import fault_estimate_from_message
from quad_ftc_ros.ros.qos import CONTRACT_QOS
wanted, out = int(sys.argv[1]), sys.argv[2]
rclpy.init()
node = rclpy.create_node('estimate_listener')
heard = []
node.create_subscription(JointState, '/quad/fault_estimate',
                         lambda msg: heard.append(fault_estimate_from_message(msg)), CONTRACT_QOS)
deadline = time.monotonic() + 300.0
while len(heard) < wanted and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.5)
np.savez(out, stamp=np.array([h[0] for h in heard], dtype=np.int64),
         k_hat=np.array([h[1] for h in heard]).reshape(-1, 4),
         decision=np.array([h[2] for h in heard]).reshape(-1, 4))
print(f'heard {len(heard)}', flush=True)
'''


@pytest.fixture(scope='module')
def fdi_bag(tmp_path_factory) -> Path:
    """The bag ``quad-ftc fdi --estimator mm --bag`` writes for the log: its grid's inputs and
    the in-process estimates."""
    tmp = tmp_path_factory.mktemp('flight_log')
    import_log(LOG, load_model_config('rflymad_x450').vehicle, tmp / 'log')
    assert cli.main(['fdi', str(tmp / 'log'), '--estimator', 'mm', '--bag',
                     str(tmp / 'fdi')]) == 0
    decisions = read_bag(tmp / 'fdi')['/quad/fault_estimate'].values['velocity']
    assert decisions[:, 0].max() == 1 and len(decisions) > 5000     # motor 1 found: a real run
    return tmp / 'fdi'


def test_the_fault_estimator_node_on_a_logs_grid_makes_fdis_decisions(fdi_bag):
    replay = replay_node(fdi_bag, NODE, None)
    assert replay.failures == []
    assert first_divergence(replay.reports) is None, first_divergence(replay.reports)
    # every message matched (a count or stamp mismatch is an infinite difference), the
    # decisions exactly (integers: any change is >= 1), k_hat to the odometry's float round trip
    report = next(r for r in replay.reports if r.topic == '/quad/fault_estimate')
    assert np.isfinite(report.max_abs_diff) and report.max_abs_diff < 1e-5, report


def test_the_log_played_on_the_wall_clock_into_the_node_gets_fdis_decisions(fdi_bag, tmp_path):
    # The node alone, on the wall clock as on a vehicle (no lockstep wait for a command; the
    # command stamped one period before an odometry is the one it pairs with), the grid's
    # odometry and commands played at the log's own pace.
    written = read_bag(fdi_bag)
    expected = written['/quad/fault_estimate']
    scenario = scenario_from_bag(written)
    params = node_parameters(scenario, scenario.model_config(), tmp_path / 'unused',
                             realtime=True, no_plant=True, nodes=[NODE])[NODE]
    assert params['ros__parameters']['command_lag'] == 1
    assert params['ros__parameters']['wait_for_command'] is False
    params['ros__parameters']['min_subscribers'] = {'fault_estimate': 1}   # the listener
    write_params_file(tmp_path / 'params.yaml', {NODE: params})
    lease = DomainLease()
    env = ros_environment(lease.domain, tmp_path / 'ros_log')
    env['PYTHONPATH'] = str(REPO)
    group = ProcessGroup(tmp_path / 'params.yaml', tmp_path, env, [NODE])
    try:
        group.start()
        listener = subprocess.Popen([sys.executable, '-c', LISTENER, str(len(expected)),
                                     str(tmp_path / 'heard.npz')], env=env, cwd=REPO,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        play = subprocess.run(CLI + ['play', str(fdi_bag), '--topics', '/quad/odom_delayed',
                                     '/quad/thrust_cmd', '--wait', '1', '--domain',
                                     str(lease.domain)],
                              capture_output=True, text=True, timeout=300, env=env)
        heard, err = listener.communicate(timeout=330)
    finally:
        group.stop()
        lease.release()
    assert play.returncode == 0, play.stderr
    assert f'played {2 * len(expected)} messages' in play.stdout, play.stdout
    assert heard.strip() == f'heard {len(expected)}', (heard, err,
                                                       (tmp_path / f'{NODE}.log').read_text())
    got = np.load(tmp_path / 'heard.npz')
    # one estimate per odometry, in order, on the bag's stamps; each paired with its own
    # command (one without it would be warned of in the node's log), so the decisions
    # are fdi's exactly and k_hat to the odometry's float round trip, as in lockstep
    assert np.array_equal(got['stamp'], np.asarray(expected.stamp_ns))
    assert np.array_equal(got['decision'], expected.values['velocity'].astype(np.int64))
    assert np.max(np.abs(got['k_hat'] - expected.values['position'])) < 1e-5
    log = (tmp_path / f'{NODE}.log').read_text()
    assert 'no command stamped' not in log, log
    assert processes_on_domain(lease.domain) == []
