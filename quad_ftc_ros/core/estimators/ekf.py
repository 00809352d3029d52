"""ekf: an extended Kalman filter of the four rotors' effectiveness factors, from the delayed
feedback and the commanded thrusts alone (docs/ESTIMATORS.md derives it).

State: k_hat = (k_1..k_4), the effectiveness factors, each a random walk (``process_noise``
[1/sqrt(s)]); ``step`` is always a control step's index, never an effectiveness. Measurements: the
mean angular accelerations of roll, pitch and yaw over one control period, from two consecutive
Euler-rate samples, and the mean vertical acceleration, from two consecutive vz samples. Each
is predicted by the paper's model (eq. 1, 2: the rotors produce k_i F_i of the commanded F_i,
gyroscopic and yaw-drag terms included) for the thrust commanded over that period, so each is
used at the time it describes: a component fed back with a delay of L periods gives, at step
n, the acceleration over [t_(n-L-1), t_(n-L)], driven by the command of t_(n-L-1). The vertical
channel needs the attitude of that period, which the (more delayed) angles give only after the
fact: it is the newest angle sample carried forward with the rates measured since.

Decision: a rotor is declared faulty once 1 - k_hat exceeds ``threshold`` by ``confidence``
standard deviations for ``dwell`` seconds, and healthy again once 1 - k_hat stays below
``release`` for as long. Built with delays (12,) it is the filter of one vehicle
(EffectivenessEkf); with delays (12, B), the same filter for B vehicles stepped as arrays
(EkfBatch: k_hat (4, B), P (B, 4, 4)), each vehicle's numbers those of its filter alone.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quad_ftc_ros.core.estimators.base import FaultEstimate
from quad_ftc_ros.core.estimators.channels import (
    CHANNELS,
    FeedbackBatch,
    FeedbackChannels,
    K_FLOOR,
    OUTPUTS,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.vehicle import VehicleParams


@dataclasses.dataclass(frozen=True)
class EkfParams:
    """The filter's noise model and its decision test."""

    process_noise: float = param(0.5, 'random-walk intensity of each k [1/sqrt(s)]', low=0.0)
    initial_std: float = param(0.02, 'std of each k at the start (healthy) [1]', low=0.0)
    rate_noise: float = param(0.01, 'std of the Euler rates fed back [rad/s]', low=0.0)
    velocity_noise: float = param(0.02, 'std of the velocities fed back [m/s]', low=0.0)
    model_error: float = param(0.5, 'std of what the model misses in an acceleration '
                               '(inertias, mass, wind) [rad/s^2 or m/s^2]', low=0.0)
    threshold: float = param(0.12, 'loss 1 - k_hat from which a rotor may be declared '
                             'faulty [1]', low=0.0, high=1.0)
    confidence: float = param(0.0, 'and by this many standard deviations (0: the loss '
                              'alone decides) [1]', low=0.0)
    release: float = param(0.05, 'loss 1 - k_hat under which a declared rotor is healthy '
                           'again [1]', low=0.0, high=1.0, below='threshold')
    dwell: float = param(0.02, 'how long a decision must hold before it changes [s]', low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('process_noise', 'rate_noise', 'velocity_noise', 'model_error'):
            if not getattr(self, name) > 0.0:
                return name, f'must be > 0, got {getattr(self, name)!r}'
        if not self.initial_std > 0.0:
            return 'initial_std', f'must be > 0, got {self.initial_std!r}'
        if not 0.0 < self.threshold < 1.0:
            return 'threshold', f'must be within (0, 1), got {self.threshold!r}'
        if not 0.0 <= self.release < self.threshold:
            return 'release', f'must be within [0, threshold), got {self.release!r}'
        return None


def measurement_variance(params: EkfParams, output: int, dt: float) -> float:
    """The variance of one channel's acceleration: two fed-back samples' noise over a period,
    and what the model misses."""
    noise = params.velocity_noise if output == 2 else params.rate_noise
    return 2.0 * (noise / dt) ** 2 + params.model_error ** 2


def decide(params: EkfParams, dwell_steps: int, loss, std, faulty, pending):
    """(faulty, pending) after one step of the test: a rotor (or a (4, B) batch of them)
    changes its decision once the change has been wanted for ``dwell_steps`` steps."""
    declare = (loss > params.threshold) & (loss - params.threshold > params.confidence * std)
    release = loss < params.release
    wants = np.where(faulty, ~release, declare)
    pending = np.where(wants != faulty, pending + 1, 0)
    flip = pending >= dwell_steps
    return np.where(flip, wants, faulty), np.where(flip, 0, pending)


class EffectivenessEkf(FeedbackChannels):
    """The factory the estimator host calls:
    ``EffectivenessEkf(vehicle, params, control_rate=, delays=)``; with delays (12, B) it
    builds the EkfBatch of B vehicles (``batches``)."""

    Params = EkfParams
    batches = True
    # From 8 runs a batch costs less than its runs one by one (4 s of paper_fig4_dsf, one by
    # one / batched: 0.63 at 4, 1.34 at 8, 1.85 at 12; 35x per vehicle at 256).
    batch_from = 8

    def __new__(cls, vehicle: VehicleParams, params: EkfParams, *, control_rate: float,
                delays):
        if np.ndim(delays) == 2:
            return EkfBatch(vehicle, params, control_rate=control_rate, delays=delays)
        return super().__new__(cls)

    def __init__(self, vehicle: VehicleParams, params: EkfParams, *, control_rate: float,
                 delays) -> None:
        self.params = params
        self.dwell_steps = max(1, int(round(params.dwell * control_rate)))
        super().__init__(vehicle, control_rate=control_rate, delays=delays)
        self.reset()

    def reset(self) -> None:
        """Healthy, sure of it to ``initial_std``; no history."""
        self.clear()
        self.k_hat = np.ones(4)
        self.P = np.eye(4) * self.params.initial_std ** 2
        self.faulty = np.zeros(4, dtype=bool)
        self.pending = np.zeros(4, dtype=int)      # steps a decision change has held

    def update(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        """The estimate of this step (module docstring)."""
        last = self.step
        step = self.advance(stamp_ns, state, last_thrusts)
        if step is None:             # a stamp within the step already answered
            return self._estimate()
        p = self.params
        self.P += np.eye(4) * p.process_noise ** 2 * self.dt * (step - last)
        for component, output in CHANNELS:
            self._measure(step, component, output)
        self._decide()
        return self._estimate()

    def _estimate(self) -> FaultEstimate:
        return FaultEstimate(self.k_hat.copy(), np.sqrt(np.diag(self.P)), self.faulty.copy())

    def _measure(self, step: int, component: int, output: int) -> None:
        """One scalar update with the channel's acceleration (channels.FeedbackChannels)."""
        seen = self.measurement(step, component, output)
        if seen is None:
            return
        predicted, jacobian = self.predict(self.k_hat, seen.thrusts, seen.attitude, seen.rates,
                                           output)
        variance = measurement_variance(self.params, output, self.dt)
        innovation_variance = float(jacobian @ self.P @ jacobian) + variance
        gain = self.P @ jacobian / innovation_variance
        self.k_hat = np.clip(self.k_hat + gain * (seen.measured - predicted), 0.0, 1.0)
        self.P = self.P - np.outer(gain, jacobian @ self.P)
        self.P = 0.5 * (self.P + self.P.T)

    def _decide(self) -> None:
        """Declare or release each rotor once the test has held for ``dwell``."""
        std = np.sqrt(np.maximum(np.diag(self.P), 0.0))
        self.faulty, self.pending = decide(self.params, self.dwell_steps, 1.0 - self.k_hat,
                                           std, self.faulty, self.pending)


class EkfBatch(FeedbackBatch):
    """EffectivenessEkf of B vehicles, each with its own delays (12, B), stepped as arrays:
    the same scalar updates, channel after channel, each on every vehicle whose channel
    measured this step (the others keep their filter as it was)."""

    Params = EkfParams

    def __init__(self, vehicle: VehicleParams, params: EkfParams, *, control_rate: float,
                 delays) -> None:
        self.params = params
        self.dwell_steps = max(1, int(round(params.dwell * control_rate)))
        super().__init__(vehicle, control_rate=control_rate, delays=delays)
        self.variance = np.array([measurement_variance(params, output, self.dt)
                                  for output in OUTPUTS])
        self.reset()

    def reset(self) -> None:
        """Healthy, sure of it to ``initial_std``; no history."""
        self.clear()
        b = self.vehicles
        self.k_hat = np.ones((4, b))
        self.P = np.repeat(np.eye(4)[None] * self.params.initial_std ** 2, b, axis=0)
        self.faulty = np.zeros((4, b), dtype=bool)
        self.pending = np.zeros((4, b), dtype=int)

    def update(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        """The estimates of this step, (4, B) each."""
        last = self.step
        step = self.advance(stamp_ns, np.asarray(state, dtype=float),
                            np.asarray(last_thrusts, dtype=float))
        if step is None:
            return self._estimate()
        self.P += np.eye(4) * self.params.process_noise ** 2 * self.dt * (step - last)
        seen = self.channels(step)
        for c in range(len(CHANNELS)):
            self._measure(seen, c)
        std = np.sqrt(np.maximum(np.diagonal(self.P, axis1=1, axis2=2).T, 0.0))
        self.faulty, self.pending = decide(self.params, self.dwell_steps, 1.0 - self.k_hat,
                                           std, self.faulty, self.pending)
        return self._estimate()

    def _estimate(self) -> FaultEstimate:
        std = np.sqrt(np.diagonal(self.P, axis1=1, axis2=2).T)      # a new array
        return FaultEstimate(self.k_hat.copy(), std, self.faulty.copy())

    def _measure(self, seen, c: int) -> None:
        """Channel ``c``'s scalar update of every vehicle that measured it."""
        thrusts = seen.thrusts                                  # (4 rotors, 4, B)
        produced = np.maximum(self.k_hat, K_FLOOR)[:, None, :] * thrusts
        predicted, linear, by_speed = self.predict_parts(produced, seen.attitude, seen.rates)
        jacobian = (self.by_thrust(linear, by_speed, produced) * thrusts)[:, c].T   # (B, 4)
        p_j = np.einsum('bij,bj->bi', self.P, jacobian)
        gain = p_j / (np.einsum('bi,bi->b', jacobian, p_j) + self.variance[c])[:, None]
        innovation = seen.measured[c] - predicted[c]
        ok = seen.ok[c]
        k_hat = np.clip(self.k_hat + gain.T * innovation, 0.0, 1.0)
        P = self.P - gain[:, :, None] * np.einsum('bj,bji->bi', jacobian, self.P)[:, None, :]
        self.k_hat = np.where(ok, k_hat, self.k_hat)
        self.P = np.where(ok[:, None, None], 0.5 * (P + np.swapaxes(P, 1, 2)), self.P)
