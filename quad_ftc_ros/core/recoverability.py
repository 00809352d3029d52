"""Whether anything could have saved a faulty vehicle: a run's label from physics alone.

At the faults' worst, each rotor's thrust is bounded (healthy: what its command range gives;
a loss of effectiveness k: k times that; stuck: its one thrust). The label is

- ``yes`` when some thrusts within those bounds carry the weight with zero roll, pitch and
  yaw moment (a level hover holding its heading),
- ``without_yaw`` when some do with zero roll and pitch moment only (a level hover whose
  heading turns: the yaw moment is sum s_i c F_i with one torque ratio c for every rotor),
- ``no`` otherwise.

Four thrusts meet the four balances of a level hover in one way only (the allocation of a
quadrotor is invertible), so ``yes`` asks whether those thrusts lie within the bounds; the
three balances without yaw leave a line of thrusts, F0 + t n (n spans the null space), and
``without_yaw`` asks whether some t puts every rotor within its bounds: an interval per
rotor, intersected. The thrusts of a hover do not depend on the vehicle's inertia or drag,
and the gyroscopic term vanishes at zero roll and pitch rates, so mass, gravity, rotor
positions, spins and the thrust range decide. A fault counts at its worst within each stretch
of time over which the set of acting faults does not change: a ramp at its lowest in the
stretch, an intermittent fault at its k.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.vehicle import thrust_from_command, VehicleParams

LABELS = ('no', 'without_yaw', 'yes')        # index = the code sim --out keeps (0, 1, 2)
CODES = {label: code for code, label in enumerate(LABELS)}
# A thrust within this of its bound counts as within it [N]: a bound met exactly (a loss at
# k = m g / (4 F_max)) is not refused by the rounding of the solve.
BOUND_TOL = 1e-9


@dataclasses.dataclass(frozen=True)
class Recoverability:
    """A run's label, when its worst began [s] (0 for a healthy run) and why, in words."""

    label: str
    since: float
    reason: str

    @property
    def code(self) -> int:
        """2 yes, 1 without yaw, 0 no."""
        return CODES[self.label]

    def line(self) -> str:
        """One line for a summary: 'recoverable: without yaw (from 2.000 s: ...)'."""
        words = self.label.replace('_', ' ')
        return f'recoverable: {words} (from {self.since:.3f} s: {self.reason})'


def thrust_range(vehicle: VehicleParams) -> tuple[float, float]:
    """The thrust a healthy rotor can give [N]: its command range through the curve."""
    low = 0.0 if vehicle.command == 'newtons' else thrust_from_command(vehicle,
                                                                       vehicle.pwm_min)
    return float(low), float(vehicle.max_thrust)


def hover_label(vehicle: VehicleParams, bounds: Sequence[tuple[float, float]]) -> str:
    """The label of a vehicle whose rotor i gives a thrust in ``bounds[i]`` [N]."""
    low = np.array([side[0] for side in bounds]) - BOUND_TOL
    high = np.array([side[1] for side in bounds]) + BOUND_TOL
    weight = vehicle.mass * vehicle.gravity
    level = np.array([np.ones(4), vehicle.rotor_y, vehicle.rotor_x])   # lift, roll, pitch / F
    balances = np.vstack([level, vehicle.rotor_spin])
    thrusts = np.linalg.solve(balances, [weight, 0.0, 0.0, 0.0])
    if np.all((low <= thrusts) & (thrusts <= high)):
        return 'yes'
    along = np.linalg.svd(level)[2][-1]          # the balances' null space: the yaw direction
    # each rotor bounds t on F = thrusts + t along; a rotor the line does not move (three
    # rotors in a row) must be within its bounds as it is
    moves = np.abs(along) > BOUND_TOL
    if not np.all((low <= thrusts) | moves) or not np.all((thrusts <= high) | moves):
        return 'no'
    ends = np.sort(np.array([(low - thrusts)[moves] / along[moves],
                             (high - thrusts)[moves] / along[moves]]), axis=0)
    return 'without_yaw' if ends[0].max() <= ends[1].min() else 'no'


def recoverability(vehicle: VehicleParams, faults: Sequence[Fault],
                   duration: float) -> Recoverability:
    """The label of a run of ``duration`` [s] on ``vehicle`` (the plant's) with ``faults``
    at their worst (module docstring); the earliest stretch with the worst label is named."""
    low, high = thrust_range(vehicle)
    edges = sorted({0.0, *(f.start for f in faults if f.start < duration),
                    *(f.end for f in faults if f.end is not None and f.end < duration)})
    stretches = []
    for start, end in zip(edges, [*edges[1:], duration]):
        acting = [f for f in faults if f.start <= start and (f.end is None or start < f.end)]
        bounds = [(low, high)] * 4
        for fault in acting:
            bounds[fault.rotor - 1] = _bounds(fault, low, high, end)
        label = hover_label(vehicle, bounds)
        stretches.append((CODES[label], not acting, start, Recoverability(
            label, start, _reason(label, acting))))
    # the worst label; of equal ones the first stretch with a fault acting, to name it
    return min(stretches, key=lambda item: item[:3])[3]


def _bounds(fault: Fault, low: float, high: float, until: float) -> tuple[float, float]:
    """A faulty rotor's thrust range at its worst before ``until`` [s]."""
    if fault.kind == 'stuck':
        return fault.thrust, fault.thrust
    k = fault.k
    if fault.kind == 'ramp':
        k = 1.0 + (fault.k - 1.0) * min((until - fault.start) / fault.ramp, 1.0)
    return k * low, k * high


def _reason(label: str, acting: Sequence[Fault]) -> str:
    faults = ', '.join(_fault_words(f) for f in acting) or 'no fault'
    outcome = {'yes': 'a level hover holding the heading is attainable',
               'without_yaw': 'a level hover is attainable only with the heading turning',
               'no': 'no thrusts within the rotor limits carry the weight level'}[label]
    return f'{faults}; {outcome}'


def _fault_words(fault: Fault) -> str:
    if fault.kind == 'stuck':
        return f'rotor {fault.rotor} stuck at {fault.thrust:g} N'
    return f'rotor {fault.rotor} {fault.kind} k {fault.k:g}'
