"""mm: a multiple-model fault estimator with fault kinds and a stated false-alarm rate, from
the delayed feedback and the commanded thrusts alone (docs/ESTIMATORS.md derives it).

Residuals: the four channels of channels.FeedbackChannels (roll, pitch and yaw angular
accelerations, vertical acceleration), each measured minus predicted for a healthy vehicle,
with the derivative J_i of the prediction by each rotor's effectiveness. They are summed over
blocks of ``block`` seconds: a block's sum of accelerations from velocity differences is the
velocity change over the block, so its noise does not grow with the block's length.

Hypotheses, each with a common-mode factor c on every rotor (a heavier vehicle, a sagging
battery, a thrust curve off: not a rotor fault): healthy (r = c ΣJ), loss of rotor i (r = c ΣJ +
d_i J_i), loss of rotors i and j together. Each block is a test of them on its own residuals,
whitened by a noise estimated from the data as the run goes (the difference of consecutive
blocks, which a steady fault cancels; never below the floors): the generalized likelihood
ratio of healthy against the whole bank is the healthy fit's whitened residual, chi-square
with (channels - 1) degrees of freedom (F-distributed for a noise estimated from few blocks),
since every fault of the bank lies in the span of the channels; the threshold is its
quantile at false_alarm_rate x block per block, so false alarms come at false_alarm_rate per
second. Isolation is the bank's best fit: one rotor, or two where the pair fits better by a
chi-square (1) quantile at the same level; once rotors are declared, their model (not healthy)
is what a block must reject for another to be declared. A declared rotor is released
once its loss is insignificant in ``release_blocks`` blocks in a row.

Kind and k_hat: over the last ``memory`` seconds of blocks since a rotor was declared, a loss
(its thrust k times the command) and a stuck thrust (a constant, whatever the command) are
fitted; the rotor is stuck (code 2) when its thrust is above its command (no loss does that) or
the stuck thrust fits the residuals better by ``kind_margin``; else a loss (code 1), which is
also the answer where the two explain the data equally (a command that did not move).
k_hat is relative to the common mode (what the rotor makes of what the others make).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
from scipy import stats

from quad_ftc_ros.core.estimators.base import FaultEstimate, HEALTHY, LOSS, STUCK
from quad_ftc_ros.core.estimators.channels import CHANNELS, FeedbackChannels
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.vehicle import VehicleParams

PAIRS = tuple(itertools.combinations(range(4), 2))
ONES = np.ones(4)


@dataclasses.dataclass(frozen=True)
class MmParams:
    """The test's stated false-alarm rate and the estimator's memories."""

    false_alarm_rate: float = param(1e-3, 'false alarms per second of healthy flight the test '
                                    'is set for [1/s]', low=0.0, high=1.0)
    block: float = param(0.05, 'length of one test block [s]', low=0.0, high=1.0)
    warmup: float = param(0.5, 'no decision before this, while the noise is first '
                          'estimated [s]', low=0.0, high=1.0)
    noise_memory: float = param(2.0, 'memory of the noise estimate [s]', low=0.0)
    rate_noise_floor: float = param(0.002, 'least noise assumed on the Euler rates fed back '
                                    '[rad/s]', low=0.0)
    velocity_noise_floor: float = param(0.004, 'least noise assumed on the velocities fed '
                                        'back [m/s]', low=0.0)
    model_error: float = param(0.2, 'what the model misses in a mean acceleration, the same '
                               'over a block [rad/s^2 or m/s^2]', low=0.0)
    release_level: float = param(0.1, 'a declared rotor\'s loss is insignificant in a block '
                                 'when a healthy rotor would show more this often [1]',
                                 low=0.0, high=1.0)
    release_blocks: int = param(2, 'blocks in a row of an insignificant loss that release a '
                                'rotor', low=1, high=100)
    memory: float = param(0.5, 'memory of the fit of k_hat and of the kind [s]', low=0.0)
    kind_margin: float = param(10.0, 'how much better (chi-square) a stuck thrust must fit '
                               'than a loss to be declared [1]', low=0.0)
    kind_ratio: float = param(4.0, 'and leave at most 1/kind_ratio of the loss\'s residual '
                              '(a thrust that drifts fits neither) [1]', low=1.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('false_alarm_rate', 'block', 'noise_memory', 'memory',
                     'rate_noise_floor', 'velocity_noise_floor', 'release_level'):
            if not getattr(self, name) > 0.0:
                return name, f'must be > 0, got {getattr(self, name)!r}'
        return None


def healthy_threshold(alpha_block: float, dims: int, dof: float) -> float:
    """The level the healthy hypothesis's whitened residual sum of squares (``dims`` degrees
    of freedom: the channels less the common mode) exceeds with probability ``alpha_block``
    under a healthy vehicle: chi-square for a known noise, dims x F(dims, dof) for one
    estimated with ``dof`` degrees of freedom."""
    if not math.isfinite(dof):
        return float(stats.chi2.isf(alpha_block, dims))
    return dims * float(stats.f.isf(alpha_block, dims, dof))


def fit(y: np.ndarray, columns: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Least squares of whitened ``y`` (R,) on ``columns`` (R, p): (residual sum of squares,
    the parameters, their covariance); a rank-deficient fit gives the minimum-norm one."""
    normal = columns.T @ columns
    try:
        cov = np.linalg.inv(normal)
    except np.linalg.LinAlgError:
        cov = np.linalg.pinv(normal)
    theta = cov @ (columns.T @ y)
    residual = y - columns @ theta
    return float(residual @ residual), theta, cov


