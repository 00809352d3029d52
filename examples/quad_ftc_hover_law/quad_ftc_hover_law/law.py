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
class Loop:
    """One PD loop: demand = kp * error - kd * rate."""

    kp: float = 1.0     # [1/s^2]
    kd: float = 1.0     # [1/s]

    def validate(self) -> tuple[str, str] | None:
        """(key, reason) of the first bad value, or None: quad_ftc_ros reports it in one line."""
        if not self.kp > 0.0:
            return 'kp', f'must be > 0, got {self.kp!r}'
        return None if self.kd > 0.0 else ('kd', f'must be > 0, got {self.kd!r}')


@dataclasses.dataclass(frozen=True)
class CascadedPdParams:
    """The gains of each loop (nested: ``{xy: {kp: 0.8}}`` in a scenario, ``cascaded_pd.xy.kp``
    as a ROS parameter) and the tilt limit [rad]."""

    xy: Loop = Loop(kp=0.8, kd=1.4)
    z: Loop = Loop(kp=4.0, kd=3.0)
    attitude: Loop = Loop(kp=60.0, kd=12.0)
    yaw: Loop = Loop(kp=8.0, kd=4.0)
    max_tilt: float = 0.4

    def validate(self) -> tuple[str, str] | None:
        """The nested loops validate themselves; the tilt limit is checked here."""
        return None if 0.0 < self.max_tilt < 1.5 else ('max_tilt', 'must be in (0, 1.5) rad')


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
        ax = p.xy.kp * (reference.x - x) - p.xy.kd * vx      # wanted accelerations [m/s^2]
        ay = p.xy.kp * (reference.y - y) - p.xy.kd * vy
        az = p.z.kp * (reference.z - z) - p.z.kd * vz
        cy, sy = math.cos(yaw), math.sin(yaw)
        pitch_d = (ax * cy + ay * sy) / v.gravity            # small-angle inversion of eq. 1
        roll_d = (ax * sy - ay * cy) / v.gravity
        tilt = math.hypot(roll_d, pitch_d)
        if tilt > p.max_tilt:
            roll_d, pitch_d = roll_d * p.max_tilt / tilt, pitch_d * p.max_tilt / tilt
        u1 = v.mass * (v.gravity + az) / max(math.cos(roll) * math.cos(pitch), 0.5)
        att = p.attitude
        u2 = v.inertia_x / v.arm_length * (att.kp * (roll_d - roll) - att.kd * droll)
        u3 = v.inertia_y / v.arm_length * (att.kp * (pitch_d - pitch) - att.kd * dpitch)
        yaw_error = (reference.yaw - yaw + math.pi) % (2.0 * math.pi) - math.pi
        u4 = v.inertia_z * (p.yaw.kp * yaw_error - p.yaw.kd * dyaw)
        return np.array([u1, u2, u3, u4])     # or a LawOutput, to add telemetry
