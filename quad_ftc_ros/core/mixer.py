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

import numpy as np

from quad_ftc_ros.core.params import VehicleParams


@dataclasses.dataclass(frozen=True)
class MixResult:
    """Thrusts chosen by the mixer and how far each part of U was honoured."""

    thrusts: np.ndarray      # F1..F4 [N], always within [0, F_max]
    yaw_scale: float         # 1 = full U4 kept
    attitude_scale: float    # 1 = full U2, U3 kept
    thrust_shift: float      # U1 actually used minus U1 asked [N]

    @property
    def saturated(self) -> bool:
        """True when any part of U had to give way."""
        return self.yaw_scale < 1.0 or self.attitude_scale < 1.0 or self.thrust_shift != 0.0


def mixing_matrix(vehicle: VehicleParams) -> np.ndarray:
    """M such that F = M @ U is the exact inverse of the eq. 2 allocation."""
    yaw = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff)
    return np.array([
        [0.25, 0.0, -0.5, -yaw],
        [0.25, -0.5, 0.0, yaw],
        [0.25, 0.0, 0.5, -yaw],
        [0.25, 0.5, 0.0, yaw],
    ])


def _largest_feasible_scale(base: np.ndarray, part: np.ndarray, upper: float) -> float:
    """Largest s in [0, 1] with 0 <= base + s*part <= upper, given base itself is feasible."""
    scale = 1.0
    for b, p in zip(base, part):
        if p > 0.0 and b + p > upper:
            scale = min(scale, (upper - b) / p)
        elif p < 0.0 and b + p < 0.0:
            scale = min(scale, -b / p)
    return max(0.0, scale)


def mix(efforts: np.ndarray, vehicle: VehicleParams) -> MixResult:
    """Rotor thrusts for the efforts U1..U4 under the saturation policy of this module."""
    upper = vehicle.max_thrust
    u1, u2, u3, u4 = (float(u) for u in efforts)
    # The columns of mixing_matrix(), written out: this runs once per control step.
    attitude = [-0.5 * u3, -0.5 * u2, 0.5 * u3, 0.5 * u2]
    yaw_part = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff) * u4
    yaw = [-yaw_part, yaw_part, -yaw_part, yaw_part]
    exact = [a + u1 / 4.0 + y for a, y in zip(attitude, yaw)]
    if min(exact) >= 0.0 and max(exact) <= upper:
        return MixResult(np.array(exact), 1.0, 1.0, 0.0)
    low, high = min(attitude), max(attitude)
    attitude_scale = 1.0
    if high - low > upper:
        attitude_scale = upper / (high - low)
        attitude = [a * attitude_scale for a in attitude]
        low, high = low * attitude_scale, high * attitude_scale
    per_rotor = min(upper - high, max(-low, u1 / 4.0))
    thrust_shift = 4.0 * per_rotor - u1
    base = [a + per_rotor for a in attitude]
    yaw_scale = _largest_feasible_scale(base, yaw, upper)
    thrusts = np.array([min(upper, max(0.0, b + yaw_scale * y)) for b, y in zip(base, yaw)])
    return MixResult(thrusts, yaw_scale, attitude_scale, thrust_shift)
