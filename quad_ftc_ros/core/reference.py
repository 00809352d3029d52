"""The setpoint every control law tracks: position in ``world`` and yaw."""

from __future__ import annotations

import dataclasses

import numpy as np

from quad_ftc_ros.core.params import param


@dataclasses.dataclass(frozen=True)
class Reference:
    """Setpoint: position [m] in the world frame and yaw [rad].

    In a batch each field may be a (B,) array, one setpoint per vehicle.
    """

    x: float = param(0.0, 'setpoint x in world (ENU) [m]')
    y: float = param(0.0, 'setpoint y in world (ENU) [m]')
    z: float = param(0.0, 'setpoint z in world (ENU), up [m]')
    yaw: float = param(0.0, 'setpoint yaw about z [rad]')

    def validate(self) -> tuple[str, str] | None:
        """Every value is acceptable once finite (checked on loading)."""
        return None

    def as_array(self) -> np.ndarray:
        """(x, y, z, yaw)."""
        return np.array([self.x, self.y, self.z, self.yaw])
