"""The one conversion between the paper's vectors and ROS messages (REP 103 / REP 105).

Odometry: pose in ``world`` (ENU), orientation the quaternion of R = Rz(yaw) Ry(pitch) Rx(roll);
twist in ``base_link`` (FLU): linear = R^T (vx, vy, vz), angular = body rates (p, q, r).

The message builders take ``out=``, a message of their own making to fill again: a publisher
that keeps one saves building the nested message every step (rclpy serializes on publish, so
the object is free again right after).
"""

from __future__ import annotations

import functools
import importlib
import itertools
import math
import struct
from typing import Any, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from quad_ftc_ros.core.frames import (euler_to_quaternion, ODOMETRY_FIELDS, odometry_fields,
                                      odometry_message_fields, odometry_message_state,
                                      quaternion_to_euler, state_from_odometry_fields)
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.timebase import NS_PER_S

WORLD_FRAME = 'world'
BODY_FRAME = 'base_link'
ROTOR_NAMES = ['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4']
# Types whose serialized form starts with a builtin_interfaces/Time (a Header or a Clock).
STAMPED_TYPES = {'nav_msgs/msg/Odometry', 'geometry_msgs/msg/WrenchStamped',
                 'sensor_msgs/msg/JointState', 'geometry_msgs/msg/PoseStamped',
                 'rosgraph_msgs/msg/Clock'}
CDR_LITTLE_ENDIAN = b'\x00\x01'
CDR_STAMP = struct.Struct('<iI')


@functools.cache
def _typestore():
    # Built on first use: nodes that never decode raw bytes skip its ~0.1 s import.
    return get_typestore(Stores.ROS2_JAZZY)


class MessageError(ValueError):
    """A message that cannot be used: names the field and why."""


def time_from_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time of an integer-nanosecond stamp."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def _set_stamp(stamp: Time, stamp_ns: int) -> None:
    stamp.sec, stamp.nanosec = divmod(int(stamp_ns), NS_PER_S)


def ns_from_time(stamp: Time) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def header_stamp_ns(data: bytes) -> int | None:
    """Stamp of a serialized stamped message (CDR little endian), without deserializing it."""
    if len(data) < 12 or data[:2] != CDR_LITTLE_ENDIAN:
        return None
    sec, nanosec = CDR_STAMP.unpack_from(data, 4)
    return sec * NS_PER_S + nanosec


def stamp_of(msg: Any) -> int | None:
    """Header (or Clock) stamp of a message object [ns] (rclpy's or rosbags'), None if none."""
    header = getattr(msg, 'header', None)
    stamp = header.stamp if header is not None else getattr(msg, 'clock', None)
    return None if stamp is None else ns_from_time(stamp)


def message_class(msgtype: str):
    """The rclpy message class of a ``pkg/msg/Name`` type."""
    try:
        package, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        raise QuadFtcError(f'message type {msgtype!r}: no such message in the installed '
                           'ROS packages') from None


def values_of(msgtype: str, msg: Any) -> dict[str, np.ndarray]:
    """The arrays of one message (rclpy's or rosbags' objects alike), as bags are read:
    Odometry 'state' (12, paper order), JointState 'effort' and 'position', WrenchStamped
    'wrench' (force xyz, torque xyz), PoseStamped 'pose' (position xyz, quaternion xyzw)."""
    if msgtype == 'nav_msgs/msg/Odometry':
        return {'state': odometry_message_state(msg)}
    if msgtype == 'sensor_msgs/msg/JointState':
        return {'effort': np.asarray(msg.effort, dtype=float),
                'position': np.asarray(msg.position, dtype=float)}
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


def clock_message(stamp_ns: int, out: Clock | None = None) -> Clock:
    """rosgraph_msgs/Clock at the stamp."""
    msg = Clock() if out is None else out
    _set_stamp(msg.clock, stamp_ns)
    return msg


def odometry_from_state(state: np.ndarray, stamp_ns: int,
                        out: Odometry | None = None) -> Odometry:
    """nav_msgs/Odometry of a 12-state vector (paper order)."""
    if out is None:
        out = Odometry(child_frame_id=BODY_FRAME)
        out.header.frame_id = WORLD_FRAME
    _set_stamp(out.header.stamp, stamp_ns)
    position, quat, velocity, rates = odometry_fields(state)
    pose, twist = out.pose.pose, out.twist.twist
    pose.position.x, pose.position.y, pose.position.z = position
    q = pose.orientation
    q.x, q.y, q.z, q.w = quat
    twist.linear.x, twist.linear.y, twist.linear.z = velocity
    twist.angular.x, twist.angular.y, twist.angular.z = rates
    return out


