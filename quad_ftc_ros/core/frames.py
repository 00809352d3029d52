"""Frame math for the paper's state: Z-Y-X Euler angles, quaternions, body rates (REP 103)."""

from __future__ import annotations

import numpy as np


def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): body (FLU) to world (ENU)."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Quaternion (x, y, z, w) of the Z-Y-X rotation, w >= 0."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    quat = np.array([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])
    return quat if quat[3] >= 0.0 else -quat


def quaternion_to_euler(quat: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (roll, pitch, yaw) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(c) for c in quat)
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return float(roll), float(pitch), float(yaw)


def euler_rates_to_body_rates(roll: float, pitch: float, rates: np.ndarray) -> np.ndarray:
    """Body rates (p, q, r) from Euler rates (roll_rate, pitch_rate, yaw_rate)."""
    droll, dpitch, dyaw = rates
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    return np.array([
        droll - sp * dyaw,
        cr * dpitch + sr * cp * dyaw,
        -sr * dpitch + cr * cp * dyaw,
    ])


def body_rates_to_euler_rates(roll: float, pitch: float, body: np.ndarray) -> np.ndarray:
    """Euler rates (roll_rate, pitch_rate, yaw_rate) from body rates (p, q, r); |pitch| < pi/2."""
    p, q, r = body
    cr, sr = np.cos(roll), np.sin(roll)
    cp, tp = np.cos(pitch), np.tan(pitch)
    return np.array([
        p + (q * sr + r * cr) * tp,
        q * cr - r * sr,
        (q * sr + r * cr) / cp,
    ])


def odometry_fields(state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """REP 105 odometry of a 12-state vector: (position, quaternion xyzw, velocity, rates).

    Position and orientation in the world frame; velocity R^T (vx, vy, vz) and rates (p, q, r)
    in the body frame.
    """
    roll, pitch, yaw = float(state[6]), float(state[8]), float(state[10])
    position = np.array([state[0], state[2], state[4]], dtype=float)
    quat = euler_to_quaternion(roll, pitch, yaw)
    velocity = rotation_matrix(roll, pitch, yaw).T @ np.array([state[1], state[3], state[5]])
    rates = euler_rates_to_body_rates(roll, pitch, np.array([state[7], state[9], state[11]]))
    return position, quat, velocity, rates


def state_from_odometry_fields(position, quat, velocity, rates) -> np.ndarray:
    """12-state vector (paper order) from REP 105 odometry fields, inverse of odometry_fields."""
    quat = np.asarray(quat, dtype=float)
    roll, pitch, yaw = quaternion_to_euler(quat / np.linalg.norm(quat))
    world_velocity = rotation_matrix(roll, pitch, yaw) @ np.asarray(velocity, dtype=float)
    euler_rates = body_rates_to_euler_rates(roll, pitch, np.asarray(rates, dtype=float))
    return np.array([position[0], world_velocity[0], position[1], world_velocity[1],
                     position[2], world_velocity[2], roll, euler_rates[0], pitch, euler_rates[1],
                     yaw, euler_rates[2]])


def vector3(msg) -> tuple[float, float, float]:
    """(x, y, z) of any message with those fields (geometry_msgs Point or Vector3)."""
    return msg.x, msg.y, msg.z


def odometry_message_state(msg) -> np.ndarray:
    """12-state vector of an Odometry message object (rclpy's or rosbags'), unchecked."""
    pose, twist = msg.pose.pose, msg.twist.twist
    q = pose.orientation
    return state_from_odometry_fields(vector3(pose.position), (q.x, q.y, q.z, q.w),
                                      vector3(twist.linear), vector3(twist.angular))
