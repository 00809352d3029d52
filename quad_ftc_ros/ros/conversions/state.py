"""The paper's state to nav_msgs/Odometry and back (the conventions in the package's
docstring), a state estimate with its covariance, and the reference as a pose."""

from __future__ import annotations

import itertools
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np

from quad_ftc_ros.core.frames import (
    euler_to_quaternion,
    ODOMETRY_FIELDS,
    odometry_fields,
    odometry_message_fields,
    quaternion_to_euler,
    state_from_odometry_fields,
)
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.ros.conversions.common import (
    BODY_FRAME,
    MessageError,
    set_stamp,
    time_from_ns,
    WORLD_FRAME,
)


def odometry_from_state(state: np.ndarray, stamp_ns: int,
                        out: Odometry | None = None) -> Odometry:
    """nav_msgs/Odometry of a 12-state vector (paper order)."""
    if out is None:
        out = Odometry(child_frame_id=BODY_FRAME)
        out.header.frame_id = WORLD_FRAME
    set_stamp(out.header.stamp, stamp_ns)
    position, quat, velocity, rates = odometry_fields(state)
    pose, twist = out.pose.pose, out.twist.twist
    pose.position.x, pose.position.y, pose.position.z = position
    q = pose.orientation
    q.x, q.y, q.z, q.w = quat
    twist.linear.x, twist.linear.y, twist.linear.z = velocity
    twist.angular.x, twist.angular.y, twist.angular.z = rates
    return out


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
