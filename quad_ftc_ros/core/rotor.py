"""Rotor actuation: thrust limits always, and the optional DC-motor model of eq. 3-4."""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.core.vehicle import RotorParams, VehicleParams


def limit_thrusts(thrusts: np.ndarray, vehicle: VehicleParams) -> np.ndarray:
    """Clip thrusts to what a rotor can produce, [0, F_max]: a rotor cannot pull downwards."""
    return np.clip(thrusts, 0.0, vehicle.max_thrust)


class MotorModel:
    """Four DC motors, J dw/dt = -(k_m^2/R) w - d w^2 + (k_m/R) u (eq. 4).

    The drive voltage u is the steady-state voltage of the commanded speed sqrt(F/b), so a
    motor settles on the commanded thrust with the lag of its own dynamics.
    """

    def __init__(self, rotor: RotorParams, vehicle: VehicleParams) -> None:
        self.rotor = rotor
        self.vehicle = vehicle
        hover_speed = np.sqrt(vehicle.hover_thrust / vehicle.thrust_coeff)
        self.speeds = np.full(4, hover_speed)

    def voltage(self, thrusts: np.ndarray) -> np.ndarray:
        """Drive voltage [V] that holds each commanded thrust in steady state."""
        target = np.sqrt(np.maximum(thrusts, 0.0) / self.vehicle.thrust_coeff)
        km, res = self.rotor.torque_constant, self.rotor.resistance
        return res / km * (km * km / res * target + self.vehicle.drag_coeff * target ** 2)

    def speed_derivative(self, speeds: np.ndarray, voltage: np.ndarray) -> np.ndarray:
        """d(omega)/dt of each motor [rad/s^2]."""
        km, res = self.rotor.torque_constant, self.rotor.resistance
        return (-(km * km / res) * speeds - self.vehicle.drag_coeff * speeds ** 2
                + km / res * voltage) / self.rotor.motor_inertia

    def thrusts(self, speeds: np.ndarray) -> np.ndarray:
        """Thrust produced at the given speeds, limited to [0, F_max]."""
        return limit_thrusts(self.vehicle.thrust_coeff * speeds ** 2, self.vehicle)
