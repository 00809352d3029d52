"""The rig's sensors: IMU and motion-capture samples as sensor_msgs/Imu and PoseStamped, and
the plant's per-step sample counts."""

from __future__ import annotations

import math

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Imu, JointState

from quad_ftc_ros.bags.messages import ns_from_time
from quad_ftc_ros.core.frames import (
    vector3,
)
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample
from quad_ftc_ros.ros.conversions.common import BODY_FRAME, MessageError, set_stamp, WORLD_FRAME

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
    set_stamp(out.header.stamp, sample.stamp_ns)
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
    set_stamp(out.header.stamp, sample.stamp_ns)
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
    set_stamp(out.header.stamp, stamp_ns)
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