def odometry_and_state_from_cdr(data: bytes) -> tuple[Any, np.ndarray]:
    """(message, 12-state vector) of a raw subscription's Odometry bytes; MessageError if
    unusable. The message is rosbags' object (same fields as rclpy's; its deserializer is ~3x
    faster for this nested type)."""
    try:
        msg = _typestore().deserialize_cdr(data, 'nav_msgs/msg/Odometry')
    except SerdeError as exc:
        raise MessageError(f'not a serialized nav_msgs/msg/Odometry: {exc}') from None
    return msg, state_from_odometry(msg)


def state_from_odometry(msg: Odometry) -> np.ndarray:
    """12-state vector (paper order) of a nav_msgs/Odometry; raises MessageError if unusable."""
    fields = dict(zip(ODOMETRY_FIELDS, odometry_message_fields(msg)))
    if not all(map(math.isfinite, itertools.chain(*fields.values()))):
        bad = next(f for f, numbers in fields.items() if not all(map(math.isfinite, numbers)))
        raise MessageError(f'{bad} is not finite')
    norm = math.sqrt(sum(c * c for c in fields['pose.pose.orientation']))
    if not 0.5 < norm < 1.5:
        raise MessageError(f'pose.pose.orientation is not a unit quaternion (norm {norm:.3g})')
    return state_from_odometry_fields(*fields.values())


def _rotor_joint_state(stamp_ns: int, out: JointState | None) -> JointState:
    """``out``, or a new JointState for rotor_1..rotor_4 in base_link, stamped."""
    if out is None:
        out = JointState(name=list(ROTOR_NAMES))
        out.header.frame_id = BODY_FRAME
    _set_stamp(out.header.stamp, stamp_ns)
    return out


def joint_state_from_thrusts(thrusts: Sequence[float], stamp_ns: int,
                             out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState with effort = F1..F4 [N] for rotor_1..rotor_4."""
    out = _rotor_joint_state(stamp_ns, out)
    out.effort = [float(f) for f in thrusts]
    return out


def fault_state_message(effectiveness: Sequence[float], stamp_ns: int,
                        out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState with position = k_1..k_4 (Delta's diagonal) for rotor_1..4."""
    out = _rotor_joint_state(stamp_ns, out)
    out.position = [float(k) for k in effectiveness]
    return out


def thrusts_from_joint_state(msg: JointState) -> np.ndarray:
    """F1..F4 [N] of a JointState in rotor order; raises MessageError if unusable."""
    if len(msg.effort) != 4:
        raise MessageError(f'effort has {len(msg.effort)} entries, expected 4')
    thrusts = np.array(msg.effort, dtype=float)
    if msg.name and list(msg.name) != ROTOR_NAMES:
        order = {name: i for i, name in enumerate(msg.name)}
        if set(order) != set(ROTOR_NAMES):
            raise MessageError(f'name {list(msg.name)} is not rotor_1..rotor_4')
        thrusts = thrusts[[order[name] for name in ROTOR_NAMES]]
    if not np.all(np.isfinite(thrusts)):
        raise MessageError('effort is not finite')
    return thrusts


def wrench_from_efforts(efforts: Sequence[float], arm_length: float, stamp_ns: int,
                        out: WrenchStamped | None = None) -> WrenchStamped:
    """WrenchStamped: force.z = U1 [N]; torque = (l U2, l U3, U4) [N m] in base_link."""
    u1, u2, u3, u4 = (float(u) for u in efforts)
    if out is None:
        out = WrenchStamped()
        out.header.frame_id = BODY_FRAME
    _set_stamp(out.header.stamp, stamp_ns)
    out.wrench.force.z = u1
    out.wrench.torque.x = arm_length * u2
    out.wrench.torque.y = arm_length * u3
    out.wrench.torque.z = u4
    return out


def reference_from_pose(msg: PoseStamped) -> Reference:
    """Setpoint (x, y, z, yaw) of a PoseStamped in ``world``; raises MessageError if unusable."""
    p, q = msg.pose.position, msg.pose.orientation
    numbers = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in numbers):
        raise MessageError('pose is not finite')
    quat = np.array([q.x, q.y, q.z, q.w])
    norm = float(np.linalg.norm(quat))
    yaw = quaternion_to_euler(quat / norm)[2] if norm > 0.5 else 0.0
    return Reference(x=p.x, y=p.y, z=p.z, yaw=yaw)


def pose_from_reference(reference: Reference, stamp_ns: int) -> PoseStamped:
    """PoseStamped of a setpoint, orientation = yaw about z."""
    msg = PoseStamped()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (
        reference.x, reference.y, reference.z)
    qx, qy, qz, qw = euler_to_quaternion(0.0, 0.0, reference.yaw)
    msg.pose.orientation.x, msg.pose.orientation.y = float(qx), float(qy)
    msg.pose.orientation.z, msg.pose.orientation.w = float(qz), float(qw)
    return msg
