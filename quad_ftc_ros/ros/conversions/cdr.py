"""The byte-level fast paths: CDR as a bag stores it, and messages read or written as bytes
without rclpy's per-message (de)serialization."""

from __future__ import annotations

import functools
import struct
from typing import Any, Sequence

import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.bags.messages import CDR_STAMP, MARKERS_TYPE
from quad_ftc_ros.core.frames import (
    euler_to_quaternion,
    odometry_fields,
)
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.ros.conversions.common import MessageError
from quad_ftc_ros.ros.conversions.markers import markers_message, REFERENCE, ROTORS
from quad_ftc_ros.ros.conversions.state import state_from_odometry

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


def odometry_and_state_from_cdr(data: bytes) -> tuple[Any, np.ndarray]:
    """(message, 12-state vector) of a raw subscription's Odometry bytes; MessageError if
    unusable. The message is rosbags' object (same fields as rclpy's; its deserializer is ~3x
    faster for this nested type)."""
    try:
        msg = _typestore().deserialize_cdr(data, 'nav_msgs/msg/Odometry')
    except SerdeError as exc:
        raise MessageError(f'not a serialized nav_msgs/msg/Odometry: {exc}') from None
    return msg, state_from_odometry(msg)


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
