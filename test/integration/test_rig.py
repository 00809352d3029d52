"""A rig's sensors into the graph: a stand-in process publishes an IMU and a motion capture on
the rig's topics (best effort, rates that do not divide the control rate, jitter, latency)
along a known trajectory; the no-plant graph on the rig topic map estimates the state from
them, stamped with the sensor time it describes, and the estimate follows the trajectory."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

import numpy as np

from quad_ftc_ros.bags.reader import decoded_messages, read_bag
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros.run.domains import DomainLease
from quad_ftc_ros.ros.run.ready import READY
from test.conftest import Lines, stop_process
from test.integration.rig_standin import trajectory

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
REPO = Path(__file__).resolve().parents[2]
SECONDS = 4.0
SCENARIO = f'''
name: rig_hover
duration: {SECONDS}
initial_state: {{z: 1.0}}
reference: {{z: 1.0}}
sensors:
  imu: {{rate: 1000.0}}
  mocap: {{rate: 100.0}}
state_estimator: {{name: ekf, params: {{gyro_noise: 0.002, accel_noise: 0.02,
                                       position_noise: 0.0005}}}}
'''


def fly_on_the_stand_in(tmp_path, *rig_args: str):
    """The no-plant graph on the rig map, fed by the stand-in once the run says every node of
    it is matched (a controller still starting on a loaded machine would miss the seconds of
    IMU a test times its checks by): (its stdout, the run's stdout, the bag)."""
    scenario = tmp_path / 'rig_hover.yaml'
    scenario.write_text(SCENARIO)
    lease = DomainLease()
    env = {**os.environ, 'ROS_DOMAIN_ID': str(lease.domain), 'PYTHONPATH': str(REPO)}
    bag = tmp_path / 'bag'
    errors = tmp_path / 'run.stderr'
    with open(errors, 'w') as err_file:
        run = subprocess.Popen(CLI + ['run', str(scenario), '--realtime', '--no-plant',
                                      '--topics', 'rig', '--domain', str(lease.domain), '--bag',
                                      str(bag)],
                               stdout=subprocess.PIPE, stderr=err_file, text=True, env=env)
    said = Lines(run.stdout)
    try:
        said.until(READY, timeout=150)
        rig = subprocess.run([sys.executable, '-m', 'test.integration.rig_standin',
                              str(SECONDS + 2.0), *rig_args], env=env, capture_output=True,
                             text=True, timeout=120, cwd=REPO)
        run.wait(timeout=120)
    finally:
        stop_process(run)
        lease.release()
    out = said.rest()
    assert rig.returncode == 0 and rig.stdout.startswith('start '), rig.stdout + rig.stderr
    assert run.returncode == 0, out + errors.read_text()
    return rig.stdout, out, bag


def test_the_rig_topic_map_estimates_the_stand_in_trajectory(tmp_path):
    rig, out, bag = fly_on_the_stand_in(tmp_path)
    assert 'waiting for /imu/data' in out and 'source /imu/data: ' in out, out
    start = int(rig.split()[1])
    data = read_bag(bag)
    imu, poses, estimate = data['/imu/data'], data['/vrpn_mocap/quad/pose'], data['/quad/odom_est']
    assert len(imu) >= 0.9 * 250 * SECONDS and len(poses) >= 0.9 * 120 * SECONDS
    # the timer, on a loaded machine too (with two busy loops beside the suite on 2 cores:
    # 315 of the 800 a free machine publishes)
    assert len(estimate) >= 0.3 * 200 * SECONDS
    # each estimate is stamped with the time of the newest IMU sample it used (one the
    # stand-in sent: best effort, the recorder may miss one the estimator had)
    sent = np.array(next(line for line in rig.splitlines() if line.startswith('imu '))
                    .split()[1:], dtype=np.int64)
    assert np.all(np.isin(estimate.stamp_ns, sent)) and len(sent) >= len(imu)
    t = (estimate.stamp_ns - start) / 1e9
    truth = np.array([trajectory(s) for s in t])
    error = (estimate.values['state'] - truth)[t > 0.5]
    rms = np.sqrt(np.mean(error ** 2, axis=0))
    assert np.all(rms[[0, 2, 4]] < 0.005), rms          # position [m]
    assert np.all(rms[[1, 3, 5]] < 0.03), rms           # velocity [m/s]
    assert np.all(rms[[6, 8, 10]] < 0.005), rms         # attitude [rad]
    # the controller flew on the estimate: its commands answer the estimate's stamps
    assert np.isin(data['/quad/thrust_cmd'].stamp_ns, estimate.stamp_ns).mean() > 0.9


def test_an_imu_that_stops_is_said_and_the_controller_falls_back(tmp_path):
    rig, out, bag = fly_on_the_stand_in(tmp_path, '250', '120', '0.008', '2.0')
    start = int(rig.split()[1])
    data = read_bag(bag)
    estimate = data['/quad/odom_est']
    assert (estimate.stamp_ns.max() - start) / 1e9 < 2.01     # no estimate after the IMU
    said = [status for msg in decoded_messages(bag, '/diagnostics') for status in msg.status
            if status.name == 'state_estimator: sensors']
    assert any('imu_lost' in status.message and status.level == 1 for status in said), said
    commands = data['/quad/thrust_cmd']
    late = (commands.stamp_ns - start) / 1e9 > 2.3           # stale: older than 100 ms
    assert late.sum() > 50
    np.testing.assert_allclose(commands.values['effort'][late],
                               0.9 * load_model_config().vehicle.hover_thrust, rtol=0,
                               atol=1e-9)



def test_an_imu_that_freezes_goes_stale_and_the_controller_falls_back(tmp_path):
    """A driver that repeats its last sample with new stamps: the estimate is published, but
    the filter does not use the repeats, so its std grows until the controller falls back
    (0.2 m of position 1-sigma 0.2 s after the last usable sample)."""
    rig, out, bag = fly_on_the_stand_in(tmp_path, '250', '120', '0.008', 'inf', '2.0')
    start = int(rig.split()[1])
    data = read_bag(bag)
    estimate = data['/quad/odom_est']
    t = (estimate.stamp_ns - start) / 1e9
    assert t.max() > 3.0                                   # estimates go on being published
    said = [status for msg in decoded_messages(bag, '/diagnostics') for status in msg.status
            if status.name == 'state_estimator: sensors']
    assert any('imu_frozen' in status.message for status in said), said
    sigma = estimate.values['std'][:, 0]                   # x, [m]
    assert np.all(sigma[(t > 0.5) & (t < 1.9)] < 0.01) and np.all(sigma[t > 2.25] > 0.2), sigma
    commands = data['/quad/thrust_cmd']
    late = (commands.stamp_ns - start) / 1e9 > 2.3
    assert late.sum() > 50
    np.testing.assert_allclose(commands.values['effort'][late],
                               0.9 * load_model_config().vehicle.hover_thrust, rtol=0,
                               atol=1e-9)
    early = ((commands.stamp_ns - start) / 1e9 > 0.5) & ((commands.stamp_ns - start) / 1e9 < 2.0)
    assert not np.allclose(commands.values['effort'][early],
                           0.9 * load_model_config().vehicle.hover_thrust)
