"""What a fault estimator can measure from the delayed feedback and the commanded thrusts: the
mean angular accelerations of roll, pitch and yaw and the mean vertical acceleration over one
control period, each with the paper model's prediction for a set of effectiveness factors and
its derivative by each (docs/ESTIMATORS.md).

Each is used at the time it describes: at step k a channel gives the acceleration over
[t_(k-L-1), t_(k-L)], driven by the command of t_(k-L-1), with L periods the larger of its
component's delay and the Euler rates' (every channel's prediction needs the rates of its
time, so a channel waits for the most delayed of them). The
vertical channel needs the attitude of that period, which the (more delayed) angles give only
after the fact: it is the newest angle sample carried forward with the rates measured since.
Rotors that lag their commands (motor_time_constant) are predicted with the thrust they make.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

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
from quad_ftc_ros.core.vehicle import lag_shares, VehicleParams
from quad_ftc_ros.core.xp import BATCH

K_FLOOR = 0.02          # the model's k_hat is kept above this (Omega = sqrt(k F / b) at 0)
# The measured channels: (the fed-back component whose difference is the acceleration, the
# index of that acceleration among held_input_accelerations' six outputs).
CHANNELS = ((ROLL_RATE, 3), (PITCH_RATE, 4), (YAW_RATE, 5), (VZ, 2))
COMPONENTS = np.array([component for component, _ in CHANNELS])[:, None]
OUTPUTS = tuple(output for _, output in CHANNELS)
VERTICAL = OUTPUTS.index(2)


def channel_lags(lags) -> np.ndarray:
    """Each channel's delay [periods], CHANNELS order, from the 12 components' (12,) or
    (12, B): its component's, or the Euler rates' where they come later (its model needs the
    rates of its own time)."""
    lags = np.asarray(lags)
    return np.maximum(lags[COMPONENTS[:, 0]], lags[[ROLL_RATE, PITCH_RATE, YAW_RATE]].max(axis=0))


def rotor_lag(vehicle: VehicleParams, dt: float) -> tuple[float, float]:
    """(decay, mean_share) over one period of rotors that lag their commands; (0, 0) for
    rotors that make their command at once."""
    if vehicle.motor_time_constant > 0.0:
        return lag_shares(vehicle.motor_time_constant, dt)
    return 0.0, 0.0


class Measurement(NamedTuple):
    """One channel's acceleration over [t_(j-1), t_j] and what the model makes of it."""

    step: int               # j, the step it ends at
    measured: float         # from two consecutive samples [rad/s^2 or m/s^2]
    thrusts: np.ndarray     # (4,) the thrusts over the period (as the rotors make them) [N]
    attitude: tuple         # mean roll, pitch, yaw over it [rad]
    rates: tuple            # mean Euler rates over it [rad/s]


class FeedbackChannels:
    """The histories of the feedback and the commands, by the step each value describes."""

    def __init__(self, vehicle: VehicleParams, *, control_rate: float, delays) -> None:
        self.vehicle = vehicle
        self.dt = 1.0 / control_rate
        self.period_ns = 1e9 / control_rate
        self.lags = [int(round(float(d) * control_rate)) for d in delays]
        if len(self.lags) != len(STATE_NAMES):
            raise ValueError(f'delays: expected {len(STATE_NAMES)} values')
        # How far back the histories reach: the vertical channel's attitude, carried forward
        # from the angle samples, and one sample before each channel's newest.
        self.depth = max(self.lags) + 3
        self.channel_lags = dict(zip(COMPONENTS[:, 0].tolist(),
                                     channel_lags(self.lags).tolist()))
        # A rotor whose thrust lags its command (motor_time_constant tau): over one period
        # the thrust is command + (start - command) * mean_share, and ends at
        # command + (start - command) * decay, as the plant integrates it.
        self.decay, self.mean_share = rotor_lag(vehicle, self.dt)
        self.clear()

    def clear(self) -> None:
        """No history."""
        self.step = -1
        self.first_stamp: int | None = None
        # value of component c measured at step j: history[c][j]
        self.history: list[dict[int, float]] = [dict() for _ in STATE_NAMES]
        self.commands: dict[int, np.ndarray] = {}
        self.lagged: np.ndarray | None = None     # the thrust commanded as the rotors make it

    def advance(self, stamp_ns: int, state, last_thrusts) -> int | None:
        """Take the step's feedback and command; return the step k, or None for a stamp
        within the step already taken. The step is counted from the stamps, so that an
        odometry lost on the wall clock leaves a gap (the channels that needed it wait for two
        samples in a row again) instead of shifting every later one."""
        k = self._step_of(stamp_ns)
        if k <= self.step:
            return None
        self._forget(self.step, k)
        self.commands[k - 1] = self._as_produced(np.array(last_thrusts, dtype=float),
                                                 k - self.step)
        self.step = k
        for c, value in enumerate(state):
            self.history[c][k - self.lags[c]] = float(value)
        return k

    def measurement(self, k: int, component: int, output: int) -> Measurement | None:
        """The mean acceleration over [t_(j-1), t_j] of ``component``, with j the newest
        step it describes; None while a sample it needs is missing."""
        j = k - self.channel_lags[component]
        values = self.history[component]
        if j - 1 not in values or j not in values or j - 1 not in self.commands:
            return None
        rates = self._rates(j - 1, j)
        attitude = self._attitude(k, j - 1, j) if output == 2 else (0.0, 0.0, 0.0)
        if rates is None or attitude is None:
            return None
        return Measurement(j, (values[j] - values[j - 1]) / self.dt, self.commands[j - 1],
                           attitude, rates)

    def _step_of(self, stamp_ns: int) -> int:
        """The step of a stamp, counted from the first one."""
        if self.first_stamp is None:
            self.first_stamp = stamp_ns
        return int(round((stamp_ns - self.first_stamp) / self.period_ns))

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

    def _forget(self, last: int, k: int) -> None:
        """Drop what no channel will read again from step ``k`` on: the steps before
        ``k - depth`` (those of steps ``last + 1 .. k``, one per step without a gap)."""
        for stale in range(max(last - self.depth, -self.depth - 1), k - self.depth):
            for values in self.history:
                values.pop(stale, None)
            self.commands.pop(stale, None)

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

    def predict(self, k_hat: np.ndarray, thrusts: np.ndarray, attitude, rates,
                output: int) -> tuple[float, np.ndarray]:
        """The model's acceleration ``output`` for the effectiveness factors ``k_hat``, and
        its derivative by each of them: linear in the produced thrusts P_i = k_i F_i but for
        the gyroscopic term, through Omega_bar = sum of s_i sqrt(P_i / b)."""
        v = self.vehicle
        layout = v.layout
        produced = np.maximum(k_hat, K_FLOOR) * thrusts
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


