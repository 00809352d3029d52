"""Frame math for the paper's state: Z-Y-X Euler angles, quaternions, body rates (REP 103).

Angles are scalars, so the trigonometry is ``math``'s (a numpy call on one float costs ~20x
more); this runs for every odometry message. ``trig=numpy`` takes arrays of angles instead (a
batch of vehicles).
"""

from __future__ import annotations

import math

import numpy as np

Vector3 = tuple[float, float, float]


def rotation_matrix(roll: float, pitch: float, yaw: float,
                    trig=math) -> tuple[Vector3, Vector3, Vector3]:
    """R = Rz(yaw) Ry(pitch) Rx(roll), by rows: body (FLU) to world (ENU)."""
    cr, sr = trig.cos(roll), trig.sin(roll)
    cp, sp = trig.cos(pitch), trig.sin(pitch)
    cy, sy = trig.cos(yaw), trig.sin(yaw)
    return (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )


def euler_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Quaternion (x, y, z, w) of the Z-Y-X rotation, w >= 0."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    quat = (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )
    return quat if quat[3] >= 0.0 else tuple(-c for c in quat)


def quaternion_to_euler(quat) -> Vector3:
    """Z-Y-X Euler angles (roll, pitch, yaw) of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(c) for c in quat)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def euler_rates_to_body_rates(roll: float, pitch: float, rates: Vector3,
                              trig=math) -> Vector3:
    """Body rates (p, q, r) from Euler rates (roll_rate, pitch_rate, yaw_rate)."""
    droll, dpitch, dyaw = rates
    cr, sr = trig.cos(roll), trig.sin(roll)
    cp, sp = trig.cos(pitch), trig.sin(pitch)
    return (
        droll - sp * dyaw,
        cr * dpitch + sr * cp * dyaw,
        -sr * dpitch + cr * cp * dyaw,
    )


def body_rates_to_euler_rates(roll: float, pitch: float, body: Vector3) -> Vector3:
    """Euler rates (roll_rate, pitch_rate, yaw_rate) from body rates (p, q, r); |pitch| < pi/2."""
    p, q, r = body
    cr, sr = math.cos(roll), math.sin(roll)
    cp, tp = math.cos(pitch), math.tan(pitch)
    return (
        p + (q * sr + r * cr) * tp,
        q * cr - r * sr,
        (q * sr + r * cr) / cp,
    )


def odometry_fields(state) -> tuple[Vector3, tuple[float, ...], Vector3, Vector3]:
    """REP 105 odometry of a 12-state vector: (position, quaternion xyzw, velocity, rates).

    Position and orientation in the world frame; velocity R^T (vx, vy, vz) and rates (p, q, r)
    in the body frame.
    """
    x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw = (float(v) for v in state)
    rows = rotation_matrix(roll, pitch, yaw)
    velocity = tuple(rows[0][i] * vx + rows[1][i] * vy + rows[2][i] * vz for i in range(3))
    return ((x, y, z), euler_to_quaternion(roll, pitch, yaw), velocity,
            euler_rates_to_body_rates(roll, pitch, (droll, dpitch, dyaw)))


def state_from_odometry_fields(position, quat, velocity, rates) -> np.ndarray:
    """12-state vector (paper order) from REP 105 odometry fields, inverse of odometry_fields."""
    norm = math.sqrt(sum(c * c for c in quat))
    roll, pitch, yaw = quaternion_to_euler([c / norm for c in quat])
    world_velocity = [sum(r * v for r, v in zip(row, velocity))
                      for row in rotation_matrix(roll, pitch, yaw)]
    euler_rates = body_rates_to_euler_rates(roll, pitch, rates)
    return np.array([position[0], world_velocity[0], position[1], world_velocity[1],
                     position[2], world_velocity[2], roll, euler_rates[0], pitch, euler_rates[1],
                     yaw, euler_rates[2]], dtype=float)


def vector3(msg) -> Vector3:
    """(x, y, z) of any message with those fields (geometry_msgs Point or Vector3)."""
    return msg.x, msg.y, msg.z


# The Odometry fields the state comes from, in odometry_message_fields' order.
ODOMETRY_FIELDS = ('pose.pose.position', 'pose.pose.orientation', 'twist.twist.linear',
                   'twist.twist.angular')


def odometry_message_fields(msg) -> tuple[Vector3, tuple[float, ...], Vector3, Vector3]:
    """(position, quaternion xyzw, velocity, rates) of an Odometry message object (rclpy's or
    rosbags')."""
    pose, twist = msg.pose.pose, msg.twist.twist
    q = pose.orientation
    return (vector3(pose.position), (q.x, q.y, q.z, q.w), vector3(twist.linear),
            vector3(twist.angular))


def odometry_message_state(msg) -> np.ndarray:
    """12-state vector of an Odometry message object (rclpy's or rosbags'), unchecked."""
    return state_from_odometry_fields(*odometry_message_fields(msg))
