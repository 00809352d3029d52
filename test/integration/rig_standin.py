"""A stand-in for a rig's sensors, run as its own process: an IMU on /imu/data and a motion
capture on /vrpn_mocap/quad/pose (both best effort, as the drivers publish), along a known
trajectory, at rates that do not divide the control rate, with timer jitter and the mocap's
latency; stamps are the wall-clock times the samples describe.

    python -m test.integration.rig_standin SECONDS [IMU_HZ MOCAP_HZ LATENCY_S [IMU_STOPS_AT
        [IMU_FREEZES_AT]]]

(IMU_STOPS_AT: from then on the IMU publishes nothing, the mocap goes on; IMU_FREEZES_AT: from
then on it repeats its last sample with new stamps, as a driver whose device hangs.)

``trajectory(t)`` is the truth the test compares the estimate with: it starts at rest at
(0, 0, 1), then moves smoothly in x, y, z and yaw, tilting a little.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from quad_ftc_ros.core.frames import (
    euler_rates_to_body_rates,
    euler_to_quaternion,
    rotation_matrix,
)

GRAVITY = 9.81
OMEGA = 1.5          # [rad/s] of the motion
H = 1e-4             # [s] step of the numerical derivatives


def trajectory(t: float) -> np.ndarray:
    """The 12 states (paper order) at time t [s] from the start."""
    def pose(s: float) -> np.ndarray:
        c1, c2 = 1 - math.cos(OMEGA * s), 1 - math.cos(2 * OMEGA * s)
        return np.array([0.3 * c1, 0.2 * c2, 1.0 + 0.1 * c1,
                         0.05 * math.sin(OMEGA * s) ** 2, 0.04 * c1, 0.3 * c1])
    p = pose(t)
    d = (pose(t + H) - pose(t - H)) / (2 * H)
    x, y, z, roll, pitch, yaw = p
    vx, vy, vz, droll, dpitch, dyaw = d
    return np.array([x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw])


def imu_sample(t: float) -> tuple[tuple, tuple]:
    """(gyro, specific force) of the trajectory at t, exact."""
    s = trajectory(t)
    a = (trajectory(t + H)[[1, 3, 5]] - trajectory(t - H)[[1, 3, 5]]) / (2 * H)
    roll, pitch, yaw = s[6], s[8], s[10]
    gyro = euler_rates_to_body_rates(roll, pitch, (s[7], s[9], s[11]))
    rows = np.array(rotation_matrix(roll, pitch, yaw))
    force = rows.T @ (a + (0.0, 0.0, GRAVITY))
    return tuple(gyro), tuple(force)


def main(argv: list[str]) -> int:
    from geometry_msgs.msg import PoseStamped
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import Imu

    from test.integration.standin_ready import wait_for_nodes

    seconds = float(argv[0])
    imu_hz, mocap_hz, latency = (float(v) for v in (argv[1:4] or (250.0, 120.0, 0.008)))
    imu_stops_at = float(argv[4]) if len(argv) > 4 else float('inf')
    imu_freezes_at = float(argv[5]) if len(argv) > 5 else float('inf')
    frozen = None
    rng = np.random.default_rng(5)
    rclpy.init()
    node = rclpy.create_node('rig_standin')
    imu_pub = node.create_publisher(Imu, '/imu/data', qos_profile_sensor_data)
    pose_pub = node.create_publisher(PoseStamped, '/vrpn_mocap/quad/pose',
                                     qos_profile_sensor_data)
    # the estimator and the recorder on each sensor (standin_ready)
    wait_for_nodes(node, ('recorder', 'state_estimator', 'delay', 'fault_injector',
                          'smc_controller'), {imu_pub: 2, pose_pub: 2})
    start_ns = node.get_clock().now().nanoseconds
    print(f'start {start_ns}', flush=True)
    next_imu, next_pose, pending, sent = 0.0, 0.0, [], []
    while True:
        now = (node.get_clock().now().nanoseconds - start_ns) / 1e9
        if now > seconds:
            break
        if now >= next_imu and now < imu_stops_at:   # a sample of its time (timer jitter)
            gyro, force = imu_sample(now)
            msg = Imu()
            msg.header.frame_id = 'base_link'
            msg.header.stamp = rclpy.time.Time(nanoseconds=start_ns + int(now * 1e9)).to_msg()
            msg.orientation_covariance[0] = -1.0
            if frozen is None:
                values = ([g + 0.002 * rng.standard_normal() for g in gyro]
                          + [f + 0.02 * rng.standard_normal() for f in force])
                frozen = values if now >= imu_freezes_at else None
            else:
                values = frozen
            msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = values[:3]
            a = msg.linear_acceleration
            a.x, a.y, a.z = values[3:]
            imu_pub.publish(msg)
            sent.append(start_ns + int(now * 1e9))
            next_imu += (1.0 + 0.1 * rng.uniform(-1, 1)) / imu_hz
        if now >= next_pose:      # measured now, published after the latency
            s = trajectory(now)
            msg = PoseStamped()
            msg.header.frame_id = 'world'
            msg.header.stamp = rclpy.time.Time(nanoseconds=start_ns + int(now * 1e9)).to_msg()
            p, q = msg.pose.position, msg.pose.orientation
            p.x, p.y, p.z = (s[i] + 0.0005 * rng.standard_normal() for i in (0, 2, 4))
            q.x, q.y, q.z, q.w = euler_to_quaternion(s[6], s[8], s[10])
            pending.append((now + latency, msg))
            next_pose += 1.0 / mocap_hz
        while pending and pending[0][0] <= now:
            pose_pub.publish(pending.pop(0)[1])
        time.sleep(0.0002)
    print('imu ' + ' '.join(map(str, sent)), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main(sys.argv[1:]))
