"""cascaded_pd: a PD position loop giving attitude setpoints to a PD attitude loop.

The smallest useful law for quad_ftc_ros: parameters in a frozen dataclass, efforts U1..U4
from (stamp, state, reference), nothing else. The package registers it under the entry-point
group ``quad_ftc_ros.controllers`` (pyproject.toml), so ``controller: cascaded_pd`` in a
scenario, or ``--controller cascaded_pd``, runs it in process, in the ROS graph and in sweeps.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class CascadedPdParams:
    """Gains [1/s^2, 1/s] of each loop and the tilt limit [rad]."""

    kp_xy: float = 0.8
    kd_xy: float = 1.4
    kp_z: float = 4.0
    kd_z: float = 3.0
    kp_att: float = 60.0
    kd_att: float = 12.0
    kp_yaw: float = 8.0
    kd_yaw: float = 4.0
    max_tilt: float = 0.4

    def validate(self) -> tuple[str, str] | None:
        """(key, reason) of the first bad value, or None: quad_ftc_ros reports it in one line."""
        for field in dataclasses.fields(self):
            if not getattr(self, field.name) > 0.0:
                return field.name, f'must be > 0, got {getattr(self, field.name)!r}'
        return None


class CascadedPd:
    """The factory quad_ftc_ros calls: ``CascadedPd(vehicle, params, control_rate=, xp=)``."""

    Params = CascadedPdParams          # quad_ftc_ros validates scenario params against it

    def __init__(self, vehicle, params: CascadedPdParams, *, control_rate: float, xp=None):
        self.vehicle, self.params = vehicle, params

    def reset(self) -> None:
        """Nothing to forget: the law has no memory."""

    def update(self, stamp_ns, state, reference, inputs):
        """U1 [N], U2 [N], U3 [N], U4 [N m] for the (maybe delayed) 12-state feedback."""
        v, p = self.vehicle, self.params
        x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw = map(float, state)
        ax = p.kp_xy * (reference.x - x) - p.kd_xy * vx      # wanted accelerations [m/s^2]
        ay = p.kp_xy * (reference.y - y) - p.kd_xy * vy
        az = p.kp_z * (reference.z - z) - p.kd_z * vz
        cy, sy = math.cos(yaw), math.sin(yaw)
        pitch_d = (ax * cy + ay * sy) / v.gravity            # small-angle inversion of eq. 1
        roll_d = (ax * sy - ay * cy) / v.gravity
        tilt = math.hypot(roll_d, pitch_d)
        if tilt > p.max_tilt:
            roll_d, pitch_d = roll_d * p.max_tilt / tilt, pitch_d * p.max_tilt / tilt
        u1 = v.mass * (v.gravity + az) / max(math.cos(roll) * math.cos(pitch), 0.5)
        u2 = v.inertia_x / v.arm_length * (p.kp_att * (roll_d - roll) - p.kd_att * droll)
        u3 = v.inertia_y / v.arm_length * (p.kp_att * (pitch_d - pitch) - p.kd_att * dpitch)
        yaw_error = (reference.yaw - yaw + math.pi) % (2.0 * math.pi) - math.pi
        u4 = v.inertia_z * (p.kp_yaw * yaw_error - p.kd_yaw * dyaw)
        return np.array([u1, u2, u3, u4])     # or a LawOutput, to add telemetry
