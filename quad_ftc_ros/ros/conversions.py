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
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from quad_ftc_ros.bags.messages import CDR_STAMP, FAILURE_KEY, MARKERS_TYPE, ns_from_time
from quad_ftc_ros.core.errors import plain, QuadFtcError
from quad_ftc_ros.core.estimators.base import DECISIONS, KIND_NAMES, STUCK
from quad_ftc_ros.core.frames import (
    euler_to_quaternion,
    ODOMETRY_FIELDS,
    odometry_fields,
    odometry_message_fields,
    quaternion_to_euler,
    state_from_odometry_fields,
    vector3,
)
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample
from quad_ftc_ros.core.timebase import NS_PER_S

WORLD_FRAME = 'world'
BODY_FRAME = 'base_link'
ROTOR_NAMES = ['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4']
DOUBLE, FLOAT = struct.Struct('<d'), struct.Struct('<f')


@functools.cache
def _typestore():
    # Built on first use: nodes that never decode raw bytes skip its ~0.1 s import.
    return get_typestore(Stores.ROS2_JAZZY)


# rosidl's primitive type names -> numpy dtypes, for rosbags' arrays of them
PRIMITIVE_DTYPES = {'double': np.float64, 'float': np.float32, 'int8': np.int8,
                    'uint8': np.uint8, 'octet': np.uint8, 'int16': np.int16,
                    'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
                    'int64': np.int64, 'uint64': np.uint64, 'boolean': np.bool_}


def cdr_bytes(msg, msgtype: str) -> bytes:
    """A message's CDR bytes as a bag stores them, serialized by rosbags (rclpy's serializer
    pads after an empty sequence of doubles, which rosbags' reader does not take)."""
    store = _typestore()
    return bytes(store.serialize_cdr(_as_rosbags(msg, msgtype, store), msgtype))


def _as_rosbags(msg, msgtype: str, store):
    """An rclpy message as rosbags' object of ``msgtype`` (``pkg/msg/Name``), field by field."""
    fields = {}
    for name, kind in msg.get_fields_and_field_types().items():
        value = getattr(msg, name)
        many = kind.startswith('sequence<') or kind.endswith(']')
        inner = kind[len('sequence<'):-1] if kind.startswith('sequence<') else kind.split('[')[0]
        if '/' in inner:
            package, type_name = inner.split('/')
            nested = f'{package}/msg/{type_name}'
            fields[name] = ([_as_rosbags(item, nested, store) for item in value] if many
                            else _as_rosbags(value, nested, store))
        elif many and inner in PRIMITIVE_DTYPES:
            fields[name] = np.asarray(value, dtype=PRIMITIVE_DTYPES[inner])
        elif isinstance(value, bytes) and not many:
            fields[name] = value[0]             # an octet or byte: rclpy's bytes of length 1
        else:
            fields[name] = list(value) if many else value
    return store.types[msgtype](**fields)


class MessageError(ValueError):
    """A message that cannot be used: names the field and why."""


def time_from_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time of an integer-nanosecond stamp."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def _set_stamp(stamp: Time, stamp_ns: int) -> None:
    stamp.sec, stamp.nanosec = divmod(int(stamp_ns), NS_PER_S)


def message_class(msgtype: str):
    """The rclpy message class of a ``pkg/msg/Name`` type."""
    try:
        package, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ValueError, ImportError, AttributeError):
        raise QuadFtcError(f'message type {msgtype!r}: no such message in the installed '
                           'ROS packages') from None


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
    """``out`` (named rotor_1..rotor_4 in base_link if it is not yet), or a new JointState
    so named, stamped."""
    if out is None:
        out = JointState()
    if list(out.name) != list(ROTOR_NAMES):
        out.name = list(ROTOR_NAMES)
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
                        out: JointState | None = None, stuck=None) -> JointState:
    """sensor_msgs/JointState for rotor_1..4: position = k_1..k_4 (Delta's diagonal, 0 for a
    stuck rotor); effort = the stuck thrusts [N], nan where not stuck, or empty when no rotor
    is stuck (as every fault state was before stuck rotors existed)."""
    out = _rotor_joint_state(stamp_ns, out)
    out.position = [float(k) for k in effectiveness]
    out.effort = [] if stuck is None else [float(f) for f in stuck]
    return out


