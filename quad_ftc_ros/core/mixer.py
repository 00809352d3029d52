"""Eq. 13 as PAPER_NOTES resolves it: rotor thrusts from U1..U4, the exact inverse of eq. 2.

Saturation policy, when the exact inverse asks a rotor for less than 0 or more than F_max:

1. yaw gives way first: the U4 part is scaled down until every rotor is within limits;
2. then the collective thrust: U1 is moved (up or down) as little as keeps roll and pitch
   feasible, because losing attitude authority loses the vehicle while a brief loss of
   altitude is recovered by the altitude loop;
3. roll and pitch are scaled down together only when their own spread exceeds F_max.

Rationale: under a loss-of-effectiveness fault the controller asks the weak rotor for more,
and this ordering keeps the vehicle upright for as long as physics allows.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from quad_ftc_ros.core.params import VehicleParams
from quad_ftc_ros.core.xp import SCALAR


@dataclasses.dataclass(frozen=True)
class MixResult:
    """Thrusts chosen by the mixer and how far each part of U was honoured.

    One vehicle: thrusts (4,) and floats; a batch: thrusts (4, B) and (B,) arrays (or 1.0 and
    0.0 when no vehicle of the batch saturated).
    """

    thrusts: np.ndarray      # F1..F4 [N], always within [0, F_max]
    yaw_scale: float         # 1 = full U4 kept
    attitude_scale: float    # 1 = full U2, U3 kept
    thrust_shift: float      # U1 actually used minus U1 asked [N]

    @property
    def saturated(self):
        """True when any part of U had to give way (per vehicle in a batch)."""
        return (self.yaw_scale < 1.0) | (self.attitude_scale < 1.0) | (self.thrust_shift != 0.0)


def mixing_matrix(vehicle: VehicleParams) -> np.ndarray:
    """M such that F = M @ U is the exact inverse of the eq. 2 allocation."""
    yaw = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff)
    return np.array([
        [0.25, 0.0, -0.5, -yaw],
        [0.25, -0.5, 0.0, yaw],
        [0.25, 0.0, 0.5, -yaw],
        [0.25, 0.5, 0.0, yaw],
    ])


def _largest_feasible_scale(base: list, part: list, upper: float, xp):
    """Largest s in [0, 1] with 0 <= base + s*part <= upper, given base itself is feasible."""
    scale = 1.0
    for b, p in zip(base, part):
        divisor = xp.where(p == 0.0, 1.0, p)
        limit = xp.where((p > 0.0) & (b + p > upper), (upper - b) / divisor,
                         xp.where((p < 0.0) & (b + p < 0.0), -b / divisor, 1.0))
        scale = xp.minimum(scale, limit)
    return xp.maximum(0.0, scale)


def mix(efforts, vehicle: VehicleParams, xp=SCALAR) -> MixResult:
    """Rotor thrusts for the efforts U1..U4 under the saturation policy of this module."""
    upper = vehicle.max_thrust
    u1, u2, u3, u4 = xp.unstack(efforts)
    # The columns of mixing_matrix(), written out: this runs once per control step.
    attitude = [-0.5 * u3, -0.5 * u2, 0.5 * u3, 0.5 * u2]
    yaw_part = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff) * u4
    yaw = [-yaw_part, yaw_part, -yaw_part, yaw_part]
    exact = [a + u1 / 4.0 + y for a, y in zip(attitude, yaw)]
    feasible = (functools.reduce(xp.minimum, exact) >= 0.0) & (
        functools.reduce(xp.maximum, exact) <= upper)
    if xp.all(feasible):
        return MixResult(xp.stack(exact), 1.0, 1.0, 0.0)
    low, high = functools.reduce(xp.minimum, attitude), functools.reduce(xp.maximum, attitude)
    # Scale roll and pitch only when their own spread exceeds F_max (the scale is 1.0 else).
    attitude_scale = upper / xp.maximum(high - low, upper)
    attitude = [a * attitude_scale for a in attitude]
    low, high = low * attitude_scale, high * attitude_scale
    per_rotor = xp.minimum(upper - high, xp.maximum(-low, u1 / 4.0))
    thrust_shift = 4.0 * per_rotor - u1
    base = [a + per_rotor for a in attitude]
    yaw_scale = _largest_feasible_scale(base, yaw, upper, xp)
    thrusts = [xp.where(feasible, e, xp.clip(b + yaw_scale * y, 0.0, upper))
               for e, b, y in zip(exact, base, yaw)]
    return MixResult(xp.stack(thrusts), xp.where(feasible, 1.0, yaw_scale),
                     xp.where(feasible, 1.0, attitude_scale),
                     xp.where(feasible, 0.0, thrust_shift))