NO_STEP = np.iinfo(np.int64).min      # a ring slot that holds no step



class Channels(NamedTuple):
    """The four channels' accelerations over [t_(j-1), t_j] for each vehicle of a batch, in
    CHANNELS order (the first axis) and by vehicle (the last); where ``ok`` is False a sample
    it needs is missing and the rest is meaningless."""

    ok: np.ndarray          # (4, B) bool
    step: np.ndarray        # (4, B) j, the step each ends at
    measured: np.ndarray    # (4, B) [rad/s^2 or m/s^2]
    thrusts: np.ndarray     # (4 rotors, 4, B) [N]
    attitude: tuple         # 3 x (4, B) [rad]: the vertical channel's; 0 for the others
    rates: tuple            # 3 x (4, B) [rad/s]


class FeedbackBatch:
    """FeedbackChannels for B vehicles stepped together, each with its own delays (12, B):
    the same measurements, from histories kept in rings by step (a slot holds the step it was
    written for, so a sample lost on the wall clock reads as missing) instead of dicts."""

    def __init__(self, vehicle: VehicleParams, *, control_rate: float, delays) -> None:
        self.vehicle = vehicle
        self.dt = 1.0 / control_rate
        self.period_ns = 1e9 / control_rate
        delays = np.asarray(delays, dtype=float)
        if delays.shape[:1] != (len(STATE_NAMES),):
            raise ValueError(f'delays: expected {len(STATE_NAMES)} values')
        self.lags = np.rint(delays.reshape(len(STATE_NAMES), -1) * control_rate).astype(np.int64)
        self.vehicles = self.lags.shape[1]
        self.columns = np.arange(self.vehicles)
        self.depth = int(self.lags.max()) + 3         # as FeedbackChannels.depth
        self.size = self.depth + 1                    # slots: steps k - depth .. k
        self.lag_of_channel = channel_lags(self.lags)      # (4, B)
        self.decay, self.mean_share = rotor_lag(vehicle, self.dt)
        self.clear()

    def clear(self) -> None:
        """No history."""
        self.step = -1
        self.first_stamp: int | None = None
        shape = (len(STATE_NAMES), self.size, self.vehicles)
        self.values = np.zeros(shape)
        self.held = np.full(shape, NO_STEP)
        self.commands = np.zeros((self.size, 4, self.vehicles))
        self.command_step = np.full(self.size, NO_STEP)
        self.lagged: np.ndarray | None = None

    def advance(self, stamp_ns: int, state: np.ndarray, last_thrusts: np.ndarray) -> int | None:
        """FeedbackChannels.advance for (12, B) feedback and (4, B) thrusts."""
        k = self._step_of(stamp_ns)
        if k <= self.step:
            return None
        slot = (k - 1) % self.size
        self.commands[slot] = self._as_produced(last_thrusts, k - self.step)
        self.command_step[slot] = k - 1
        self.step = k
        steps = k - self.lags
        rows = np.arange(len(STATE_NAMES))[:, None]
        self.values[rows, steps % self.size, self.columns] = state
        self.held[rows, steps % self.size, self.columns] = steps
        return k

    _step_of = FeedbackChannels._step_of
    _as_produced = FeedbackChannels._as_produced     # (4, B) commands, elementwise

    def _has(self, component: int, steps: np.ndarray) -> np.ndarray:
        return self.held[component, steps % self.size, self.columns] == steps

    def _value(self, component: int, steps: np.ndarray) -> np.ndarray:
        return self.values[component, steps % self.size, self.columns]

    def channels(self, k: int) -> Channels:
        """FeedbackChannels.measurement of every channel and vehicle at step ``k``."""
        j = k - self.lag_of_channel
        first = j - 1
        ok = (self._has(COMPONENTS, first) & self._has(COMPONENTS, j)
              & (self.command_step[first % self.size] == first))
        rates = []
        for c in (ROLL_RATE, PITCH_RATE, YAW_RATE):
            ok &= self._has(c, first) & self._has(c, j)
            rates.append(0.5 * (self._value(c, first) + self._value(c, j)))
        vertical, vertical_ok = self._attitude(k, first[VERTICAL], j[VERTICAL])
        ok[VERTICAL] &= vertical_ok
        attitude = []
        for angle in vertical:
            part = np.zeros(j.shape)
            part[VERTICAL] = angle
            attitude.append(part)
        measured = (self._value(COMPONENTS, j) - self._value(COMPONENTS, first)) / self.dt
        thrusts = np.moveaxis(self.commands[first % self.size, :, self.columns], -1, 0)
        return Channels(ok, j, measured, thrusts, tuple(attitude), tuple(rates))

    def _attitude(self, k: int, first: np.ndarray, last: np.ndarray) -> tuple[tuple, np.ndarray]:
        """FeedbackChannels._attitude: the newest angle sample carried forward with the rates,
        over as many periods as each vehicle's angle is older than the step."""
        ok = np.ones(self.vehicles, dtype=bool)
        out = []
        for angle, rate in ((ROLL, ROLL_RATE), (PITCH, PITCH_RATE), (YAW, YAW_RATE)):
            newest = k - self.lags[angle]
            ends = []
            for step in (first, last):
                base = np.minimum(step, newest)
                ok &= self._has(angle, base)
                value = self._value(angle, base)
                span = step - base
                for t in range(int(span.max())):
                    i = base + t
                    active = t < span
                    ok &= ~active | (self._has(rate, i) & self._has(rate, i + 1))
                    value = value + np.where(active, 0.5 * self.dt * (
                        self._value(rate, i) + self._value(rate, i + 1)), 0.0)
                ends.append(value)
            out.append(0.5 * (ends[0] + ends[1]))
        return tuple(out), ok

    def predict(self, thrusts: np.ndarray, attitude, rates) -> tuple[np.ndarray, np.ndarray]:
        """FeedbackChannels.predict of healthy rotors for every channel of ``channels``:
        thrusts (4 rotors, 4, B), attitude and rates 3 x (4, B); the accelerations (4, B) and
        their derivatives by each k_i (4 rotors, 4, B)."""
        predicted, linear, by_speed = self.predict_parts(thrusts, attitude, rates)
        return predicted, self.by_thrust(linear, by_speed, thrusts) * thrusts

    def by_thrust(self, linear: np.ndarray, by_speed: np.ndarray, at: np.ndarray) -> np.ndarray:
        """The derivative of predict_parts' accelerations by each rotor's thrust, taken at the
        thrusts ``at``."""
        return linear + by_speed / (2.0 * np.sqrt(self.vehicle.thrust_coeff
                                                  * np.maximum(at, 1e-9)))

    def predict_parts(self, thrusts: np.ndarray, attitude, rates
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The accelerations of ``predict``, linear in each rotor's thrust F_i (its part, 4
        rotors x (4, B)) but for the gyroscopic term, which is linear in its speed sqrt(F_i /
        b) (that part, the same shape)."""
        v = self.vehicle
        layout = v.layout
        efforts = allocation(thrusts, v)
        omega = residual_rotor_speed(thrusts, v, BATCH)
        outputs = held_input_accelerations(v, *efforts, omega, BATCH)(*attitude, *rates)
        predicted = np.stack([outputs[output][c] for c, output in enumerate(OUTPUTS)])
        roll, pitch, _ = attitude
        droll, dpitch, _ = rates
        by_thrust = np.empty(thrusts.shape)
        by_thrust[:, 0] = np.reshape(layout.roll, (4, 1)) * (v.arm_length / v.inertia_x)
        by_thrust[:, 1] = np.reshape(layout.pitch, (4, 1)) * (v.arm_length / v.inertia_y)
        by_thrust[:, 2] = np.reshape(layout.spin, (4, 1)) * (v.drag_coeff / v.thrust_coeff
                                                              / v.inertia_z)
        by_thrust[:, 3] = np.cos(roll[VERTICAL]) * np.cos(pitch[VERTICAL]) / v.mass
        by_omega = np.zeros(droll.shape)
        by_omega[0] = -v.rotor_inertia * dpitch[0] / v.inertia_x
        by_omega[1] = v.rotor_inertia * droll[1] / v.inertia_y
        return predicted, by_thrust, by_omega * np.reshape(layout.spin, (4, 1, 1))
