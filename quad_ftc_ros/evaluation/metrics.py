"""Transient metrics of a run, computed the same way from the in-process result and from bags.

Recovery time: from the first fault's start until x, y and z are back, for good, within
RECOVERY_BAND of the reference (0 if they never left). Hold time: from the first fault's start
until the vehicle first leaves the ball it must stay in to count as held (HOLD_RADIUS of the
reference horizontally, HOLD_ALTITUDE vertically; inf if it stays to the end).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_ftc_ros.bags.messages import efforts_from_wrench_rows
from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.model import PITCH, ROLL, X, Y, YAW, Z
from quad_ftc_ros.core.params import from_mapping
from quad_ftc_ros.core.recoverability import Recoverability, recoverability
from quad_ftc_ros.core.scenario import parse_faults, Scenario
from quad_ftc_ros.core.vehicle import VehicleParams

AXES = {'x': X, 'y': Y, 'z': Z, 'yaw': YAW}
SETTLING_BAND = 0.02      # 2 % of the step
SATURATION_TOL = 1e-9     # [N] a commanded thrust this close to 0 or F_max is saturated
RECOVERY_BAND = 0.01      # [m]
HOLD_RADIUS = 1.0         # [m] horizontal distance from the reference
HOLD_ALTITUDE = 0.5       # [m] from the reference altitude


@dataclasses.dataclass(frozen=True)
class AxisMetrics:
    """Transient figures of one axis; distances in m (yaw: rad), times in s."""

    step: float             # reference - initial value
    overshoot: float        # [%] of |step| beyond the reference (nan for a zero step)
    settling_time: float    # [s] 2 % band, from t = 0 (nan for a zero step, inf: never)
    iae: float              # integral of |e| dt
    ise: float              # integral of e^2 dt
    final_error: float      # |e| at the last step
    max_deviation: float    # max |e| after t = 0 (for a zero step: how far it was pushed)


@dataclasses.dataclass(frozen=True)
class RunMetrics:
    """All figures of a run."""

    axes: dict[str, AxisMetrics]
    max_tilt_deg: float          # max angle between body z and world z [deg]
    saturation_time: float       # [s] with any commanded thrust at 0 or F_max
    effort_integral: np.ndarray  # integral of U_i^2 dt, i = 1..4

    def rows(self) -> list[tuple[str, str]]:
        """(label, value) pairs for a printed table."""
        out = []
        for name, axis in self.axes.items():
            unit = 'rad' if name == 'yaw' else 'm'
            if axis.step != 0.0:
                out.append((f'{name} overshoot [%]', f'{axis.overshoot:.2f}'))
                out.append((f'{name} settling 2% [s]', f'{axis.settling_time:.3f}'))
            out.append((f'{name} IAE [{unit} s]', f'{axis.iae:.4f}'))
            out.append((f'{name} ISE [{unit}^2 s]', f'{axis.ise:.4f}'))
            out.append((f'{name} final error [{unit}]', f'{axis.final_error:.2e}'))
            out.append((f'{name} max deviation [{unit}]', f'{axis.max_deviation:.4f}'))
        out.append(('max tilt [deg]', f'{self.max_tilt_deg:.2f}'))
        out.append(('time in saturation [s]', f'{self.saturation_time:.3f}'))
        for i, value in enumerate(self.effort_integral, start=1):
            out.append((f'integral U{i}^2 dt', f'{value:.4g}'))
        return out


def axis_metrics(t: np.ndarray, values: np.ndarray, reference: float) -> AxisMetrics:
    """Figures of one axis sampled at times ``t`` tracking a constant ``reference``."""
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    error = reference - values
    step = float(reference - values[0])
    iae = float(np.sum(np.abs(error)) * dt)
    ise = float(np.sum(error ** 2) * dt)
    max_deviation = float(np.max(np.abs(error[1:]))) if len(error) > 1 else 0.0
    if step == 0.0:
        overshoot = settling = math.nan
    else:
        beyond = -error * math.copysign(1.0, step)   # > 0 once past the reference
        overshoot = max(0.0, float(np.max(beyond))) / abs(step) * 100.0
        outside = np.nonzero(np.abs(error) > SETTLING_BAND * abs(step))[0]
        if len(outside) == 0:
            settling = 0.0
        elif outside[-1] == len(t) - 1:
            settling = math.inf
        else:
            settling = float(t[outside[-1] + 1])
    return AxisMetrics(step, overshoot, settling, iae, ise, float(abs(error[-1])), max_deviation)


def run_metrics(t: np.ndarray, state: np.ndarray, reference: np.ndarray, effort: np.ndarray,
                thrust_cmd: np.ndarray, max_thrust: float) -> RunMetrics:
    """Figures of a run from its arrays; ``reference`` is (x, y, z, yaw)."""
    refs = dict(zip(('x', 'y', 'z', 'yaw'), reference))
    axes = {name: axis_metrics(t, state[:, index], float(refs[name]))
            for name, index in AXES.items()}
    tilt = np.degrees(np.arccos(np.clip(np.cos(state[:, ROLL]) * np.cos(state[:, PITCH]),
                                        -1.0, 1.0)))
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    at_limit = np.any((thrust_cmd <= SATURATION_TOL)
                      | (thrust_cmd >= max_thrust - SATURATION_TOL), axis=1)
    return RunMetrics(axes=axes, max_tilt_deg=float(tilt.max()),
                      saturation_time=float(at_limit.sum() * dt),
                      effort_integral=np.sum(effort ** 2, axis=0) * dt)


def result_metrics(result) -> RunMetrics:
    """Figures of an in-process ``Result``."""
    return run_metrics(result.t, result.state, result.scenario.reference.as_array(),
                       result.effort, result.thrust_cmd, result.config.vehicle.max_thrust)


def _fault_onset(scenario: Scenario) -> float | None:
    """When the first fault starts [s], None without a fault."""
    return min((f.start for f in scenario.faults), default=None)


def recovery_time(result: Result, band: float = RECOVERY_BAND) -> float:
    """Seconds from the first fault's start until x, y, z stay within ``band`` of the
    reference (inf if they never do, nan without a fault or with one that starts after the
    run)."""
    onset = _fault_onset(result.scenario)
    if onset is None or not result.t[-1] >= onset:
        return math.nan
    reference = result.scenario.reference
    error = np.abs(result.state[:, [X, Y, Z]] - [reference.x, reference.y, reference.z])
    outside = np.nonzero(np.any(error > band, axis=1) & (result.t >= onset))[0]
    if len(outside) == 0:
        return 0.0
    if outside[-1] == len(result.t) - 1 or not np.all(np.isfinite(result.state)):
        return math.inf
    return float(result.t[outside[-1] + 1] - onset)


def hold_time(result: Result) -> float:
    """Seconds from the first fault's start until the vehicle first leaves the hold ball
    (module docstring; a non-finite state has left it): inf if it never does, nan without a
    fault or with one that starts after the run."""
    onset = _fault_onset(result.scenario)
    if onset is None or not result.t[-1] >= onset:
        return math.nan
    reference = result.scenario.reference
    x, y, z = result.state[:, [X, Y, Z]].T
    with np.errstate(invalid='ignore'):
        inside = ((np.hypot(x - reference.x, y - reference.y) <= HOLD_RADIUS)
                  & (np.abs(z - reference.z) <= HOLD_ALTITUDE))
    left = np.nonzero(~inside & (result.t >= onset))[0]
    return math.inf if len(left) == 0 else float(result.t[left[0]] - onset)


def attitude_peak(result: Result) -> float:
    """max |roll|, |pitch| after the first fault starts [deg] (nan without a fault, or with
    one that starts after the run)."""
    onset = _fault_onset(result.scenario)
    after = result.t >= (math.inf if onset is None else onset)
    if not after.any():
        return math.nan
    return float(np.degrees(np.abs(result.state[after][:, [ROLL, PITCH]]).max()))


# The topics bag_metrics reads.
METRIC_TOPICS = ('/quad/odom', '/quad/control_effort', '/quad/thrust_cmd')


def bag_record(bag, key: str):
    """What the run stored in the bag's metadata as ``quad_ftc_ros.<key>`` (the recorder's
    metadata_json), None where it did not."""
    import json

    return json.loads(bag.custom_data.get(f'quad_ftc_ros.{key}', 'null'))


def bag_metrics(bag, config) -> RunMetrics:
    """Figures of a recorded run; vehicle and reference come from the bag's own metadata."""
    vehicle = bag_record(bag, 'vehicle') or {
        'arm_length': config.vehicle.arm_length, 'max_thrust': config.vehicle.max_thrust}
    scenario = bag_record(bag, 'scenario')
    reference = (scenario or {}).get('reference', {})
    odom, wrench, thrust_cmd = (bag[topic] for topic in METRIC_TOPICS)
    return run_metrics((odom.stamp_ns - odom.stamp_ns[0]) / 1e9, odom.values['state'],
                       np.array([reference.get(k, 0.0) for k in ('x', 'y', 'z', 'yaw')]),
                       efforts_from_wrench_rows(wrench.values['wrench'], vehicle['arm_length']),
                       thrust_cmd.values['effort'], vehicle['max_thrust'])


