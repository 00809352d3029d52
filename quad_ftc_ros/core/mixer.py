"""Eq. 13 as docs/PAPER.md resolves it: rotor thrusts from U1..U4, the exact inverse of eq. 2
on the vehicle's rotors (core.vehicle: F = U1/4 + P (U2, U3) + s_i (b/4d) U4).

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

from quad_ftc_ros.core.model import allocation
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.core.xp import SCALAR


@dataclasses.dataclass(frozen=True)
class MixResult:
    """Thrusts chosen by the mixer and how far each part of U was honoured.

    One vehicle: thrusts (4,) and floats; a batch: thrusts (4, B) and (B,) arrays (or 1.0 and
    0.0 when no vehicle of the batch saturated).
    """

    thrusts: np.ndarray      # F1..F4 [N], always within [0, F_max]
    yaw_scale: float         # U4 used / U4 asked: 1 = U4 kept (with unequal rotor limits it
                             # may exceed 1, when more yaw keeps U1..U3)
    attitude_scale: float    # 1 = full U2, U3 kept
    thrust_shift: float      # U1 actually used minus U1 asked [N]

    @property
    def saturated(self):
        """True when any part of U had to give way (per vehicle in a batch)."""
        return (self.yaw_scale != 1.0) | (self.attitude_scale < 1.0) | (self.thrust_shift != 0.0)


def mixing_matrix(vehicle: VehicleParams) -> np.ndarray:
    """M such that F = M @ U is the exact inverse of the eq. 2 allocation."""
    layout = vehicle.layout
    yaw = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff)
    return np.array([[0.25, roll, pitch, spin * yaw]
                     for (roll, pitch), spin in zip(layout.attitude, layout.spin)])


def _largest_feasible_scale(base: list, part: list, upper: float, xp):
    """Largest s in [0, 1] with 0 <= base + s*part <= upper, given base itself is feasible."""
    scale = 1.0
    for b, p in zip(base, part):
        divisor = xp.where(p == 0.0, 1.0, p)
        limit = xp.where((p > 0.0) & (b + p > upper), (upper - b) / divisor,
                         xp.where((p < 0.0) & (b + p < 0.0), -b / divisor, 1.0))
        scale = xp.minimum(scale, limit)
    return xp.maximum(0.0, scale)


def mix(efforts, vehicle: VehicleParams, xp=SCALAR, *, effectiveness=None,
        stuck=None) -> MixResult:
    """Rotor thrusts for the efforts U1..U4 under the saturation policy of this module.

    ``effectiveness`` (an active law's estimate k_hat, floored above 0 by the law) makes the
    mixer allocate the thrust each rotor will produce, k_hat_i F_i within [0, k_hat_i F_max],
    and command F_i = produced / k_hat_i. ``stuck`` (nan where not stuck) gives rotors whose
    thrust is known whatever is commanded: their part of U is taken out first and the others
    allocate the rest. A healthy estimate (every k_hat 1, nothing stuck) mixes as the passive
    law does, bit for bit.
    """
    if effectiveness is None and stuck is None:
        return _allocate(efforts, vehicle, vehicle.max_thrust, xp)
    k_hat = [1.0] * 4 if effectiveness is None else xp.unstack(effectiveness)
    healthy = functools.reduce(lambda a, b: a & b, [k == 1.0 for k in k_hat])
    if stuck is not None:
        free = [s != s for s in xp.unstack(stuck)]                          # nan: not stuck
        known = [xp.where(f, 0.0, s) for f, s in zip(free, xp.unstack(stuck))]
        healthy = functools.reduce(lambda a, b: a & b, free, healthy)
        k_hat = [xp.where(f, k, 0.0) for f, k in zip(free, k_hat)]
        taken = xp.unstack(allocation(known, vehicle))
        remaining = xp.stack([u - a for u, a in zip(xp.unstack(efforts), taken)])
    else:
        remaining = efforts
    if xp.all(healthy):
        return _allocate(efforts, vehicle, vehicle.max_thrust, xp)
    produced = _allocate_within(remaining, vehicle, [k * vehicle.max_thrust for k in k_hat], xp)
    thrusts = xp.stack([xp.where(k > 0.0, g / xp.maximum(k, 1e-12), 0.0)
                        for g, k in zip(xp.unstack(produced.thrusts), k_hat)])
    if xp is SCALAR:
        return dataclasses.replace(produced, thrusts=thrusts)
    passive = _allocate(efforts, vehicle, vehicle.max_thrust, xp)     # per vehicle of a batch
    return MixResult(xp.where(healthy, passive.thrusts, thrusts),
                     *(xp.where(healthy, getattr(passive, name), getattr(produced, name))
                       for name in ('yaw_scale', 'attitude_scale', 'thrust_shift')))


def _allocate_within(efforts, vehicle: VehicleParams, upper: list, xp) -> MixResult:
    """Thrusts within [0, upper_i], rotor by rotor, by the priority of this module.

    A thrust set is G = attitude + c + s t, with c the collective per rotor, t the yaw part
    and s the rotors' spins; the two rotors of one spin share c + s t (rotors 1 and 3, and 2
    and 4, on the plus frame). Roll and pitch are scaled only as far as a pair's spread must
    fit its rotors' limits; then c is chosen as close to U1/4 as those limits allow, and t as
    close to the yaw demand as c leaves room for: yaw gives way first, then U1.
    """
    u1, u2, u3, u4 = xp.unstack(efforts)
    layout = vehicle.layout
    attitude = layout.attitude_part(u2, u3)
    yaw_part = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff) * u4
    (m0, m1), (p0, p1) = layout.same_spin

    def pair_scale(i: int, j: int):
        """Largest scale with (a_j - a_i) s <= upper_j."""
        spread = attitude[j] - attitude[i]
        return xp.where(spread > upper[j], upper[j] / xp.where(spread > 0.0, spread, 1.0), 1.0)

    attitude_scale = xp.maximum(0.0, functools.reduce(xp.minimum, [
        pair_scale(i, j) for i, j in ((m0, m1), (m1, m0), (p0, p1), (p1, p0))]))
    a = [value * attitude_scale for value in attitude]
    # c + t must fit the clockwise rotors (2 and 4 of the plus frame), c - t the others.
    plus_low = xp.maximum(-a[p0], -a[p1])
    plus_high = xp.minimum(upper[p0] - a[p0], upper[p1] - a[p1])
    minus_low = xp.maximum(-a[m0], -a[m1])
    minus_high = xp.minimum(upper[m0] - a[m0], upper[m1] - a[m1])
    collective = xp.clip(u1 / 4.0, (plus_low + minus_low) / 2.0, (plus_high + minus_high) / 2.0)
    yaw = xp.clip(yaw_part, xp.maximum(plus_low - collective, collective - minus_high),
                  xp.minimum(plus_high - collective, collective - minus_low))
    thrusts = [xp.clip(a_i + collective + sign * yaw, 0.0, u_i)
               for a_i, sign, u_i in zip(a, layout.spin, upper)]
    yaw_scale = xp.where(yaw_part == 0.0, 1.0, yaw / xp.where(yaw_part == 0.0, 1.0, yaw_part))
    return MixResult(xp.stack(thrusts), yaw_scale, attitude_scale, 4.0 * collective - u1)


def _allocate(efforts, vehicle: VehicleParams, upper: float, xp) -> MixResult:
    """Thrusts within [0, upper] on every rotor for U1..U4, by the policy of this module."""
    u1, u2, u3, u4 = xp.unstack(efforts)
    # The columns of mixing_matrix(), written out: this runs once per control step.
    layout = vehicle.layout
    attitude = layout.attitude_part(u2, u3)
    yaw_part = vehicle.thrust_coeff / (4.0 * vehicle.drag_coeff) * u4
    yaw = [yaw_part if spin > 0.0 else -yaw_part for spin in layout.spin]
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
