"""Control laws that go wrong in every way a plug-in can, for the tests of quad_ftc_ros."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class Params:
    after: float = 0.5      # [s] when late_nan starts to return nan

    def validate(self):
        return None


class Hover:
    """Hover thrust and no torque: returns the bare efforts, no LawOutput."""

    Params = Params

    def __init__(self, vehicle, params, *, control_rate, xp=None):
        self.vehicle, self.params = vehicle, params

    def reset(self):
        pass

    def update(self, stamp_ns, state, reference, inputs):
        return np.array([self.vehicle.mass * self.vehicle.gravity, 0.0, 0.0, 0.0])


class LateNan(Hover):
    """Hover until ``after`` seconds, nan from then on."""

    def update(self, stamp_ns, state, reference, inputs):
        late = stamp_ns >= self.params.after * 1e9
        return super().update(stamp_ns, state, reference, inputs) * (np.nan if late else 1.0)


class LateRaise(Hover):
    """Hover until ``after`` seconds, then divides by zero."""

    def update(self, stamp_ns, state, reference, inputs):
        if stamp_ns >= self.params.after * 1e9:
            return 1 / 0
        return super().update(stamp_ns, state, reference, inputs)


class Raising(Hover):
    def update(self, stamp_ns, state, reference, inputs):
        raise KeyError('gain table')


class BrokenFactory(Hover):
    def __init__(self, vehicle, params, *, control_rate, xp=None):
        raise RuntimeError('no licence file')


class TwoEfforts(Hover):
    def update(self, stamp_ns, state, reference, inputs):
        return [1.0, 2.0]


class LateRaiseEstimator:
    """A fault estimator that says healthy until ``after`` seconds, then raises."""

    Params = Params

    def __init__(self, vehicle, params, *, control_rate, delays):
        self.params = params

    def reset(self):
        pass

    def update(self, stamp_ns, state, last_thrusts):
        if stamp_ns >= self.params.after * 1e9:
            raise RuntimeError('covariance not positive definite')
        return np.ones(4), np.zeros(4), np.zeros(4, dtype=bool)


class LateRaiseStateEstimator:
    """A state estimator that holds the initial state until ``after`` seconds, then raises."""

    Params = Params

    def __init__(self, vehicle, params, *, control_rate, initial_state):
        self.params, self.state = params, np.asarray(initial_state, dtype=float)

    def reset(self):
        pass

    def update(self, stamp_ns, imu, mocap):
        if stamp_ns >= self.params.after * 1e9:
            raise RuntimeError('covariance not positive definite')
        return self.state, np.full(12, 0.01), ()


class BatchNan(Hover):
    """Hover thrust, in batches too; nan on the second vehicle of a batch (and on a run
    whose reference x is 7.0, the same run flown alone) from ``after`` seconds."""

    supports_batch = True

    def update(self, stamp_ns, state, reference, inputs):
        u = np.zeros((4,) + np.shape(state)[1:])
        u[0] = self.vehicle.mass * self.vehicle.gravity
        if stamp_ns >= self.params.after * 1e9:
            u[:, np.asarray(reference.x) == 7.0] = np.nan
        return u


class NanDecisions(LateRaiseEstimator):
    """k_hat 1 and a decision of nan for every rotor from ``after`` seconds."""

    def update(self, stamp_ns, state, last_thrusts):
        late = stamp_ns >= self.params.after * 1e9
        return np.ones(4), np.zeros(4), np.full(4, np.nan if late else 0.0)


class Slow(LateRaiseEstimator):
    """Healthy, but 50 ms of processor time per step (the period is 5 ms)."""

    def update(self, stamp_ns, state, last_thrusts):
        import time

        start = time.thread_time()
        while time.thread_time() - start < 0.05:
            pass
        return np.ones(4), np.zeros(4), np.zeros(4)


class StringWarnings(LateRaiseStateEstimator):
    """Its warnings a bare string from ``after`` seconds."""

    def update(self, stamp_ns, imu, mocap):
        late = stamp_ns >= self.params.after * 1e9
        return self.state, np.full(12, 0.01), 'mocap_lost' if late else ()


@dataclasses.dataclass(frozen=True)
class BoundedParams:
    gain: float = dataclasses.field(default=0.5, metadata={
        'doc': 'a gain [1]', 'low': 0.0, 'high': 1.0})

    def validate(self):
        return None


class Bounded(Hover):
    """Hover, with a parameter declared within [0, 1] and no validate() of it."""

    Params = BoundedParams