def fault_state_from_message(msg: JointState) -> tuple[int, np.ndarray, np.ndarray | None]:
    """(stamp [ns], k_1..k_4, stuck thrusts or None) of a fault_state_message; raises
    MessageError if unusable."""
    if len(msg.position) != 4:
        raise MessageError(f'position has {len(msg.position)} entries, expected 4')
    k = np.array(msg.position, dtype=float)
    if not np.all(np.isfinite(k)):
        raise MessageError('position is not finite')
    if len(msg.effort) not in (0, 4):
        raise MessageError(f'effort has {len(msg.effort)} entries, expected 0 or 4')
    stuck = np.array(msg.effort, dtype=float) if len(msg.effort) else None
    if stuck is not None and (np.any(np.isinf(stuck)) or np.any(stuck < 0.0)):
        raise MessageError('effort (stuck thrusts) must be >= 0 N or nan')
    return ns_from_time(msg.header.stamp), k, stuck


def wrench_from_force(force: Sequence[float], stamp_ns: int,
                      out: WrenchStamped | None = None) -> WrenchStamped:
    """WrenchStamped in world: force = the disturbance [N], torque zero."""
    if out is None:
        out = WrenchStamped()
        out.header.frame_id = WORLD_FRAME
    _set_stamp(out.header.stamp, stamp_ns)
    out.wrench.force.x, out.wrench.force.y, out.wrench.force.z = (float(f) for f in force)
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


# The vehicle as markers in ``world`` (Foxglove's 3D panel, RViz): body, arms, rotors coloured
# by the thrust they produce (blue at 0, red at F_max), and the reference.
MARKER_NAMESPACE = 'quad'
BODY, ARMS, ROTORS, REFERENCE = range(4)
BODY_SIZE = (0.12, 0.12, 0.05)     # [m]
ROTOR_DIAMETER = 0.12              # [m]


def _across(rotors: Sequence[tuple[float, float, float]]) -> list[tuple[int, int]]:
    """The rotors in pairs across the centre (each with the one most nearly opposite it): the
    two lines of the frame's arms (front-rear and right-left on the plus frame)."""
    first = 0
    opposite = min(range(1, len(rotors)), key=lambda j: sum(
        a * b for a, b in zip(rotors[first][:2], rotors[j][:2])))
    rest = [i for i in range(len(rotors)) if i not in (first, opposite)]
    return [(first, opposite), (rest[0], rest[1])]


def _marker(kind: int, marker_id: int, scale, rgba) -> Marker:
    msg = Marker(ns=MARKER_NAMESPACE, id=marker_id, type=kind, action=Marker.ADD)
    msg.header.frame_id = WORLD_FRAME
    msg.scale.x, msg.scale.y, msg.scale.z = scale
    msg.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    return msg


def markers_message(rotors: Sequence[tuple[float, float, float]]) -> MarkerArray:
    """The vehicle's MarkerArray with its fixed parts, the rotors at their positions in
    base_link (the vehicle's ``rotor_x``, ``rotor_y``, ``rotor_z``); ``markers_from_state``
    fills it."""
    offsets = [tuple(float(v) for v in rotor) for rotor in rotors]
    body = _marker(Marker.CUBE, BODY, BODY_SIZE, (0.2, 0.2, 0.2, 1.0))
    arms = _marker(Marker.LINE_LIST, ARMS, (0.015, 0.0, 0.0), (0.5, 0.5, 0.5, 1.0))
    arms.points = [Point(x=x, y=y, z=z) for pair in _across(offsets)
                   for x, y, z in (offsets[pair[0]], offsets[pair[1]])]
    rotors = _marker(Marker.SPHERE_LIST, ROTORS, (ROTOR_DIAMETER,) * 3, (1.0, 1.0, 1.0, 1.0))
    rotors.points = [Point(x=x, y=y, z=z) for x, y, z in offsets]
    rotors.colors = [ColorRGBA(a=1.0) for _ in offsets]
    reference = _marker(Marker.SPHERE, REFERENCE, (0.2, 0.2, 0.2), (0.1, 0.8, 0.1, 0.5))
    return MarkerArray(markers=[body, arms, rotors, reference])


