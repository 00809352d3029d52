"""The setpoint every control law tracks: position in ``world`` and yaw."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Reference:
    """Setpoint: position [m] in the world frame and yaw [rad].

    In a batch each field may be a (B,) array, one setpoint per vehicle.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    yaw: float = 0.0

    def validate(self) -> tuple[str, str] | None:
        """Every value is acceptable once finite (checked on loading)."""
        return None

    def as_array(self) -> np.ndarray:
        """(x, y, z, yaw)."""
        return np.array([self.x, self.y, self.z, self.yaw])
