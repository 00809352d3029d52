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
from quad_ftc_ros.core.xp import SCALAR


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


def sign(value, xp=SCALAR):
    """Eq. 10: sign with sign(0) = 0."""
    return xp.sign(value)


def sat(value, xp=SCALAR):
    """Eq. 11 with the argument already divided by rho: value clipped to [-1, 1]."""
    return xp.clip(value, -1.0, 1.0)


class _Channel:
    """One integral sliding surface and its anti-windup integral."""

    def __init__(self, gains: ChannelGains, switching: str, xp) -> None:
        self.xp = xp
        self.gains = gains
        self.switching = switching
        self.integral = 0.0

    def update(self, error, error_rate, dt: float) -> tuple:
        """Return (S, v) where v = lam de + ki e + K sat(S/rho) is the demanded acceleration."""
        g, xp = self.gains, self.xp
        surface = error_rate + g.lam * error + g.ki * self.integral
        self.integral = xp.where(
            xp.abs(surface) < g.boundary,
            xp.clip(self.integral + error * dt, -g.integral_limit, g.integral_limit),
            self.integral)
        reach = (sat if self.switching == 'sat' else sign)(surface / g.boundary, xp)
        demand = g.lam * error_rate + g.ki * error + g.switch_gain * reach
        return surface, demand


class SlidingModeController:
    """update(dt, x_measured, reference) -> ControlOutput, with U mapped to thrusts (eq. 13).

    With ``xp=BATCH`` one controller runs B vehicles: the state is (12, B), the reference holds
    (B,) arrays or floats, and every output gains a last axis of B.
    """

    def __init__(self, vehicle: VehicleParams, params: ControllerParams, xp=SCALAR) -> None:
        self.vehicle = vehicle
        self.params = params
        self.xp = xp
        self.channels = {name: _Channel(params.channel(name), params.switching, xp)
                         for name in CHANNELS}
        self.last_thrusts = np.full(4, vehicle.hover_thrust)   # Omega_i = sqrt(F_i / b)

    def retune(self, params: ControllerParams) -> None:
        """New gains from the next update on; the integrals carry over."""
        self.params = params
        for name, channel in self.channels.items():
            channel.gains = params.channel(name)
            channel.switching = params.switching

    def reset(self) -> None:
        """Forget integrals and the last command."""
        for channel in self.channels.values():
            channel.integral = 0.0
        self.last_thrusts = np.full(4, self.vehicle.hover_thrust)

    def update(self, dt: float, state: np.ndarray, reference: Reference) -> ControlOutput:
        """One control step from the measured (possibly delayed) state."""
        v, p, xp = self.vehicle, self.params, self.xp
        ch = self.channels
        state = xp.unstack(state)
        roll, pitch, yaw = state[ROLL], state[PITCH], state[YAW]
        droll, dpitch, dyaw = state[ROLL_RATE], state[PITCH_RATE], state[YAW_RATE]

        # Altitude, eq. 9 corrected: U1 = m/(c_roll c_pitch) [g + lam de + K sat + ki e].
        s_z, accel_z = ch['z'].update(reference.z - state[Z], -state[VZ], dt)
        tilt_cos = xp.maximum(xp.cos(roll) * xp.cos(pitch), math.cos(p.max_tilt))
        u1 = xp.clip(v.mass * (v.gravity + accel_z) / tilt_cos, 0.0, 4.0 * v.max_thrust)

        # Position, eq. 12: U_x, U_y are the required horizontal components of the thrust axis.
        s_x, accel_x = ch['x'].update(reference.x - state[X], -state[VX], dt)
        s_y, accel_y = ch['y'].update(reference.y - state[Y], -state[VY], dt)
        thrust = xp.maximum(u1, 1e-9)
        ux, uy = v.mass * accel_x / thrust, v.mass * accel_y / thrust
        limit = math.sin(p.max_tilt)
        norm = xp.hypot(ux, uy)
        over = norm > limit
        norm = xp.maximum(norm, limit)
        ux, uy = xp.where(over, ux * limit / norm, ux), xp.where(over, uy * limit / norm, uy)
        cy, sy = xp.cos(yaw), xp.sin(yaw)
        roll_d = xp.asin(xp.clip(ux * sy - uy * cy, -1.0, 1.0))
        pitch_d = xp.asin(xp.clip((ux * cy + uy * sy) / xp.cos(roll_d), -1.0, 1.0))

        # Attitude, eq. 12 corrected: cancel the cross-coupling, impose dS = -K sat(S/rho).
        omega = residual_rotor_speed(self.last_thrusts, v, xp)
        ix, iy, iz, jr = v.inertia_x, v.inertia_y, v.inertia_z, v.rotor_inertia
        s_roll, accel_roll = ch['roll'].update(roll_d - roll, -droll, dt)
        s_pitch, accel_pitch = ch['pitch'].update(pitch_d - pitch, -dpitch, dt)
        s_yaw, accel_yaw = ch['yaw'].update(_wrap(reference.yaw - yaw), -dyaw, dt)
        u2 = (-(iy - iz) * dpitch * dyaw + jr * omega * dpitch + ix * accel_roll) / v.arm_length
        u3 = (-(iz - ix) * droll * dyaw - jr * omega * droll + iy * accel_pitch) / v.arm_length
        u4 = -(ix - iy) * droll * dpitch + iz * accel_yaw

        efforts = xp.stack([u1, u2, u3, u4])
        mixed = mix(efforts, v, xp)
        self.last_thrusts = mixed.thrusts
        surfaces = xp.stack([s_x, s_y, s_z, s_roll, s_pitch, s_yaw])   # CHANNELS order
        return ControlOutput(efforts, mixed, surfaces, xp.stack([roll_d, pitch_d]))


def _wrap(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