def markers_from_state(state: Sequence[float], thrusts: Sequence[float], max_thrust: float,
                       reference: Reference, stamp_ns: int, out: MarkerArray) -> MarkerArray:
    """``out`` (from ``markers_message``) for the vehicle at ``state`` producing ``thrusts``
    [N]: body, arms and rotors at the vehicle's pose, the reference at its position."""
    position, quat, _, _ = odometry_fields(state)
    body, arms, rotors, target = out.markers
    for marker in out.markers:
        _set_stamp(marker.header.stamp, stamp_ns)
    for marker in (body, arms, rotors):
        pose = marker.pose
        pose.position.x, pose.position.y, pose.position.z = position
        q = pose.orientation
        q.x, q.y, q.z, q.w = quat
    for color, thrust in zip(rotors.colors, thrusts):
        share = min(max(float(thrust) / max_thrust, 0.0), 1.0)
        color.r, color.g, color.b = share, 0.2, 1.0 - share
    target.pose.position.x, target.pose.position.y = reference.x, reference.y
    target.pose.position.z = reference.z
    qx, qy, qz, qw = euler_to_quaternion(0.0, 0.0, reference.yaw)
    q = target.pose.orientation
    q.x, q.y, q.z, q.w = float(qx), float(qy), float(qz), float(qw)
    return out


class MarkersCdr:
    """``markers_from_state`` as CDR bytes, for a publisher's ``publish`` (raw), written in a
    few microseconds instead of rclpy's ~80 us serialization of the nested MarkerArray.

    The message is serialized once with a distinct sentinel in every field that moves (stamps,
    poses, rotor colours, the reference); each sentinel's byte offset is found once, and every
    call writes the new values there. The result deserializes to ``markers_from_state``'s
    message (tested).
    """

    def __init__(self, rotors: Sequence[tuple[float, float, float]]) -> None:
        from rclpy.serialization import serialize_message

        msg = markers_message(rotors)
        sentinels: list[tuple[str, object]] = []
        counter = iter(range(1, 1000))

        def mark(kind: str) -> float | int:
            value = 12345.0 + next(counter) / 128.0 if kind != 'stamp' else \
                0x5EC00000 + next(counter)
            sentinels.append((kind, value))
            return value

        for marker in msg.markers:
            marker.header.stamp.sec = mark('stamp')
        for marker in msg.markers:
            pose = marker.pose
            pose.position.x, pose.position.y, pose.position.z = (mark('d') for _ in range(3))
            q = pose.orientation
            q.x, q.y, q.z, q.w = (mark('d') for _ in range(4))
        for color in msg.markers[ROTORS].colors:
            color.r, color.g, color.b = (mark('f') for _ in range(3))
        # rclpy leaves its alignment padding as it finds it in memory, so the bytes would differ
        # from process to process; rosbags' serializer writes zeros there.
        store = _typestore()
        template = store.serialize_cdr(store.deserialize_cdr(serialize_message(msg),
                                                             MARKERS_TYPE), MARKERS_TYPE)
        # and DDS pads a payload to 4 bytes between processes, not within one: pad it here.
        template = bytes(template) + bytes(-len(template) % 4)
        self.offsets = []
        for kind, value in sentinels:
            packed = (struct.pack('<i', value) if kind == 'stamp' else
                      struct.pack('<d' if kind == 'd' else '<f', value))
            offset = template.find(packed)
            if offset < 0 or template.find(packed, offset + 1) >= 0:
                raise RuntimeError(f'markers: sentinel {value} not unique in the CDR template')
            self.offsets.append(offset)
        self.template = template
        count = len(msg.markers)
        self.stamps = self.offsets[:count]
        self.poses = [self.offsets[count + 7 * i:count + 7 * (i + 1)] for i in range(count)]
        self.colors = [self.offsets[count + 7 * count + 3 * i:count + 7 * count + 3 * (i + 1)]
                       for i in range(4)]

    def fill(self, state: Sequence[float], thrusts: Sequence[float], max_thrust: float,
             reference: Reference, stamp_ns: int) -> bytes:
        """The serialized MarkerArray of ``markers_from_state`` with the same arguments."""
        data = bytearray(self.template)
        sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
        for offset in self.stamps:
            CDR_STAMP.pack_into(data, offset, sec, nanosec)
        position, quat, _, _ = odometry_fields(state)
        vehicle = (*position, *quat)
        for offsets in self.poses[:REFERENCE]:
            for offset, value in zip(offsets, vehicle):
                DOUBLE.pack_into(data, offset, value)
        yaw_quat = euler_to_quaternion(0.0, 0.0, reference.yaw)
        for offset, value in zip(self.poses[REFERENCE],
                                 (reference.x, reference.y, reference.z, *yaw_quat)):
            DOUBLE.pack_into(data, offset, float(value))
        for offsets, thrust in zip(self.colors, thrusts):
            share = min(max(float(thrust) / max_thrust, 0.0), 1.0)
            for offset, value in zip(offsets, (share, 0.2, 1.0 - share)):
                FLOAT.pack_into(data, offset, value)
        return bytes(data)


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


