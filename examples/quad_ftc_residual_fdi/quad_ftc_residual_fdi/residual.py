"""residual: rotor losses from the acceleration residuals, each step's solved, then averaged.

A baseline fault estimator for quad_ftc_ros, small enough to read in one sitting. Each step it
differentiates the feedback it is given (the vertical velocity and the three Euler rates) into
four accelerations, predicts them from the thrusts commanded, and solves for the loss
d_i = 1 - k_i of each rotor that explains what the prediction misses:

    measured - predicted = -sum_i d_i F_i b_i      (b_i: rotor i's acceleration per newton)

Four channels, four rotors: one step's residual gives every d_i. Those are averaged with
exponential forgetting (time constant ``memory``): an average of per-step solutions moves
only along the fault's own direction as a fault begins, where a least-squares fit over the
same window would mix the healthy steps' equations with the faulty ones' and show losses on
rotors that have none. A rotor whose average stays above ``threshold`` for ``dwell`` seconds is
declared (code 1), and released below ``release``. Each channel is paired with the command
that acted when its sample was taken (the factory is given the feedback's delays), so delayed
feedback does not read as a fault. What it leaves out: gyroscopic and cross-coupling terms,
the rotor lag, and any common mode (a heavier vehicle reads as four losses).

The package registers it under the entry-point group ``quad_ftc_ros.estimators``
(pyproject.toml), so ``estimator: residual`` in a scenario, or ``--estimator residual``, runs it.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from quad_ftc_ros.api import FaultEstimate, HEALTHY, LOSS

# The feedback's channels differentiated, in the paper's state order (vz, roll, pitch, yaw rates)
CHANNELS = (5, 7, 9, 11)


@dataclasses.dataclass(frozen=True)
class ResidualParams:
    """Decision rule and noise model; times in s."""

    memory: float = 0.1        # [s] time constant of the forgetting
    threshold: float = 0.15    # fitted loss from which a rotor is declared
    release: float = 0.08      # ... and under which a declared rotor is released
    dwell: float = 0.03        # [s] the fit stays past either this long before the decision turns
    noise: float = 0.02        # [N] noise of one step's solved loss times its thrust (sigma)

    def validate(self) -> tuple[str, str] | None:
        """(key, reason) of the first bad value, or None: quad_ftc_ros says it in one line."""
        for name in ('memory', 'dwell', 'noise'):
            if not getattr(self, name) > 0.0:
                return name, f'must be > 0, got {getattr(self, name)!r}'
        if not 0.0 < self.release < self.threshold < 1.0:
            return 'release', 'must be within (0, threshold), and threshold within (0, 1)'
        return None


class Residual:
    """The factory quad_ftc_ros calls: ``Residual(vehicle, params, control_rate=, delays=)``."""

    Params = ResidualParams

    def __init__(self, vehicle, params: ResidualParams, *, control_rate: float, delays):
        self.vehicle, self.params, self.dt = vehicle, params, 1.0 / control_rate
        # steps between a channel's sample and the step that delivers it
        self.lags = [int(round(delays[c] * control_rate)) for c in CHANNELS]
        self.forget = math.exp(-self.dt / params.memory)
        self.dwell_steps = max(1, int(round(params.dwell * control_rate)))
        self.reset()

    def reset(self) -> None:
        """Back to a healthy vehicle with nothing seen."""
        self.previous = None
        self.commands = collections.deque(maxlen=max(self.lags) + 1)
        self.loss = np.zeros(4)                 # the average of the per-step solutions
        self.declared = np.zeros(4, dtype=bool)
        self.pending = np.zeros(4, dtype=int)   # steps the average has disagreed with a decision

    def per_newton(self, state) -> np.ndarray:
        """(4 channels, 4 rotors): each rotor's acceleration per newton of its thrust."""
        v = self.vehicle
        tilt = math.cos(state[6]) * math.cos(state[8])
        return np.array([[tilt / v.mass] * 4,
                         [y / v.inertia_x for y in v.rotor_y],                  # roll
                         [-x / v.inertia_y for x in v.rotor_x],                 # pitch
                         [s * v.drag_coeff / v.thrust_coeff / v.inertia_z      # yaw
                          for s in v.rotor_spin]])

    def update(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        state = np.asarray(state, dtype=float)
        self.commands.appendleft(np.asarray(last_thrusts, dtype=float))
        if self.previous is not None and len(self.commands) > max(self.lags):
            measured = (state[list(CHANNELS)] - self.previous[list(CHANNELS)]) / self.dt
            b = self.per_newton(state)
            # each channel's own command: the one that acted when its sample was taken
            thrust = np.array([self.commands[lag] for lag in self.lags])     # (channel, rotor)
            predicted = np.sum(b * thrust, axis=1)
            predicted[0] -= self.vehicle.gravity
            # least squares: a rotor commanded nothing leaves its loss unobservable (0 here)
            step_loss = np.linalg.lstsq(-b * thrust, measured - predicted, rcond=None)[0]
            self.loss = self.forget * self.loss + (1.0 - self.forget) * step_loss
        self.previous = state
        self._decide(self.loss)
        # sigma of the average: a channel's noise through one step's solution, averaged
        spread = self.params.noise / max(float(np.min(np.abs(last_thrusts))), 0.1)
        std = spread * math.sqrt((1.0 - self.forget) / (1.0 + self.forget))
        return FaultEstimate(np.clip(1.0 - self.loss, 0.0, 1.0), np.full(4, min(std, 1.0)),
                             np.where(self.declared, LOSS, HEALTHY), np.full(4, np.nan))

    def _decide(self, loss: np.ndarray) -> None:
        """Turn a decision once the fit has been past its threshold for the dwell."""
        p = self.params
        disagrees = np.where(self.declared, loss < p.release, loss > p.threshold)
        self.pending = np.where(disagrees, self.pending + 1, 0)
        turn = self.pending >= self.dwell_steps
        self.declared ^= turn
        self.pending[turn] = 0
