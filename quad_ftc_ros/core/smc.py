"""Fault-tolerant sliding mode controller (eq. 7-12 as PAPER_NOTES resolves them).

Each channel c in (x, y, z, roll, pitch, yaw) has the integral sliding surface
S_c = de_c + lam_c e_c + ki_c int(e_c), e = reference - measured, and the reaching law
K_c sat(S_c / rho_c). Altitude gives U1 (eq. 9, corrected); x and y give U_x, U_y (eq. 12),
which become the roll and pitch setpoints by the standard inversion with a tilt limit;
roll, pitch and yaw give U2, U3, U4 (eq. 12, corrected) with the cross-coupling cancelled.
Setpoint derivatives (dd x_d, d phi_d, dd phi_d, ...) are taken as zero: the references are
steps and the attitude setpoints are not differentiated, which keeps measurement noise and
delays out of the feed-forward.

Anti-windup: a channel's integral runs only while |S| < rho (inside the boundary layer) and is
clamped to +-integral_limit, so a 10 m step, during which |S| is large, winds nothing up.
The controller is passive: it is never told of a fault.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_ftc_ros.core.mixer import mix, MixResult
from quad_ftc_ros.core.model import (PITCH, PITCH_RATE, residual_rotor_speed, ROLL, ROLL_RATE,
                                     VX, VY, VZ, X, Y, YAW, YAW_RATE, Z)
from quad_ftc_ros.core.params import CHANNELS, ChannelGains, ControllerParams, VehicleParams


@dataclasses.dataclass(frozen=True)
class Reference:
    """Setpoint: position [m] in the world frame and yaw [rad]."""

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


@dataclasses.dataclass(frozen=True)
class ControlOutput:
    """What one controller update produced."""

    efforts: np.ndarray    # U1 [N], U2 [N], U3 [N], U4 [N m] as asked (before the mixer)
    mix: MixResult         # thrusts F1..F4 [N] and how the mixer honoured U
    surfaces: np.ndarray   # S for CHANNELS, in their order
    attitude_setpoint: np.ndarray  # roll_d, pitch_d [rad]

    @property
    def thrusts(self) -> np.ndarray:
        """Commanded rotor thrusts F1..F4 [N]."""
        return self.mix.thrusts


def sign(value: float) -> float:
    """Eq. 10: sign with sign(0) = 0."""
    return (value > 0.0) - (value < 0.0)


def sat(value: float) -> float:
    """Eq. 11 with the argument already divided by rho: value clipped to [-1, 1]."""
    return min(1.0, max(-1.0, value))


class _Channel:
    """One integral sliding surface and its anti-windup integral."""

    def __init__(self, gains: ChannelGains, switching: str) -> None:
        self.gains = gains
        self.reach = sat if switching == 'sat' else sign
        self.integral = 0.0

    def update(self, error: float, error_rate: float, dt: float) -> tuple[float, float]:
        """Return (S, v) where v = lam de + ki e + K sat(S/rho) is the demanded acceleration."""
        g = self.gains
        surface = error_rate + g.lam * error + g.ki * self.integral
        if abs(surface) < g.boundary:
            self.integral = min(g.integral_limit,
                                max(-g.integral_limit, self.integral + error * dt))
        demand = g.lam * error_rate + g.ki * error + g.switch_gain * self.reach(
            surface / g.boundary)
        return surface, demand


class SlidingModeController:
    """update(dt, x_measured, reference) -> ControlOutput, with U mapped to thrusts (eq. 13)."""

    def __init__(self, vehicle: VehicleParams, params: ControllerParams) -> None:
        self.vehicle = vehicle
        self.params = params
        self.channels = {name: _Channel(params.channel(name), params.switching)
                         for name in CHANNELS}
        hover = np.full(4, vehicle.hover_thrust)
        self.last_thrusts = hover   # for the gyroscopic term, Omega_i = sqrt(F_i / b)

    def retune(self, params: ControllerParams) -> None:
        """New gains from the next update on; the integrals carry over."""
        self.params = params
        for name, channel in self.channels.items():
            channel.gains = params.channel(name)
            channel.reach = sat if params.switching == 'sat' else sign

    def reset(self) -> None:
        """Forget integrals and the last command."""
        for channel in self.channels.values():
            channel.integral = 0.0
        self.last_thrusts = np.full(4, self.vehicle.hover_thrust)

    def update(self, dt: float, state: np.ndarray, reference: Reference) -> ControlOutput:
        """One control step from the measured (possibly delayed) state."""
        v, p = self.vehicle, self.params
        ch = self.channels
        state = state.tolist()
        roll, pitch, yaw = state[ROLL], state[PITCH], state[YAW]
        droll, dpitch, dyaw = state[ROLL_RATE], state[PITCH_RATE], state[YAW_RATE]
        s = np.empty(len(CHANNELS))

        # Altitude, eq. 9 corrected: U1 = m/(c_roll c_pitch) [g + lam de + K sat + ki e].
        s[2], accel_z = ch['z'].update(reference.z - state[Z], -state[VZ], dt)
        tilt_cos = max(math.cos(roll) * math.cos(pitch), math.cos(p.max_tilt))
        u1 = v.mass * (v.gravity + accel_z) / tilt_cos
        u1 = min(4.0 * v.max_thrust, max(0.0, u1))

        # Position, eq. 12: U_x, U_y are the required horizontal components of the thrust axis.
        s[0], accel_x = ch['x'].update(reference.x - state[X], -state[VX], dt)
        s[1], accel_y = ch['y'].update(reference.y - state[Y], -state[VY], dt)
        thrust = max(u1, 1e-9)
        ux, uy = v.mass * accel_x / thrust, v.mass * accel_y / thrust
        norm = math.hypot(ux, uy)
        limit = math.sin(p.max_tilt)
        if norm > limit:
            ux, uy = ux * limit / norm, uy * limit / norm
        cy, sy = math.cos(yaw), math.sin(yaw)
        roll_d = math.asin(_unit_clip(ux * sy - uy * cy))
        pitch_d = math.asin(_unit_clip((ux * cy + uy * sy) / math.cos(roll_d)))

        # Attitude, eq. 12 corrected: cancel the cross-coupling, impose dS = -K sat(S/rho).
        omega = residual_rotor_speed(self.last_thrusts, v)
        ix, iy, iz, jr = v.inertia_x, v.inertia_y, v.inertia_z, v.rotor_inertia
        s[3], accel_roll = ch['roll'].update(roll_d - roll, -droll, dt)
        s[4], accel_pitch = ch['pitch'].update(pitch_d - pitch, -dpitch, dt)
        s[5], accel_yaw = ch['yaw'].update(_wrap(reference.yaw - yaw), -dyaw, dt)
        u2 = (-(iy - iz) * dpitch * dyaw + jr * omega * dpitch + ix * accel_roll) / v.arm_length
        u3 = (-(iz - ix) * droll * dyaw - jr * omega * droll + iy * accel_pitch) / v.arm_length
        u4 = -(ix - iy) * droll * dpitch + iz * accel_yaw

        efforts = np.array([u1, u2, u3, u4])
        mixed = mix(efforts, v)
        self.last_thrusts = mixed.thrusts
        return ControlOutput(efforts, mixed, s, np.array([roll_d, pitch_d]))


def _wrap(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _unit_clip(value: float) -> float:
    return min(1.0, max(-1.0, value))