class MultipleModel(FeedbackChannels):
    """The factory the estimator host calls:
    ``MultipleModel(vehicle, params, control_rate=, delays=)``."""

    Params = MmParams

    def __init__(self, vehicle: VehicleParams, params: MmParams, *, control_rate: float,
                 delays) -> None:
        self.params = params
        super().__init__(vehicle, control_rate=control_rate, delays=delays)
        self.block_steps = max(1, int(round(params.block * control_rate)))
        block_s = self.block_steps * self.dt
        self.alpha_block = params.false_alarm_rate * block_s
        self.warmup_blocks = int(math.ceil(params.warmup / block_s))
        self.noise_forget = math.exp(-block_s / params.noise_memory)
        self.window_blocks = max(1, int(round(params.memory / block_s)))
        self.release_level = float(stats.chi2.isf(params.release_level, 1))
        self.pair_level = float(stats.chi2.isf(self.alpha_block, 1))    # a pair, not a single
        # the block sums' least noise: two velocity samples' noise over dt, and a model error
        # that stays the same over the block
        floors = np.array([params.rate_noise_floor] * 3 + [params.velocity_noise_floor])
        self.floor = 2.0 * (floors / self.dt) ** 2 + (self.block_steps * params.model_error) ** 2
        self.lag = max(self.lags[component] for component, _ in CHANNELS)
        self.reset()

    def reset(self) -> None:
        """Healthy; no history, no noise estimate."""
        self.clear()
        self.blocks: dict[int, dict] = {}
        self.done = -1                          # the last block tested
        self.previous_y: np.ndarray | None = None
        self.square_sum = np.zeros(4)           # forgotten sums of the blocks' differences^2
        self.weight = np.zeros(4)               # ... and of their weights, per channel
        self.weight_sq = np.zeros(4)
        self.tested = 0                         # blocks tested
        self.rejections = 0                     # ... of which healthy was rejected
        self.decision = np.zeros(4, dtype=np.int64)
        self.quiet = np.zeros(4, dtype=int)     # blocks in a row a declared loss was small
        self.window: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []   # the fit's blocks
        self.k_hat, self.std = ONES.copy(), np.full(4, 0.0)
        self.stuck = np.full(4, np.nan)
        self.last_command = np.zeros(4)

    def update(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        """The estimate of this step (module docstring)."""
        k = self.advance(stamp_ns, state, last_thrusts)
        if k is not None:
            self.last_command = np.array(last_thrusts, dtype=float)
            for c, (component, output) in enumerate(CHANNELS):
                self._collect(k, c, component, output)
            # every channel has measured the block's last step: test it (a block the
            # feedback skipped, on the wall clock, is passed over, not waited for)
            while k >= (self.done + 2) * self.block_steps - 1 + self.lag:
                self.done += 1
                block = self.blocks.pop(self.done, None)
                if block is None:
                    self.previous_y = None     # the next block has no neighbour to differ from
                else:
                    self._test(block)
            for stale in [b for b in self.blocks if b <= self.done]:
                del self.blocks[stale]
        return FaultEstimate(self.k_hat.copy(), self.std.copy(), self.decision.copy(),
                             self.stuck.copy())

    def _collect(self, k: int, c: int, component: int, output: int) -> None:
        seen = self.measurement(k, component, output)
        if seen is None:
            return
        predicted, jacobian = self.predict(ONES, seen.thrusts, seen.attitude, seen.rates,
                                           output)
        index = seen.step // self.block_steps
        if index <= self.done:
            return
        block = self.blocks.setdefault(index, {
            'y': np.zeros(4), 'J': np.zeros((4, 4)), 'G': np.zeros((4, 4)),
            'n': np.zeros(4, dtype=int)})
        block['y'][c] += seen.measured - predicted
        block['J'][c] += jacobian
        block['G'][c] += jacobian / np.maximum(seen.thrusts, 1e-6)
        block['n'][c] += 1

    def _noise(self) -> tuple[np.ndarray, float]:
        """The block sums' noise variance per channel and its degrees of freedom (the fewest
        of the channels')."""
        if not np.all(self.weight > 0.0):
            return self.floor, math.inf
        # consecutive blocks share a velocity sample: their difference has 3x the variance
        estimate = self.square_sum / self.weight / 3.0
        dof = float(np.min(self.weight ** 2 / self.weight_sq))
        return np.maximum(estimate, self.floor), dof

    def _test(self, block: dict) -> None:
        """One block's test, release and fit (module docstring)."""
        full = block['n'] == self.block_steps
        if not full.any():
            return
        y = block['y']
        if self.previous_y is not None:
            both = full & np.isfinite(self.previous_y)
            diff = np.where(both, y - self.previous_y, 0.0)
            self.square_sum = np.where(both, self.noise_forget * self.square_sum + diff ** 2,
                                       self.square_sum)
            self.weight = np.where(both, self.noise_forget * self.weight + 1.0, self.weight)
            self.weight_sq = np.where(both, self.noise_forget ** 2 * self.weight_sq + 1.0,
                                      self.weight_sq)
        self.previous_y = np.where(full, y, np.nan)
        self.tested += 1
        variance, dof = self._noise()
        scale = 1.0 / np.sqrt(variance[full])
        rows = (y[full] * scale, block['J'][full] * scale[:, None],
                block['G'][full] * scale[:, None])
        stuck = tuple(int(i) for i in np.flatnonzero(self.decision == STUCK))
        declared = tuple(int(i) for i in np.flatnonzero(self.decision))
        losses = tuple(i for i in declared if i not in stuck)
        baseline = hypothesis(*rows, losses, stuck)[0]      # the declared rotors' model
        if self.tested > self.warmup_blocks and len(declared) < 2:
            self._detect(rows, declared, losses, stuck, baseline, dof)
        for i in declared:                      # released once it explains nothing
            without = tuple(j for j in losses if j != i)
            small = (hypothesis(*rows, without, tuple(j for j in stuck if j != i))[0]
                     - baseline) < self.release_level
            self.quiet[i] = self.quiet[i] + 1 if small else 0
            if self.quiet[i] >= self.params.release_blocks:
                self.decision[i], self.quiet[i] = HEALTHY, 0
        self._fit(rows)

    def _detect(self, rows, declared: tuple[int, ...], losses: tuple[int, ...],
                stuck: tuple[int, ...], baseline: float, dof: float) -> None:
        """Declare what the block shows beyond the rotors already declared: the model of
        those (healthy when none) is tested against the whole bank; every fault of the bank
        lies in the span of the channels, so that test is the model's whitened residual,
        chi-square (F) with the channels less its parameters as degrees of freedom
        (``baseline``: that model's residual)."""
        dims = len(rows[0]) - 1 - len(declared)
        if dims < 1 or baseline <= healthy_threshold(self.alpha_block, dims, dof):
            return
        self.rejections += 1                    # the model of the declared rotors rejected
        others = [i for i in range(4) if i not in declared]
        gain = {(i,): baseline - hypothesis(*rows, losses + (i,), stuck)[0] for i in others}
        single = max(gain, key=gain.get)
        chosen = single
        if not declared:                        # two at once, if they fit better by enough
            pairs = {p: baseline - hypothesis(*rows, p, stuck)[0] for p in PAIRS}
            best = max(pairs, key=pairs.get)
            if pairs[best] - gain[single] > self.pair_level:
                chosen = best
        self.decision[list(chosen)] = LOSS
        if not declared:
            self.window = []                    # the fit starts at the declaration

    def _fit(self, rows: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """k_hat, its std and each declared rotor's kind from the last ``memory`` seconds of
        blocks since it was declared."""
        declared = tuple(int(i) for i in np.flatnonzero(self.decision))
        self.k_hat, self.std, self.stuck = ONES.copy(), np.zeros(4), np.full(4, np.nan)
        if not declared:
            self.window = []
            return
        self.window = (self.window + [rows])[-self.window_blocks:]
        y, J, G = (np.concatenate(part) for part in zip(*self.window))
        if len(declared) == 1:
            self._single(declared[0], y, J, G)
            return
        # a pair keeps each rotor's kind: two losses, or a loss beside a stuck rotor
        stuck = tuple(i for i in declared if self.decision[i] == STUCK)
        losses = tuple(i for i in declared if i not in stuck)
        _, theta, cov = hypothesis(y, J, G, losses, stuck)
        for n, i in enumerate(losses):
            self._loss(i, theta, cov, 1 + n)
        for n, i in enumerate(stuck):
            self._stuck(i, float(theta[1 + len(losses) + n]))

    def _loss(self, i: int, theta: np.ndarray, cov: np.ndarray, at: int) -> float:
        """k_hat and std of rotor i from a fit whose parameter ``at`` is its loss; returns its
        thrust relative to the others' (above 1: more than a loss allows)."""
        scale = 1.0 + theta[0]
        relative = (1.0 + theta[0] + theta[at]) / scale
        self.std[i] = math.sqrt(max(cov[at, at], 0.0)) / abs(scale)
        self.k_hat[i] = min(max(relative, 0.0), 1.0)
        self.decision[i] = LOSS
        return relative

    def _stuck(self, i: int, thrust: float) -> None:
        self.decision[i] = STUCK
        self.stuck[i] = max(thrust, 0.0)
        command = self.last_command[i]
        self.k_hat[i] = min(max(self.stuck[i] / command, 0.0), 1.0) if command > 0.0 else 0.0

    def _single(self, i: int, y: np.ndarray, J: np.ndarray, G: np.ndarray) -> None:
        """One declared rotor: a loss, or stuck when its thrust is above its command or a
        stuck thrust fits the window better (module docstring)."""
        loss_rss, theta, cov = hypothesis(y, J, G, (i,), ())
        relative = self._loss(i, theta, cov, 1)
        stuck_rss, stuck, _ = hypothesis(y, J, G, (), (i,))
        above = relative - 1.0 > 3.0 * self.std[i]          # more thrust than commanded
        better = (loss_rss - stuck_rss > self.params.kind_margin
                  and stuck_rss * self.params.kind_ratio < loss_rss)
        if (above or better) and stuck[1] > 0.0:
            self._stuck(i, float(stuck[1]))


def hypothesis(y: np.ndarray, J: np.ndarray, G: np.ndarray, losses: tuple[int, ...],
               stuck: tuple[int, ...]) -> tuple[float, np.ndarray, np.ndarray]:
    """The fit of whitened residuals ``y`` (R,) with a common mode on every rotor not stuck,
    a loss d_i on each of ``losses`` (columns J_i: r = c sum J + d_i J_i) and a thrust s_i of
    its own on each of ``stuck`` (r + J_i = s_i G_i: the healthy prediction's share of rotor
    i taken out); parameters (c, d..., s...)."""
    free = [j for j in range(4) if j not in stuck]
    columns = [J[:, free].sum(axis=1, keepdims=True), J[:, list(losses)], G[:, list(stuck)]]
    return fit(y + J[:, list(stuck)].sum(axis=1), np.hstack(columns))
