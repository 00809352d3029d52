"""Frames, stamps and message classes every conversion shares."""

from __future__ import annotations

import importlib

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.timebase import NS_PER_S

WORLD_FRAME = 'world'


BODY_FRAME = 'base_link'


ROTOR_NAMES = ['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4']


class MessageError(ValueError):
    """A message that cannot be used: names the field and why."""


def time_from_ns(stamp_ns: int) -> Time:
    """builtin_interfaces/Time of an integer-nanosecond stamp."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def set_stamp(stamp: Time, stamp_ns: int) -> None:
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
    set_stamp(msg.clock, stamp_ns)
    return msg
