"""Recorded messages as numbers: stamps and the arrays of each message type, read from rosbags'
objects, rclpy's objects or raw CDR bytes alike, with no ROS package imported (the reports read
bags on machines without ROS). Building messages for publishing is the ROS side's
(``quad_ftc_ros.ros.conversions``); the state vector's frame math is ``core.frames``'.
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

from quad_ftc_ros.core.frames import odometry_message_state
from quad_ftc_ros.core.timebase import NS_PER_S

# Types whose serialized form starts with a builtin_interfaces/Time (a Header or a Clock).
MARKERS_TYPE = 'visualization_msgs/msg/MarkerArray'
DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'
STAMPED_TYPES = {'nav_msgs/msg/Odometry', 'geometry_msgs/msg/WrenchStamped',
                 'sensor_msgs/msg/JointState', 'geometry_msgs/msg/PoseStamped',
                 'rosgraph_msgs/msg/Clock', 'sensor_msgs/msg/Imu', MARKERS_TYPE,
                 DIAGNOSTICS_TYPE}
DIAGNOSTIC_ERROR = 2        # diagnostic_msgs/DiagnosticStatus.ERROR
FAILURE_KEY = 'failed'      # the key of a status that reports a plug-in's failure
CDR_LITTLE_ENDIAN = b'\x00\x01'
CDR_STAMP = struct.Struct('<iI')


def ns_from_time(stamp: Any) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time (any object with sec and nanosec)."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def header_stamp_ns(data: bytes, msgtype: str = '') -> int | None:
    """Stamp of a serialized stamped message (CDR little endian), without deserializing it; a
    MarkerArray's is its first marker's (after the array's length)."""
    offset = 8 if msgtype == MARKERS_TYPE else 4
    if len(data) < offset + 8 or data[:2] != CDR_LITTLE_ENDIAN:
        return None
    sec, nanosec = CDR_STAMP.unpack_from(data, offset)
    return sec * NS_PER_S + nanosec


def stamp_of(msg: Any) -> int | None:
    """Header (or Clock) stamp of a message object [ns] (rclpy's or rosbags'), None if none."""
    header = getattr(msg, 'header', None)
    stamp = header.stamp if header is not None else getattr(msg, 'clock', None)
    return None if stamp is None else ns_from_time(stamp)


def values_of(msgtype: str, msg: Any) -> dict[str, np.ndarray]:
    """The arrays of one message (rclpy's or rosbags' objects alike), as bags are read:
    Odometry 'state' (12, paper order) and 'std' (the 1-sigma its covariance gives, paper
    order), JointState 'effort', 'position' (and 'velocity' where given), WrenchStamped
    'wrench' (force xyz, torque xyz), PoseStamped 'pose' (position xyz, quaternion xyzw), Imu
    'imu' (gyro xyz, specific force xyz)."""
    if msgtype == 'nav_msgs/msg/Odometry':
        pose, twist = np.asarray(msg.pose.covariance), np.asarray(msg.twist.covariance)
        var = np.empty(12)
        var[0::2] = np.concatenate([pose[[0, 7, 14]], pose[[21, 28, 35]]])
        var[1::2] = np.concatenate([twist[[0, 7, 14]], twist[[21, 28, 35]]])
        return {'state': odometry_message_state(msg), 'std': np.sqrt(np.maximum(var, 0.0))}
    if msgtype == 'sensor_msgs/msg/Imu':
        w, a = msg.angular_velocity, msg.linear_acceleration
        return {'imu': np.array([w.x, w.y, w.z, a.x, a.y, a.z])}
    if msgtype == 'sensor_msgs/msg/JointState':
        out = {'effort': np.asarray(msg.effort, dtype=float),
               'position': np.asarray(msg.position, dtype=float)}
        if len(msg.velocity):        # the fault estimate's decisions
            out['velocity'] = np.asarray(msg.velocity, dtype=float)
        return out
    if msgtype == 'geometry_msgs/msg/WrenchStamped':
        f, t = msg.wrench.force, msg.wrench.torque
        return {'wrench': np.array([f.x, f.y, f.z, t.x, t.y, t.z])}
    if msgtype == 'geometry_msgs/msg/PoseStamped':
        p, q = msg.pose.position, msg.pose.orientation
        return {'pose': np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w])}
    return {}


def efforts_from_wrench_rows(wrench: np.ndarray, arm_length: float) -> np.ndarray:
    """U1..U4 from rows of ``values_of``'s 'wrench' (the inverse of wrench_from_efforts)."""
    return np.column_stack([wrench[:, 2], wrench[:, 3] / arm_length, wrench[:, 4] / arm_length,
                            wrench[:, 5]])


def failure_messages(msg: Any) -> list[str]:
    """The messages of a DiagnosticArray's statuses that report a plug-in's failure (ERROR,
    with FAILURE_KEY among their values; rclpy's level is a byte, rosbags' an int)."""
    def level(status) -> int:
        value = status.level
        return value[0] if isinstance(value, (bytes, bytearray)) else int(value)

    return [status.message for status in msg.status if level(status) == DIAGNOSTIC_ERROR
            and any(kv.key == FAILURE_KEY for kv in status.values)]
