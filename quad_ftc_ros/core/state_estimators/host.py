"""The host of a state estimator: builds it and checks what it returns.

The state-estimator node and the in-process loop both drive a state estimator through this
class, so that what it is given (the samples of the step) and what is made of its estimate
cannot drift apart.
"""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.core.errors import plain, PluginError
from quad_ftc_ros.core.model import STATE_SIZE
from quad_ftc_ros.core.plugins import hosted, updated
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.state_estimators.registry import STATE_ESTIMATORS, StateEstimatorSpec
from quad_ftc_ros.core.vehicle import VehicleParams

# Position entries of the paper order: the controller falls back when their std is too large.
POSITION = (0, 2, 4)
POSITION_ROWS = slice(0, 5, 2)      # (those, as a slice: a step reads them)


class StateEstimatorError(PluginError):
    """A state estimator raised, or gave a value that cannot be used, at run time."""

    kind = 'state estimator'
    then = ('its last good estimate was held from then on, marked stale (infinite std): the '
            'fallback flew')


class StateEstimatorHost:
    """Drives the state estimator of ``spec``: ``step(stamp, imu, mocap) -> StateEstimate``."""

    def __init__(self, spec: StateEstimatorSpec, vehicle: VehicleParams, *,
                 control_rate: float, initial_state) -> None:
        self.spec = spec
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.estimator = hosted(STATE_ESTIMATORS.build(
            spec, vehicle, control_rate=control_rate, initial_state=self.initial_state.copy()),
            'state estimator', spec.name)
        self.reset()

    def reset(self) -> None:
        """Start again from the prior."""
        self.estimator.reset()
        self.last = StateEstimate(self.initial_state.copy(), np.zeros(STATE_SIZE), ())

    def step(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        """The estimate of this step; StateEstimatorError when the estimator raised or gave
        something unusable: ``last`` then keeps the previous estimate with an infinite std,
        no longer an estimate to fly on (the controller falls back, as on a stale one)."""
        try:
            out = updated(StateEstimatorError, self.spec.name, stamp_ns, self.estimator.update,
                          imu, mocap)
            self.last = checked_state_estimate(self.spec.name, stamp_ns, out)
        except StateEstimatorError:
            self.last = self.last._replace(std=np.full(STATE_SIZE, np.inf))
            raise
        return self.last


class StateEstimatorBatch:
    """The state estimators of a batch of vehicles, stepped together: ``step(stamp, imu,
    mocap)`` with the step's samples as SampleBatches (core.sensor_suite); ``last`` holds the
    states and std as (12, B) and the warnings as one tuple per vehicle. An estimator whose
    factory ``batches`` is built once with an initial state (12, B) and steps them all as
    arrays, given the SampleBatches; any other, one host per vehicle, given its own lists of
    samples. The first that fails raises its StateEstimatorError (a batch that raises is run
    again one by one, as for a law)."""

    def __init__(self, spec: StateEstimatorSpec, vehicle: VehicleParams, *,
                 control_rate: float, initial_state) -> None:
        initial_state = np.asarray(initial_state, dtype=float)          # (12, B)
        self.spec = spec
        self.together = getattr(STATE_ESTIMATORS.factory(spec.name), 'batches', False) is True
        if self.together:
            self.hosts = [StateEstimatorHost(spec, vehicle, control_rate=control_rate,
                                             initial_state=initial_state)]
            self.last = StateEstimate(initial_state.copy(), np.zeros_like(initial_state),
                                      [()] * initial_state.shape[1])
            return
        self.hosts = [StateEstimatorHost(spec, vehicle, control_rate=control_rate,
                                         initial_state=initial_state[:, b])
                      for b in range(initial_state.shape[1])]
        self.last = self._stacked()

    def _stacked(self) -> StateEstimate:
        lasts = [host.last for host in self.hosts]
        return StateEstimate(np.stack([last.state for last in lasts], axis=-1),
                             np.stack([last.std for last in lasts], axis=-1),
                             [last.warnings for last in lasts])

    def step(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        if self.together:
            out = updated(StateEstimatorError, self.spec.name, stamp_ns,
                          self.hosts[0].estimator.update, imu, mocap)
            self.last = checked_state_estimates(self.spec.name, stamp_ns, out,
                                                len(self.last.warnings))
            return self.last
        for host, samples, poses in zip(self.hosts, imu.lists(), mocap.lists()):
            host.step(stamp_ns, samples, poses)
        self.last = self._stacked()
        return self.last


def checked_state_estimates(name: str, stamp_ns: int, out, vehicles: int) -> StateEstimate:
    """A batch estimator's output, (12, B) states and std and B warning tuples, as a
    StateEstimate; the StateEstimatorError of its first vehicle whose estimate cannot be
    used (``checked_state_estimate``'s checks, vehicle by vehicle where the batch fails)."""
    try:
        state, std, warnings = out
        state, std = np.asarray(state, dtype=float), np.asarray(std, dtype=float)
        warnings = list(warnings)
    except (TypeError, ValueError) as exc:
        raise StateEstimatorError(name, stamp_ns, 'expected (states, std, warnings) of a '
                                  f'batch, got {type(out).__name__} ({exc})') from None
    if state.shape != (STATE_SIZE, vehicles) or std.shape != (STATE_SIZE, vehicles) \
            or len(warnings) != vehicles:
        raise StateEstimatorError(name, stamp_ns, f'expected states and std of shape '
                                  f'({STATE_SIZE}, {vehicles}) and {vehicles} warning tuples')
    if not (np.isfinite(state).all() and np.isfinite(std).all() and std.min() >= 0.0):
        for b in range(vehicles):
            checked_state_estimate(name, stamp_ns, (state[:, b], std[:, b], warnings[b]))
    return StateEstimate(state, std, warnings)


def checked_state_estimate(name: str, stamp_ns: int, out) -> StateEstimate:
    """A state estimator's output as a StateEstimate, or the StateEstimatorError that says
    what is wrong with it: 12 finite states, 12 finite std >= 0, and a sequence of warning
    names (a bare string is not one: it would be read character by character)."""
    try:
        state, std, warnings = out
        state, std = np.asarray(state, dtype=float), np.asarray(std, dtype=float)
    except (TypeError, ValueError) as exc:
        raise StateEstimatorError(name, stamp_ns, 'expected (state, std, warnings), got '
                                  f'{type(out).__name__} ({exc})') from None
    if state.shape != (STATE_SIZE,) or std.shape != (STATE_SIZE,):
        raise StateEstimatorError(name, stamp_ns, f'expected a state and a std of '
                                  f'{STATE_SIZE} entries each')
    if not (np.isfinite(state).all() and np.isfinite(std).all() and std.min() >= 0.0):
        raise StateEstimatorError(name, stamp_ns, f'non-finite estimate {plain(state)} or '
                                  f'negative std {plain(std)}')
    if isinstance(warnings, (str, bytes)) or not all(
            isinstance(w, str) and w for w in _sequence(warnings)):
        raise StateEstimatorError(name, stamp_ns, 'warnings must be a sequence of names '
                                  f'(strings), got {warnings!r}')
    return StateEstimate(state, std, tuple(warnings))


def _sequence(value) -> list:
    try:
        return list(value)
    except TypeError:
        return [None]          # not a sequence: refused by the caller


def position_std(estimate: StateEstimate):
    """The largest one-sigma of the position estimate [m] (per vehicle of a batch)."""
    return np.asarray(estimate.std)[POSITION_ROWS].max(axis=0)