def bag_recoverability(bag) -> Recoverability | None:
    """A recorded run's label (core.recoverability) from the bag's own metadata: the nominal
    vehicle, the scenario's plant overrides, faults and duration; None where the bag has
    neither record. Vehicle fields the bag has and this version does not are left out."""
    vehicle, record = bag_record(bag, 'vehicle'), bag_record(bag, 'scenario')
    if not vehicle or not record:
        return None
    source = f'{bag.path} metadata'
    known = {field.name for field in dataclasses.fields(VehicleParams)}
    nominal = from_mapping(VehicleParams, {key: value for key, value in vehicle.items()
                                           if key in known}, source, 'vehicle')
    plant = dataclasses.replace(nominal, **record.get('plant', {}))
    return recoverability(plant, bag_faults(bag, plant.max_thrust), float(record['duration']))


def bag_faults(bag, max_thrust: float | None = None) -> list:
    """The faults a recorded run's scenario record schedules (none without a record),
    checked against ``max_thrust`` [N] (None: the recorded vehicle's, with the scenario's
    plant overrides; no bound without one)."""
    vehicle, record = bag_record(bag, 'vehicle') or {}, bag_record(bag, 'scenario') or {}
    if max_thrust is None:
        max_thrust = {**vehicle, **record.get('plant', {})}.get('max_thrust', math.inf)
    return parse_faults(record.get('faults', []), f'{bag.path} metadata', max_thrust).faults
