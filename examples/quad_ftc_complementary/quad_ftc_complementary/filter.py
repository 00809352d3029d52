"""complementary: a complementary filter of the rig's IMU and motion capture.

A baseline state estimator for quad_ftc_ros, small enough to read in one sitting. Between
poses it dead-reckons on the IMU: the gyro turns the attitude, the accelerometer's specific
force (rotated to the world, gravity added back) drives the velocity and the position. Each
pose corrects the estimate by the difference between the pose and what the filter held at the
pose's own stamp (poses arrive late: the motion capture's latency): the attitude difference
turns the attitude and trims the gyro bias (a second-order loop, ``attitude_bandwidth``); the
position difference moves the position, the velocity and the accelerometer's bias (a third-
order loop, ``position_bandwidth``; the bias held in the world frame, right while the vehicle
stays near level). No covariance is propagated: the stated sigma is a
constant per state, grown with the time since the last pose, so that the controller flies
its fallback when the poses stop for long (its ``fallback.max_position_std``).

The package registers it under the entry-point group ``quad_ftc_ros.state_estimators``
(pyproject.toml), so ``state_estimator: complementary`` in a scenario with the sensor suite,
or ``--state-estimator complementary``, runs it.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np
from scipy.spatial.transform import Rotation

from quad_ftc_ros.api import (
    body_rates_to_euler_rates,
    quaternion_to_euler,
    rotation_matrix,
    StateEstimate,
)

NS = 1e-9          # [s] per ns


def exp_so3(w) -> np.ndarray:
    """The rotation matrix of the rotation vector ``w`` [rad]."""
    return Rotation.from_rotvec(w).as_matrix()


def log_so3(r: np.ndarray) -> np.ndarray:
    """The rotation vector [rad] of the rotation matrix ``r``."""
    return Rotation.from_matrix(r).as_rotvec()


@dataclasses.dataclass(frozen=True)
class ComplementaryParams:
    """How fast the poses correct the dead reckoning, and the stated sigmas (SI units)."""

    position_bandwidth: float = 4.0    # [1/s] of the position loop (its three poles)
    attitude_bandwidth: float = 3.0    # [1/s] of the attitude loop (its two poles)
    position_std: float = 0.003    # [m] stated while the poses come ...
    velocity_std: float = 0.02     # [m/s]
    attitude_std: float = 0.005    # [rad]
    rate_std: float = 0.01         # [rad/s]
    lost_accel: float = 5.0        # [m/s^2] ... then grown by what this may do since the last
    mocap_timeout: float = 0.1     # [s] without a pose: the warning mocap_lost
    history: float = 0.2           # [s] of IMU steps kept to meet a late pose

    def validate(self) -> tuple[str, str] | None:
        """(key, reason) of the first bad value, or None: quad_ftc_ros says it in one line."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (math.isfinite(value) and value > 0.0):
                return field.name, f'must be > 0, got {value!r}'
        return None


class Complementary:
    """The factory quad_ftc_ros calls:
    ``Complementary(vehicle, params, control_rate=, initial_state=)``."""

    Params = ComplementaryParams

    def __init__(self, vehicle, params: ComplementaryParams, *, control_rate: float,
                 initial_state):
        self.gravity, self.params = vehicle.gravity, params
        self.prior = np.asarray(initial_state, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Back to the prior (the scenario's initial state), at rest."""
        s = self.prior
        self.p, self.v = s[[0, 2, 4]].copy(), s[[1, 3, 5]].copy()
        self.r = np.array(rotation_matrix(s[6], s[8], s[10]))
        self.bias, self.gyro = np.zeros(3), None
        self.drift = np.zeros(3)       # [m/s^2] world-frame accelerometer error (its bias)
        self.stamp = self.pose_stamp = None
        self.past = collections.deque()      # (stamp, position, rotation) after each IMU step

    def _imu(self, sample) -> None:
        if self.stamp is not None and sample.stamp_ns > self.stamp:
            dt = (sample.stamp_ns - self.stamp) * NS
            accel = (self.r @ np.asarray(sample.accel) - np.array([0.0, 0.0, self.gravity])
                     - self.drift)
            self.p = self.p + self.v * dt + 0.5 * accel * dt * dt
            self.v = self.v + accel * dt
            self.r = self.r @ exp_so3((np.asarray(sample.gyro) - self.bias) * dt)
        self.stamp, self.gyro = sample.stamp_ns, np.asarray(sample.gyro)
        self.past.append((self.stamp, self.p, self.r))
        while self.past and self.past[0][0] < self.stamp - self.params.history / NS:
            self.past.popleft()

    def _pose(self, pose) -> None:
        """Pull the estimate toward a pose, by its difference from what was held at its stamp."""
        then = [entry for entry in self.past if entry[0] <= pose.stamp_ns]
        _, p_then, r_then = then[-1] if then else (None, self.p, self.r)
        prm = self.params
        # the per-second gains act over the time this pose stands for (its period)
        period = (0.0 if self.pose_stamp is None
                  else min((pose.stamp_ns - self.pose_stamp) * NS, prm.mocap_timeout))
        r_pose = np.array(rotation_matrix(*quaternion_to_euler(pose.quaternion)))
        turn = log_so3(r_then.T @ r_pose)                 # body-frame attitude difference
        # the loops' gains put their poles at -bandwidth (2 and 3 alike)
        w, u = prm.attitude_bandwidth, prm.position_bandwidth
        self.r = self.r @ exp_so3(min(2.0 * w * period, 1.0) * turn)
        self.bias = self.bias - w * w * period * turn
        difference = np.asarray(pose.position) - p_then
        self.p = self.p + min(3.0 * u * period, 1.0) * difference
        self.v = self.v + 3.0 * u * u * period * difference
        self.drift = self.drift - u ** 3 * period * difference
        self.pose_stamp = pose.stamp_ns

    def update(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        for sample in imu:
            self._imu(sample)
        for pose in mocap:
            self._pose(pose)
        prm = self.params
        since = (stamp_ns - (self.pose_stamp if self.pose_stamp is not None else stamp_ns)) * NS
        roll, pitch, yaw = _euler(self.r)
        rates = (body_rates_to_euler_rates(roll, pitch, tuple(self.gyro - self.bias))
                 if self.gyro is not None else self.prior[[7, 9, 11]])
        state = np.array([self.p[0], self.v[0], self.p[1], self.v[1], self.p[2], self.v[2],
                          roll, rates[0], pitch, rates[1], yaw, rates[2]])
        grown = 0.5 * prm.lost_accel * since ** 2
        std = np.array([prm.position_std + grown, prm.velocity_std + prm.lost_accel * since] * 3
                       + [prm.attitude_std, prm.rate_std] * 3)
        warnings = ('mocap_lost',) if since > prm.mocap_timeout else ()
        return StateEstimate(state, std, warnings)


def _euler(r: np.ndarray) -> tuple[float, float, float]:
    """Z-Y-X Euler angles of a body-to-world rotation matrix."""
    return (math.atan2(r[2, 1], r[2, 2]), math.asin(max(-1.0, min(1.0, -r[2, 0]))),
            math.atan2(r[1, 0], r[0, 0]))
