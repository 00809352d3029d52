"""The host of a state estimator: builds it and checks what it returns.

The state-estimator node and the in-process loop both drive a state estimator through this
class, so that what it is given (the samples of the step) and what is made of its estimate
cannot drift apart.
"""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.core.errors import ConfigError, PluginError
from quad_ftc_ros.core.model import STATE_SIZE
from quad_ftc_ros.core.params import VehicleParams
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.state_estimators.registry import STATE_ESTIMATORS, StateEstimatorSpec

# Position entries of the paper order: the controller falls back when their std is too large.
POSITION = (0, 2, 4)


class StateEstimatorError(PluginError):
    """A state estimator raised, or gave a value that cannot be used, at run time."""

    kind = 'state estimator'
    then = 'its last good estimate was held from then on'


class StateEstimatorHost:
    """Drives the state estimator of ``spec``: ``step(stamp, imu, mocap) -> StateEstimate``."""

    def __init__(self, spec: StateEstimatorSpec, vehicle: VehicleParams, *,
                 control_rate: float, initial_state) -> None:
        self.spec = spec
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.estimator = STATE_ESTIMATORS.build(spec, vehicle, control_rate=control_rate,
                                                initial_state=self.initial_state.copy())
        for method in ('update', 'reset'):
            if not callable(getattr(self.estimator, method, None)):
                raise ConfigError('state estimator', spec.name, f'it has no {method}() method')
        self.reset()

    def reset(self) -> None:
        """Start again from the prior."""
        self.estimator.reset()
        self.last = StateEstimate(self.initial_state.copy(), np.zeros(STATE_SIZE), ())

    def step(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        """The estimate of this step; StateEstimatorError when the estimator raised or gave
        something unusable (``last`` keeps the previous, good, estimate)."""
        try:
            out = self.estimator.update(stamp_ns, imu, mocap)
            state, std = (np.asarray(part, dtype=float) for part in out[:2])
            warnings = tuple(str(w) for w in out[2])
        except Exception as exc:  # a plug-in may raise anything
            raise StateEstimatorError(self.spec.name, stamp_ns, f'update raised '
                                      f'{type(exc).__name__}: {exc}') from None
        if state.shape != (STATE_SIZE,) or std.shape != (STATE_SIZE,):
            raise StateEstimatorError(self.spec.name, stamp_ns, f'expected a state and a std '
                                      f'of {STATE_SIZE} entries each')
        if not (np.all(np.isfinite(state)) and np.all(np.isfinite(std))) or np.any(std < 0):
            raise StateEstimatorError(self.spec.name, stamp_ns, f'non-finite estimate or '
                                      f'negative std {list(std)}')
        self.last = StateEstimate(state, std, warnings)
        return self.last


def position_std(estimate: StateEstimate) -> float:
    """The largest one-sigma of the position estimate [m]."""
    return float(np.max(np.asarray(estimate.std)[list(POSITION)]))
