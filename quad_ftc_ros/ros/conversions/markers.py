"""The vehicle as visualization markers (Foxglove's 3D panel, RViz)."""

from __future__ import annotations

from typing import Sequence

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from quad_ftc_ros.core.frames import (
    euler_to_quaternion,
    odometry_fields,
)
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.ros.conversions.common import set_stamp, WORLD_FRAME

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
        set_stamp(marker.header.stamp, stamp_ns)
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
