"""ftsmc: the paper's fault-tolerant sliding mode controller (eq. 7-12, as docs/PAPER.md has
them).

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
The controller is passive: it is never told of a fault. The mixer (eq. 13) is the host's; the
last thrusts it commanded give the rotor speeds of the gyroscopic term.
"""

from __future__ import annotations

import dataclasses
import math

from quad_ftc_ros.core.controllers.base import LawInputs, LawOutput
from quad_ftc_ros.core.model import (
    PITCH,
    PITCH_RATE,
    residual_rotor_speed,
    ROLL,
    ROLL_RATE,
    VX,
    VY,
    VZ,
    X,
    Y,
    YAW,
    YAW_RATE,
    Z,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.core.xp import SCALAR

CHANNELS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')


@dataclasses.dataclass(frozen=True)
class ChannelGains:
    """Gains of one integral sliding surface S = de + lam*e + ki*int(e) (eq. 7).

    ``switch_gain`` is K of K*sat(S/rho); ``boundary`` is rho, in the units of S. The integral
    only runs while |S| < rho and is clamped to +-``integral_limit`` (anti-windup).
    """

    lam: float = param(1.0, 'surface slope lambda [1/s]', low=0.0)
    ki: float = param(0.0, 'integral gain k_i [1/s^2]', low=0.0)
    switch_gain: float = param(1.0, 'reaching gain K [m/s^2 or rad/s^2]', low=0.0)
    boundary: float = param(1.0, 'boundary layer rho, > 0 [m/s or rad/s]', low=0.0)
    integral_limit: float = param(1.0, 'clamp of the integral of e [m s or rad s]', low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('lam', 'ki', 'switch_gain', 'integral_limit'):
            if getattr(self, name) < 0.0:
                return name, f'must be >= 0, got {getattr(self, name)!r}'
        if not self.boundary > 0.0:
            return 'boundary', f'must be > 0, got {self.boundary!r}'
        return None


@dataclasses.dataclass(frozen=True)
class FtSmcParams:
    """FT-SMC configuration: one ChannelGains per channel plus the attitude-setpoint limits.

    Defaults: ``msg_configs/controllers/ftsmc.yaml``.
    """

    x: ChannelGains = ChannelGains()
    y: ChannelGains = ChannelGains()
    z: ChannelGains = ChannelGains()
    roll: ChannelGains = ChannelGains()
    pitch: ChannelGains = ChannelGains()
    yaw: ChannelGains = ChannelGains()
    max_tilt: float = param(0.4363, 'limit on the commanded tilt [rad]', low=0.0,
                            high=math.pi / 2)
    switching: str = param('sat', "reaching law: 'sat' (boundary layer, eq. 11) or 'sign' "
                           '(eq. 10)')

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        if not 0.0 < self.max_tilt < math.pi / 2:
            return 'max_tilt', f'must be in (0, pi/2) rad, got {self.max_tilt!r}'
        if self.switching not in ('sat', 'sign'):
            return 'switching', f"must be 'sat' or 'sign', got {self.switching!r}"
        return None

    def channel(self, name: str) -> ChannelGains:
        """Return the gains of channel ``name`` (one of CHANNELS)."""
        return getattr(self, name)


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


class FtSmc:
    """The FT-SMC as a control law (``core.controllers.base``): U1..U4 from the feedback.

    With ``xp=BATCH`` one controller runs B vehicles: the state is (12, B), the reference holds
    (B,) arrays or floats, and every output gains a last axis of B.
    """

    Params = FtSmcParams
    telemetry = {'surfaces': len(CHANNELS), 'attitude_setpoint': 2}
    supports_batch = True

    def __init__(self, vehicle: VehicleParams, params: FtSmcParams, *, control_rate: float,
                 xp=SCALAR) -> None:
        self.vehicle = vehicle
        self.params = params
        self.xp = xp
        self.period_ns = period_ns(control_rate)
        self.channels = {name: _Channel(params.channel(name), params.switching, xp)
                         for name in CHANNELS}
        self.last_stamp: int | None = None

    def retune(self, params: FtSmcParams) -> None:
        """New gains from the next update on; the integrals carry over."""
        self.params = params
        for name, channel in self.channels.items():
            channel.gains = params.channel(name)
            channel.switching = params.switching

    def reset(self) -> None:
        """Forget the integrals and the last stamp."""
        for channel in self.channels.values():
            channel.integral = 0.0
        self.last_stamp = None

    def update(self, stamp_ns: int, state, reference: Reference,
               inputs: LawInputs) -> LawOutput:
        """One control step from the measured (possibly delayed) state."""
        # dt from integer stamps, so that lockstep steps are exactly one period.
        elapsed = self.period_ns if self.last_stamp is None else stamp_ns - self.last_stamp
        self.last_stamp = stamp_ns
        dt = elapsed / NS_PER_S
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
        omega = residual_rotor_speed(inputs.last_thrusts, v, xp)
        ix, iy, iz, jr = v.inertia_x, v.inertia_y, v.inertia_z, v.rotor_inertia
        s_roll, accel_roll = ch['roll'].update(roll_d - roll, -droll, dt)
        s_pitch, accel_pitch = ch['pitch'].update(pitch_d - pitch, -dpitch, dt)
        s_yaw, accel_yaw = ch['yaw'].update(_wrap(reference.yaw - yaw), -dyaw, dt)
        u2 = (-(iy - iz) * dpitch * dyaw + jr * omega * dpitch + ix * accel_roll) / v.arm_length
        u3 = (-(iz - ix) * droll * dyaw - jr * omega * droll + iy * accel_pitch) / v.arm_length
        u4 = -(ix - iy) * droll * dpitch + iz * accel_yaw

        surfaces = xp.stack([s_x, s_y, s_z, s_roll, s_pitch, s_yaw])   # CHANNELS order
        return LawOutput(xp.stack([u1, u2, u3, u4]), {
            'surfaces': surfaces, 'attitude_setpoint': xp.stack([roll_d, pitch_d])})


def _wrap(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
