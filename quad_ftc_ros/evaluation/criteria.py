"""The two verdicts on a run that every sweep, campaign, comparison and report uses: whether it
tracks, and its transient cost J.

Tracks: over the whole run the state stays finite, x and y end within FINAL_ERROR_LIMIT of the
reference and (where they step) settle in their 2 % band before the run ends, the altitude never
leaves the reference by ALTITUDE_LIMIT or more, the yaw never by YAW_LIMIT or more, and the tilt
stays below TILT_LIMIT_DEG.

J = ITAE_x + ITAE_y + ITAE_z + TILT_WEIGHT * integral(roll^2 + pitch^2) dt   [m s^2 + rad^2 s],
with ITAE = integral(t |e| dt); a run that does not stay finite costs inf.

Status of a run (a campaign's ``status`` column): ``error`` when a plug-in failed (its law raised
or gave a non-finite U for a finite state; the fallback then flew) or the simulation raised,
``diverged`` when the state became non-finite or left the flight envelope (tilt of
ENVELOPE_TILT_DEG or more, or ENVELOPE_DISTANCE or more from the reference on an axis), ``ok``
otherwise, tracking or not.
"""

from __future__ import annotations

import math

import numpy as np

from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.model import PITCH, ROLL, X, Y, Z
from quad_ftc_ros.evaluation.metrics import result_metrics, RunMetrics

FINAL_ERROR_LIMIT = 0.05      # [m]
# The flight envelope: a run that leaves it has diverged (lost, not just off its track).
ENVELOPE_TILT_DEG = 90.0      # upside down
ENVELOPE_DISTANCE = 100.0     # [m] from the reference, on any axis
ALTITUDE_LIMIT = 0.5          # [m]
YAW_LIMIT = 0.5               # [rad]
TILT_LIMIT_DEG = 45.0
TILT_WEIGHT = 100.0           # weight of integral(roll^2 + pitch^2) in J
TRACKS_SIGNALS = ('state', 'effort', 'thrust_cmd')      # what tracking_failures reads
COST_SIGNALS = ('state',)                               # what transient_cost reads


def tracking_failures(result: Result, metrics: RunMetrics | None = None) -> list[str]:
    """Which limits of the tracking criterion the run broke, in words: 'diverged', or any of
    'position', 'altitude', 'yaw', 'tilt'; empty when it tracks. ``metrics``: the run's, where
    the caller has them already."""
    if not np.all(np.isfinite(result.state)):
        return ['diverged']
    metrics = result_metrics(result) if metrics is None else metrics
    failures = []
    # An axis without a step (a hover) has no settling time to meet.
    if not all(metrics.axes[a].final_error < FINAL_ERROR_LIMIT
               and (metrics.axes[a].step == 0.0 or math.isfinite(metrics.axes[a].settling_time))
               for a in ('x', 'y')):
        failures.append('position')
    if not metrics.axes['z'].max_deviation < ALTITUDE_LIMIT:
        failures.append('altitude')
    if not metrics.axes['yaw'].max_deviation < YAW_LIMIT:
        failures.append('yaw')
    if not metrics.max_tilt_deg < TILT_LIMIT_DEG:
        failures.append('tilt')
    return failures


def tracks(result: Result, metrics: RunMetrics | None = None) -> bool:
    """True when the run meets the tracking criterion (module docstring)."""
    return not tracking_failures(result, metrics)


def transient_cost(result: Result) -> float:
    """J of one run (module docstring); inf when the state leaves the finite numbers."""
    # One gather of the columns J reads (a batch's results are strided views). A state that
    # leaves the finite numbers takes these columns with it within a step, hence the final
    # state's check covers the last step.
    x, y, z, roll, pitch = result.state[:, [X, Y, Z, ROLL, PITCH]].T
    t, reference = result.t, result.scenario.reference
    dt = float(t[1] - t[0])
    itae = np.sum(t * (np.abs(reference.x - x) + np.abs(reference.y - y)
                       + np.abs(reference.z - z)))
    tilt = np.sum(roll ** 2 + pitch ** 2)
    cost = float((itae + TILT_WEIGHT * tilt) * dt)
    finite = math.isfinite(cost) and bool(np.all(np.isfinite(result.final_state)))
    return cost if finite else math.inf


def run_status(result: Result, metrics: RunMetrics | None = None) -> tuple[str, str]:
    """(status, why) of a run: ('error', the failure's line), ('diverged', what left the
    envelope) or ('ok', '') (module docstring); ``metrics`` as for tracking_failures."""
    if result.failures:
        return 'error', result.failures[0]
    state = result.state
    if not np.all(np.isfinite(state)):
        return 'diverged', 'the state became non-finite'
    metrics = result_metrics(result) if metrics is None else metrics
    if not metrics.max_tilt_deg < ENVELOPE_TILT_DEG:
        return 'diverged', f'tilt reached {metrics.max_tilt_deg:.0f} deg'
    far = max(metrics.axes[a].max_deviation for a in ('x', 'y', 'z'))
    if not far < ENVELOPE_DISTANCE:
        return 'diverged', f'{far:.0f} m from the reference'
    return 'ok', ''
