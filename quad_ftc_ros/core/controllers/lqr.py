"""lqr: linear-quadratic regulator on the paper's model linearised about hover.

The linear model (derivation in docs/CONTROLLERS.md). About hover at the reference, with every
angle and rate small, U1 = m g + dU1 and the rotor speeds equal (Omega_bar = 0), eq. 1 and
eq. 5 keep only their first-order terms, in the frame turned by the yaw (x_b forward, y_b left):

    d vx_b = g pitch       d vy_b = -g roll        d vz = dU1 / m
    d p = l U2 / Ix        d q = l U3 / Iy         d r = U4 / Iz

with d position = velocity and d angle = rate (the products of rates and the gyroscopic term
vanish at first order). That is dx = A x + B u in the paper's state order; the gains
K = R^-1 B^T P come from ``scipy.linalg.solve_continuous_are`` with diagonal weights Q, R.
A, B, Q and R decouple into four chains (x_b-pitch -> U3, y_b-roll -> U2, z -> U1, yaw -> U4),
so K has four blocks; the law applies each block, with two nonlinear touches a control engineer
expects: U1 is divided by cos(roll) cos(pitch) (exact at hover), and the horizontal part of
each attitude row is read as an attitude setpoint, limited to ``max_tilt`` like the FT-SMC's:

    pitch_d = -(K_U3,x x_b + K_U3,vx vx_b) / K_U3,pitch,  U3 = -K_U3,pitch (pitch - pitch_d) - ...

which is the LQR itself while the setpoint is within the limit. There is no integral action: a
loss-of-effectiveness fault leaves a steady offset, and delays eat its phase margin quickly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.linalg import solve_continuous_are

from quad_ftc_ros.core.controllers.base import LawInputs, LawOutput
from quad_ftc_ros.core.model import (
    PITCH,
    PITCH_RATE,
    ROLL,
    ROLL_RATE,
    STATE_NAMES,
    STATE_SIZE,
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
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.core.xp import SCALAR


def _weights_validate(self) -> tuple[str, str] | None:
    """Return (key, reason) of the first negative weight, or None."""
    for field in dataclasses.fields(self):
        if not getattr(self, field.name) >= 0.0:
            return field.name, f'must be >= 0, got {getattr(self, field.name)!r}'
    return None


# Diagonal of Q, one field per state (names as in scenario files): the weight of its squared
# error, Bryson's 1 / acceptable error^2. The tuned values are in lqr.yaml.
StateWeights = dataclasses.make_dataclass(
    'StateWeights', [(name, float, param(1.0, f'Q weight of {name} [1/unit^2]', low=0.0))
                     for name in STATE_NAMES], frozen=True,
    namespace={'validate': _weights_validate, '__module__': __name__})


@dataclasses.dataclass(frozen=True)
class EffortWeights:
    """Diagonal of R: weight of each effort's square (1 / acceptable effort^2)."""

    u1: float = param(1.0, 'R weight of U1, > 0 [1/N^2]', low=0.0)
    u2: float = param(1.0, 'R weight of U2, > 0 [1/N^2]', low=0.0)
    u3: float = param(1.0, 'R weight of U3, > 0 [1/N^2]', low=0.0)
    u4: float = param(1.0, 'R weight of U4, > 0 [1/(N m)^2]', low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for field in dataclasses.fields(self):
            if not getattr(self, field.name) > 0.0:
                return field.name, f'must be > 0, got {getattr(self, field.name)!r}'
        return None


@dataclasses.dataclass(frozen=True)
class LqrParams:
    """LQR weights and the tilt limit. Defaults: ``msg_configs/controllers/lqr.yaml``."""

    q: StateWeights = StateWeights()   # type: ignore[valid-type]
    r: EffortWeights = EffortWeights()
    max_tilt: float = param(0.4363, 'limit on the commanded tilt [rad]', low=0.0,
                            high=math.pi / 2)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        if not 0.0 < self.max_tilt < math.pi / 2:
            return 'max_tilt', f'must be in (0, pi/2) rad, got {self.max_tilt!r}'
        return None


def hover_model(vehicle: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the model linearised about hover, states in the paper's order, inputs
    (dU1, U2, U3, U4), horizontal axes in the yaw frame (module docstring)."""
    a = np.zeros((STATE_SIZE, STATE_SIZE))
    b = np.zeros((STATE_SIZE, 4))
    for position, velocity in ((X, VX), (Y, VY), (Z, VZ), (ROLL, ROLL_RATE),
                               (PITCH, PITCH_RATE), (YAW, YAW_RATE)):
        a[position, velocity] = 1.0
    a[VX, PITCH] = vehicle.gravity
    a[VY, ROLL] = -vehicle.gravity
    b[VZ, 0] = 1.0 / vehicle.mass
    b[ROLL_RATE, 1] = vehicle.arm_length / vehicle.inertia_x
    b[PITCH_RATE, 2] = vehicle.arm_length / vehicle.inertia_y
    b[YAW_RATE, 3] = 1.0 / vehicle.inertia_z
    return a, b


def lqr_gains(vehicle: VehicleParams, params: LqrParams) -> np.ndarray:
    """K (4 x 12) minimising the integral of x^T Q x + u^T R u for the hover model."""
    a, b = hover_model(vehicle)
    q = np.diag([getattr(params.q, name) for name in STATE_NAMES])
    r = np.diag([params.r.u1, params.r.u2, params.r.u3, params.r.u4])
    p = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p)


class Lqr:
    """The LQR as a control law (``core.controllers.base``)."""

    Params = LqrParams
    telemetry = {'attitude_setpoint': 2}
    supports_batch = True

    def __init__(self, vehicle: VehicleParams, params: LqrParams, *, control_rate: float,
                 xp=SCALAR) -> None:
        del control_rate          # a static gain: no memory between steps
        self.vehicle, self.params, self.xp = vehicle, params, xp
        self.retune(params)

    def retune(self, params: LqrParams) -> None:
        """New weights: the gains are solved again."""
        k = lqr_gains(self.vehicle, params)
        if not np.all(np.isfinite(k)):
            raise ValueError('the Riccati equation has no stabilising solution')
        self.params, self.gains = params, k
        # The four blocks, as floats (the law runs on floats for one vehicle).
        self.k_z = (float(k[0, Z]), float(k[0, VZ]))
        self.k_roll = tuple(float(k[1, i]) for i in (Y, VY, ROLL, ROLL_RATE))
        self.k_pitch = tuple(float(k[2, i]) for i in (X, VX, PITCH, PITCH_RATE))
        self.k_yaw = (float(k[3, YAW]), float(k[3, YAW_RATE]))

    def reset(self) -> None:
        """Nothing to forget: the law is static."""

    def update(self, stamp_ns: int, state, reference: Reference,
               inputs: LawInputs) -> LawOutput:
        """U1..U4 = -K (state - reference), with the tilt limit on the attitude setpoints."""
        v, xp = self.vehicle, self.xp
        x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw = xp.unstack(state)
        cy, sy = xp.cos(yaw), xp.sin(yaw)
        ex, ey = x - reference.x, y - reference.y
        # Horizontal errors in the frame turned by the yaw, where the hover model holds.
        ex_b, ey_b = cy * ex + sy * ey, -sy * ex + cy * ey
        vx_b, vy_b = cy * vx + sy * vy, -sy * vx + cy * vy
        ky, kvy, kroll, kp = self.k_roll
        kx, kvx, kpitch, kq = self.k_pitch
        roll_d = -(ky * ey_b + kvy * vy_b) / kroll
        pitch_d = -(kx * ex_b + kvx * vx_b) / kpitch
        limit = self.params.max_tilt
        norm = xp.maximum(xp.hypot(roll_d, pitch_d), limit)
        roll_d, pitch_d = roll_d * limit / norm, pitch_d * limit / norm
        kz, kvz = self.k_z
        tilt_cos = xp.maximum(xp.cos(roll) * xp.cos(pitch), math.cos(limit))
        u1 = xp.clip((v.mass * v.gravity - kz * (z - reference.z) - kvz * vz) / tilt_cos,
                     0.0, 4.0 * v.max_thrust)
        u2 = -kroll * (roll - roll_d) - kp * droll
        u3 = -kpitch * (pitch - pitch_d) - kq * dpitch
        kpsi, kr = self.k_yaw
        u4 = -kpsi * _wrap(yaw - reference.yaw, xp) - kr * dyaw
        return LawOutput(xp.stack([u1, u2, u3, u4]),
                         {'attitude_setpoint': xp.stack([roll_d, pitch_d])})


def _wrap(angle, xp):
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
