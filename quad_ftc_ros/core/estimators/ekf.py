"""ekf: an extended Kalman filter of the four rotors' effectiveness factors, from the delayed
feedback and the commanded thrusts alone (docs/ESTIMATORS.md derives it).

State: k = (k_1..k_4), each a random walk (``process_noise`` [1/sqrt(s)]). Measurements: the
mean angular accelerations of roll, pitch and yaw over one control period, from two consecutive
Euler-rate samples, and the mean vertical acceleration, from two consecutive vz samples. Each
is predicted by the paper's model (eq. 1, 2: the rotors produce k_i F_i of the commanded F_i,
gyroscopic and yaw-drag terms included) for the thrust commanded over that period, so each is
used at the time it describes: a component fed back with a delay of L periods gives, at step k,
the acceleration over [t_(k-L-1), t_(k-L)], driven by the command of t_(k-L-1). The vertical
channel needs the attitude of that period, which the (more delayed) angles give only after the
fact: it is the newest angle sample carried forward with the rates measured since.

Decision: a rotor is declared faulty once 1 - k_hat exceeds ``threshold`` by ``confidence``
standard deviations for ``dwell`` seconds, and healthy again once 1 - k_hat stays below
``release`` for as long. The filter runs one vehicle; a batch runs one per vehicle
(host.EstimatorBatch).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_ftc_ros.core.estimators.base import FaultEstimate
from quad_ftc_ros.core.model import (
    allocation,
    held_input_accelerations,
    PITCH,
    PITCH_RATE,
    residual_rotor_speed,
    ROLL,
    ROLL_RATE,
    STATE_NAMES,
    VZ,
    YAW,
    YAW_RATE,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.vehicle import lag_shares, VehicleParams

K_FLOOR = 0.02          # the model's k is kept above this (Omega = sqrt(k F / b) at k = 0)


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


# The measured channels: (the fed-back component whose difference is the acceleration, the
# index of that acceleration among held_input_accelerations' six outputs).
CHANNELS = ((ROLL_RATE, 3), (PITCH_RATE, 4), (YAW_RATE, 5), (VZ, 2))


class EffectivenessEkf:
    """The factory the estimator host calls:
    ``EffectivenessEkf(vehicle, params, control_rate=, delays=)``."""

    Params = EkfParams

    def __init__(self, vehicle: VehicleParams, params: EkfParams, *, control_rate: float,
                 delays) -> None:
        self.vehicle, self.params = vehicle, params
        self.dt = 1.0 / control_rate
        self.period_ns = 1e9 / control_rate
        self.lags = [int(round(float(d) * control_rate)) for d in delays]
        if len(self.lags) != len(STATE_NAMES):
            raise ValueError(f'delays: expected {len(STATE_NAMES)} values')
        # How far back the histories reach: the vertical channel's attitude, carried forward
        # from the angle samples, and one sample before each channel's newest.
        self.depth = max(self.lags) + 3
        self.dwell_steps = max(1, int(round(params.dwell * control_rate)))
        # A rotor whose thrust lags its command (motor_time_constant tau): over one period
        # the thrust is command + (start - command) * mean_share, and ends at
        # command + (start - command) * decay, as the plant integrates it.
        self.decay, self.mean_share = (lag_shares(vehicle.motor_time_constant, self.dt)
                                       if vehicle.motor_time_constant > 0.0 else (0.0, 0.0))
        self.reset()

    def reset(self) -> None:
        """Healthy, sure of it to ``initial_std``; no history."""
        self.k = np.ones(4)
        self.P = np.eye(4) * self.params.initial_std ** 2
        self.step = -1
        self.first_stamp: int | None = None
        # value of component c measured at step j: history[c][j]
        self.history: list[dict[int, float]] = [dict() for _ in STATE_NAMES]
        self.commands: dict[int, np.ndarray] = {}
        self.lagged: np.ndarray | None = None     # the thrust commanded as the rotors make it
        self.faulty = np.zeros(4, dtype=bool)
        self.pending = np.zeros(4, dtype=int)      # steps a decision change has held

    def update(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        """The estimate of this step (module docstring). The step is counted from the stamps,
        so that an odometry lost on the wall clock leaves a gap (the channels that needed it
        wait for two samples in a row again) instead of shifting every later one."""
        if self.first_stamp is None:
            self.first_stamp = stamp_ns
        k = int(round((stamp_ns - self.first_stamp) / self.period_ns))
        if k <= self.step:           # a stamp within the step already answered
            return self._estimate()
        p = self.params
        self.P += np.eye(4) * p.process_noise ** 2 * self.dt * (k - self.step)
        self._forget(self.step, k)
        self.commands[k - 1] = self._as_produced(np.array(last_thrusts, dtype=float),
                                                 k - self.step)
        self.step = k
        for c, value in enumerate(state):
            self.history[c][k - self.lags[c]] = float(value)
        for component, output in CHANNELS:
            self._measure(k, component, output)
        self._decide()
        return self._estimate()

    def _as_produced(self, command: np.ndarray, periods: int) -> np.ndarray:
        """The mean thrust over the period of ``command`` of rotors that lag their commands
        (the command itself when they do not); a gap of ``periods`` holds the command."""
        if self.decay == 0.0:
            return command
        if self.lagged is None:
            self.lagged = command.copy()          # settled on the first command heard
        mean = command + (self.lagged - command) * self.mean_share
        self.lagged = command + (self.lagged - command) * self.decay ** periods
        return mean

    def _estimate(self) -> FaultEstimate:
        return FaultEstimate(self.k.copy(), np.sqrt(np.diag(self.P)), self.faulty.copy())

    def _forget(self, last: int, k: int) -> None:
        """Drop what no channel will read again from step ``k`` on: the steps before
        ``k - depth`` (those of steps ``last + 1 .. k``, one per step without a gap)."""
        for stale in range(max(last - self.depth, -self.depth - 1), k - self.depth):
            for values in self.history:
                values.pop(stale, None)
            self.commands.pop(stale, None)

    def _measure(self, k: int, component: int, output: int) -> None:
        """One scalar update: the mean acceleration over [t_(j-1), t_j] of ``component``,
        with j the newest step it describes."""
        j = k - self.lags[component]
        values = self.history[component]
        if j - 1 not in values or j not in values or j - 1 not in self.commands:
            return
        rates = self._rates(j - 1, j)
        attitude = self._attitude(k, j - 1, j) if output == 2 else (0.0, 0.0, 0.0)
        if rates is None or attitude is None:
            return
        measured = (values[j] - values[j - 1]) / self.dt
        thrusts = self.commands[j - 1]
        predicted, jacobian = self._predict(self.k, thrusts, attitude, rates, output)
        noise = (self.params.velocity_noise if output == 2 else self.params.rate_noise)
        variance = 2.0 * (noise / self.dt) ** 2 + self.params.model_error ** 2
        innovation_variance = float(jacobian @ self.P @ jacobian) + variance
        gain = self.P @ jacobian / innovation_variance
        self.k = np.clip(self.k + gain * (measured - predicted), 0.0, 1.0)
        self.P = self.P - np.outer(gain, jacobian @ self.P)
        self.P = 0.5 * (self.P + self.P.T)

    def _rates(self, first: int, last: int) -> tuple[float, float, float] | None:
        """Mean Euler rates (roll, pitch, yaw) over [t_first, t_last], None if unknown."""
        out = []
        for c in (ROLL_RATE, PITCH_RATE, YAW_RATE):
            values = self.history[c]
            if first not in values or last not in values:
                return None
            out.append(0.5 * (values[first] + values[last]))
        return tuple(out)

    def _attitude(self, k: int, first: int, last: int) -> tuple[float, float, float] | None:
        """Mean roll, pitch, yaw over [t_first, t_last]: each the newest angle sample at or
        before the step, carried forward with the rates measured since (trapezoid)."""
        out = []
        for angle, rate in ((ROLL, ROLL_RATE), (PITCH, PITCH_RATE), (YAW, YAW_RATE)):
            samples, rates = self.history[angle], self.history[rate]
            newest = k - self.lags[angle]
            ends = []
            for step in (first, last):
                base = min(step, newest)
                if base not in samples:
                    return None
                value = samples[base]
                for i in range(base, step):
                    if i not in rates or i + 1 not in rates:
                        return None
                    value += 0.5 * self.dt * (rates[i] + rates[i + 1])
                ends.append(value)
            out.append(0.5 * (ends[0] + ends[1]))
        return tuple(out)

    def _predict(self, k: np.ndarray, thrusts: np.ndarray, attitude, rates,
                 output: int) -> tuple[float, np.ndarray]:
        """The model's acceleration ``output`` for effectiveness ``k``, and its derivative by
        each k_i: linear in the produced thrusts P_i = k_i F_i but for the gyroscopic term,
        through Omega_bar = sum of s_i sqrt(P_i / b)."""
        v = self.vehicle
        layout = v.layout
        produced = np.maximum(k, K_FLOOR) * thrusts
        efforts = allocation(produced, v)
        omega = residual_rotor_speed(produced, v)
        predicted = held_input_accelerations(v, *efforts, omega)(*attitude, *rates)[output]
        droll, dpitch, _ = rates
        if output == 3:
            by_thrust = np.array(layout.roll) * v.arm_length / v.inertia_x
            by_omega = -v.rotor_inertia * dpitch / v.inertia_x
        elif output == 4:
            by_thrust = np.array(layout.pitch) * v.arm_length / v.inertia_y
            by_omega = v.rotor_inertia * droll / v.inertia_y
        elif output == 5:
            by_thrust = (np.array(layout.spin) * v.drag_coeff / v.thrust_coeff
                         / v.inertia_z)
            by_omega = 0.0
        else:
            roll, pitch, _ = attitude
            by_thrust = np.full(4, math.cos(roll) * math.cos(pitch) / v.mass)
            by_omega = 0.0
        omega_by_thrust = np.array(layout.spin) / (
            2.0 * np.sqrt(v.thrust_coeff * np.maximum(produced, 1e-9)))
        return predicted, (by_thrust + by_omega * omega_by_thrust) * thrusts

    def _decide(self) -> None:
        """Declare or release each rotor once the test has held for ``dwell``."""
        p = self.params
        loss = 1.0 - self.k
        std = np.sqrt(np.maximum(np.diag(self.P), 0.0))
        declare = (loss > p.threshold) & (loss - p.threshold > p.confidence * std)
        release = loss < p.release
        wants = np.where(self.faulty, ~release, declare)
        changing = wants != self.faulty
        self.pending = np.where(changing, self.pending + 1, 0)
        flip = self.pending >= self.dwell_steps
        self.faulty = np.where(flip, wants, self.faulty)
        self.pending = np.where(flip, 0, self.pending)