def failure_diagnostics(node: str, what: str, failure: str, stamp_ns: int,
                        values: dict[str, str]) -> DiagnosticArray:
    """/diagnostics of a plug-in's failure: one ERROR status named ``<node>: <what>``, the
    failure's line as its message, ``values`` as key/value pairs after FAILURE_KEY (which
    tells it from an ERROR that is a finding, a rotor declared faulty)."""
    msg = DiagnosticArray()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.status = [DiagnosticStatus(
        level=DiagnosticStatus.ERROR, name=f'{node}: {what}', message=failure, hardware_id='',
        values=[KeyValue(key=FAILURE_KEY, value=what)]
        + [KeyValue(key=key, value=value) for key, value in values.items()])]
    return msg


def fault_estimate_message(estimate, stamp_ns: int, out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState for rotor_1..4: position = k_hat, effort = its 1-sigma,
    velocity = the decision code (0 healthy, 1 loss of effectiveness, 2 stuck)."""
    out = _rotor_joint_state(stamp_ns, out)
    out.position = [float(k) for k in estimate.k_hat]
    out.effort = [float(s) for s in estimate.std]
    out.velocity = [float(code) for code in estimate.decision]
    return out


def fault_estimate_from_message(msg: JointState) -> tuple[int, np.ndarray, np.ndarray]:
    """(stamp [ns], k_hat, the decision codes) of a fault_estimate_message; raises
    MessageError if unusable."""
    if len(msg.position) != 4 or len(msg.velocity) != 4:
        raise MessageError(f'position and velocity have {len(msg.position)} and '
                           f'{len(msg.velocity)} entries, expected 4 each')
    k_hat = np.array(msg.position, dtype=float)
    if not np.all(np.isfinite(k_hat)) or np.any(k_hat < 0.0) or np.any(k_hat > 1.0):
        raise MessageError('position (k_hat) must be finite and within [0, 1]')
    codes = np.array(msg.velocity, dtype=float)
    if not np.all(np.isin(codes, DECISIONS)):
        raise MessageError(f'velocity (the decisions) {plain(codes)}: each must be one of '
                           f'{", ".join(map(str, DECISIONS))}')
    return ns_from_time(msg.header.stamp), k_hat, codes.astype(np.int64)


def stuck_thrust_message(stuck, stamp_ns: int, out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState for rotor_1..4: effort = the estimated thrust [N] of each rotor
    declared stuck, nan elsewhere (published with each estimate that declares one)."""
    out = _rotor_joint_state(stamp_ns, out)
    out.effort = [float(f) for f in stuck]
    return out


def stuck_thrust_from_message(msg: JointState) -> tuple[int, np.ndarray]:
    """(stamp [ns], the stuck thrusts [N], nan where not stuck) of a stuck_thrust_message;
    raises MessageError if unusable."""
    if len(msg.effort) != 4:
        raise MessageError(f'effort has {len(msg.effort)} entries, expected 4')
    stuck = np.array(msg.effort, dtype=float)
    if np.any(np.isinf(stuck)) or np.any(stuck < 0.0) or np.all(np.isnan(stuck)):
        raise MessageError(f'effort (stuck thrusts) {plain(stuck)}: each must be >= 0 N or '
                           'nan, and one a thrust')
    return ns_from_time(msg.header.stamp), stuck


def decision_diagnostics(node: str, estimate, stamp_ns: int) -> DiagnosticArray:
    """/diagnostics of an estimator's decisions: one status per rotor, OK or ERROR when
    declared faulty, the kind in its message ('declared faulty: stuck'), k_hat and its 1-sigma
    as values, and a stuck rotor's estimated thrust [N]."""
    msg = DiagnosticArray()
    msg.header.stamp = time_from_ns(stamp_ns)
    stuck = (np.full(4, np.nan) if estimate.stuck_thrust is None
             else np.asarray(estimate.stuck_thrust, dtype=float))
    msg.status = []
    for name, k, s, code, thrust in zip(ROTOR_NAMES, estimate.k_hat, estimate.std,
                                        estimate.decision, stuck):
        values = [KeyValue(key='k_hat', value=f'{k:.4f}'), KeyValue(key='std', value=f'{s:.4f}')]
        if code == STUCK:
            values.append(KeyValue(key='stuck_thrust', value=f'{thrust:.4f}'))
        msg.status.append(DiagnosticStatus(
            level=DiagnosticStatus.ERROR if code else DiagnosticStatus.OK,
            name=f'{node}: {name}', hardware_id=name,
            message=f'declared faulty: {KIND_NAMES[int(code)]}' if code else 'healthy',
            values=values))
    return msg


# -- the sensor suite and the state estimate (v3) ------------------------------------------------
SENSOR_COUNT_NAMES = ['imu', 'mocap']
UNIT_QUATERNION_TOLERANCE = 1e-3     # |q| - 1 beyond this is not an orientation


def imu_message(sample: ImuSample, out: Imu | None = None) -> Imu:
    """sensor_msgs/Imu in base_link of a sample: body rates, specific force, no orientation
    (orientation_covariance[0] = -1)."""
    if out is None:
        out = Imu()
        out.header.frame_id = BODY_FRAME
        out.orientation_covariance[0] = -1.0
    _set_stamp(out.header.stamp, sample.stamp_ns)
    w, a = out.angular_velocity, out.linear_acceleration
    w.x, w.y, w.z = sample.gyro
    a.x, a.y, a.z = sample.accel
    return out


def imu_sample_from_message(msg) -> ImuSample:
    """The sample of a sensor_msgs/Imu; raises MessageError if it is not finite."""
    gyro, accel = vector3(msg.angular_velocity), vector3(msg.linear_acceleration)
    if not all(math.isfinite(v) for v in gyro + accel):
        raise MessageError(f'angular_velocity {gyro} or linear_acceleration {accel} is not '
                           'finite')
    return ImuSample(ns_from_time(msg.header.stamp), gyro, accel)


def pose_message(sample: MocapSample, out: PoseStamped | None = None) -> PoseStamped:
    """geometry_msgs/PoseStamped in world of a mocap sample, stamped with the time it
    describes."""
    if out is None:
        out = PoseStamped()
        out.header.frame_id = WORLD_FRAME
    _set_stamp(out.header.stamp, sample.stamp_ns)
    position, q = out.pose.position, out.pose.orientation
    position.x, position.y, position.z = sample.position
    q.x, q.y, q.z, q.w = sample.quaternion
    return out


def mocap_sample_from_message(msg, frame: str = WORLD_FRAME) -> MocapSample:
    """The sample of a PoseStamped; raises MessageError for another frame, a non-finite value
    or a quaternion that is not a unit one."""
    if msg.header.frame_id != frame:
        raise MessageError(f'frame_id {msg.header.frame_id!r}, expected {frame!r}')
    q = msg.pose.orientation
    position, quat = vector3(msg.pose.position), (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in position + quat):
        raise MessageError(f'position {position} or orientation {quat} is not finite')
    norm = math.sqrt(sum(c * c for c in quat))
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise MessageError(f'orientation {quat} has norm {norm:.6g}, not a unit quaternion')
    return MocapSample(ns_from_time(msg.header.stamp), position, quat)


def sensors_sent_message(stamp_ns: int, imu: int, mocap: int,
                         out: JointState | None = None) -> JointState:
    """The plant's announcement of step t_k: how many IMU and mocap samples it published in
    that step (JointState, names imu and mocap, position = the counts)."""
    if out is None:
        out = JointState(name=list(SENSOR_COUNT_NAMES))
    _set_stamp(out.header.stamp, stamp_ns)
    out.position = [float(imu), float(mocap)]
    return out


def sensors_sent_from_message(msg) -> tuple[int, int, int]:
    """(stamp [ns], IMU count, mocap count) of an announcement; MessageError if unusable."""
    if list(msg.name) != SENSOR_COUNT_NAMES or len(msg.position) != 2:
        raise MessageError(f'name {list(msg.name)} with {len(msg.position)} positions, '
                           f'expected {SENSOR_COUNT_NAMES} with 2')
    counts = [float(c) for c in msg.position]
    if not all(c >= 0 and c == int(c) for c in counts):
        raise MessageError(f'counts {counts} are not whole numbers >= 0')
    return ns_from_time(msg.header.stamp), int(counts[0]), int(counts[1])


# Paper-order indices of the estimate's std: position x y z, velocity, angles, angle rates.
_POSITION, _VELOCITY, _ANGLES, _RATES = (0, 2, 4), (1, 3, 5), (6, 8, 10), (7, 9, 11)


def odometry_from_estimate(state, std, stamp_ns: int,
                           out: Odometry | None = None) -> Odometry:
    """nav_msgs/Odometry of a state estimate: the state as /quad/odom carries it, and the
    variances on the covariance diagonals (pose: position, then roll pitch yaw; twist: the
    velocity's, then the rates', each taken per axis)."""
    out = odometry_from_state(state, stamp_ns, out=out)
    var = np.square(np.asarray(std, dtype=float))
    pose, twist = [0.0] * 36, [0.0] * 36
    for i, (p, a) in enumerate(zip(_POSITION, _ANGLES)):
        pose[7 * i], pose[7 * (i + 3)] = var[p], var[a]
    for i, (v, r) in enumerate(zip(_VELOCITY, _RATES)):
        twist[7 * i], twist[7 * (i + 3)] = var[v], var[r]
    out.pose.covariance, out.twist.covariance = pose, twist
    return out


def position_std_of_odometry(msg) -> float:
    """The largest position 1-sigma an Odometry's covariance gives [m] (0: none given)."""
    cov = msg.pose.covariance
    return math.sqrt(max(0.0, cov[0], cov[7], cov[14]))
