"""mm: a multiple-model fault estimator with fault kinds and a stated false-alarm rate, from
the delayed feedback and the commanded thrusts alone (docs/ESTIMATORS.md derives it).

Residuals: the four channels of channels.FeedbackBatch (roll, pitch and yaw angular
accelerations, vertical acceleration), each measured minus predicted for a healthy vehicle,
with the derivative J_i of the prediction by each rotor's effectiveness. They are summed over
blocks of ``block`` seconds: a block's sum of accelerations from velocity differences is the
velocity change over the block, so its noise does not grow with the block's length.

Hypotheses, each with a common-mode factor c on every rotor (a heavier vehicle, a sagging
battery, a thrust curve off: not a rotor fault): healthy (r = c ΣJ), loss of rotor i (r = c ΣJ +
d_i J_i), loss of rotors i and j together; and, with ``angular_error`` above 0, in each a gain
g on the angular accelerations the rotors' thrusts are predicted to make (the inertias, the
arms or the drag off the vehicle description), its prior g ~ N(0, angular_error^2) one more
row of each block, so the test's degrees of freedom stay the channels less c (unbounded, the
gain would take a loss the controller has answered for an inertia error); with
``coupling_error`` above 0, a correction e_a to each angular channel's inertia coupling
coefficient (roll's (Iy - Iz) / Ix on pitch rate x yaw rate, and its turns), each with its
prior e_a ~ N(0, coupling_error^2) the same way: a vehicle that spins turns the model's
inertia error into an angular acceleration no rotor explains. Each block is a
test of them on its own residuals, whitened by a noise estimated from the data as the run
goes (the difference of consecutive blocks, which a steady fault cancels; never below the
floors): the generalized likelihood
ratio of healthy against the whole bank is the healthy fit's whitened residual, chi-square
with (channels - 1) degrees of freedom (F-distributed for a noise estimated from few blocks),
since every fault of the bank lies in the span of the channels; the threshold is its
quantile at false_alarm_rate x block per block, so false alarms come at false_alarm_rate per
second. Isolation is the bank's best fit: one rotor, or two where the pair fits better by a
chi-square (1) quantile at the same level; once rotors are declared, their model (not healthy)
is what a block must reject for another to be declared. A declared rotor is released
once its loss is insignificant in ``release_blocks`` blocks in a row. With ``isolation_lead``
above 0 a first single rotor is declared only once its fit, summed over the blocks in a row
that reject healthy, leads the next rotor's by that many pair levels (or after
``isolation_blocks`` such blocks): one block at the onset of a small loss under noise often
fits a wrong rotor best.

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
from quad_ftc_ros.core.estimators.channels import CHANNELS, FeedbackBatch, NO_STEP, VERTICAL
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.vehicle import VehicleParams

PAIRS = tuple(itertools.combinations(range(4), 2))
# the channels of angular accelerations (all but the vertical one), as a row mask
ANGULAR = (np.arange(len(CHANNELS)) != VERTICAL).astype(float)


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
    isolation_lead: float = param(0.5, 'how far the best single rotor\'s fit, summed over the '
                                  'rejected blocks in a row, must lead the next one\'s before '
                                  'it is declared, in units of the pair test\'s level; 0: the '
                                  'best of the first rejected block [1]', low=0.0)
    isolation_blocks: int = param(4, 'rejected blocks in a row after which the leading rotor '
                                  'is declared however small its lead', low=1, high=100)
    angular_error: float = param(0.05, 'how far the angular accelerations the rotors make may '
                                 'be off the model\'s, as a share (its inertias, arms or '
                                 'drag off): the prior std of a gain on them that every '
                                 'hypothesis fits; 0: none [1]', low=0.0, high=1.0)
    coupling_error: float = param(0.3, 'how far the inertias\' coupling coefficients '
                                  '((Iy - Iz) / Ix and its turns) may be off the model\'s: '
                                  'the prior std of a correction to each that every '
                                  'hypothesis fits; 0: none [1]', low=0.0, high=10.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('false_alarm_rate', 'block', 'noise_memory', 'memory',
                     'rate_noise_floor', 'velocity_noise_floor', 'release_level'):
            if not getattr(self, name) > 0.0:
                return name, f'must be > 0, got {getattr(self, name)!r}'
        return None


def healthy_threshold(alpha_block: float, dims, dof):
    """The level the healthy hypothesis's whitened residual sum of squares (``dims`` degrees
    of freedom: the channels less the common mode and the declared rotors' parameters)
    exceeds with probability ``alpha_block`` under a healthy vehicle: chi-square for a known
    noise (``dof`` inf), dims x F(dims, dof) for one estimated with ``dof`` degrees of
    freedom; inf where no degree of freedom is left. Floats or arrays of them."""
    dims, dof = np.broadcast_arrays(np.asarray(dims), np.asarray(dof, dtype=float))
    out = np.full(dims.shape, math.inf)
    estimated = (dims >= 1) & np.isfinite(dof)
    known = (dims >= 1) & ~estimated
    if known.any():
        out[known] = stats.chi2.isf(alpha_block, dims[known])
    if estimated.any():
        out[estimated] = dims[estimated] * stats.f.isf(alpha_block, dims[estimated],
                                                       dof[estimated])
    return out if out.ndim else float(out)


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


class MultipleModel(FeedbackBatch):
    """The factory the estimator host calls:
    ``MultipleModel(vehicle, params, control_rate=, delays=)``; with delays (12, B) it is one
    estimator for B vehicles (``batches``), updated with (12, B) feedback and (4, B) thrusts."""

    Params = MmParams
    batches = True
    # 4 s of paper_fig4_dsf, one by one / batched: 1.93 at 4, 3.61 at 8
    batch_from = 4

    def __init__(self, vehicle: VehicleParams, params: MmParams, *, control_rate: float,
                 delays) -> None:
        self.params = params
        self.single = np.ndim(delays) == 1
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
        self.floor = (2.0 * (floors / self.dt) ** 2
                      + (self.block_steps * params.model_error) ** 2)[:, None]
        self.lag = self.lag_of_channel.max(axis=0)
        # blocks in the making at once: those the most delayed channel has yet to finish
        self.slots = self.depth // self.block_steps + 8
        self.reset()

    def reset(self) -> None:
        """Healthy; no history, no noise estimate."""
        self.clear()
        b = self.vehicles
        self.block_id = np.full((self.slots, b), NO_STEP)   # the block each slot holds
        self.block_y = np.zeros((self.slots, 4, b))         # channel sums of the residual
        self.block_j = np.zeros((self.slots, 4, 4, b))      # ... of its derivative by k_i
        self.block_g = np.zeros((self.slots, 4, 4, b))      # ... by the thrust of rotor i
        self.block_n = np.zeros((self.slots, 4, b), dtype=np.int64)
        self.block_c = np.zeros((self.slots, 4, b))         # ... of the coupling's rate product
        self.done = np.full(b, -1)                          # the last block tested
        self.previous_y = np.full((4, b), np.nan)           # the last block's sums
        self.square_sum = np.zeros((4, b))      # forgotten sums of the blocks' differences^2
        self.weight = np.zeros((4, b))          # ... and of their weights, per channel
        self.weight_sq = np.zeros((4, b))
        self.tested = np.zeros(b, dtype=np.int64)       # blocks tested
        self.rejections = np.zeros(b, dtype=np.int64)   # ... of which healthy was rejected
        self.decision = np.zeros((4, b), dtype=np.int64)
        self.quiet = np.zeros((4, b), dtype=np.int64)   # blocks in a row a loss was small
        self.window: list[list] = [[] for _ in range(b)]    # each vehicle's fit's blocks
        self.lead: list[dict] = [{} for _ in range(b)]      # summed gains while isolating
        self.lead_blocks = np.zeros(b, dtype=np.int64)
        self.k_hat, self.std = np.ones((4, b)), np.zeros((4, b))
        self.stuck = np.full((4, b), np.nan)
        self.last_command = np.zeros((4, b))

    def update(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        """The estimate of this step (module docstring)."""
        state = np.asarray(state, dtype=float).reshape(len(STATE_NAMES), -1)
        thrusts = np.broadcast_to(np.asarray(last_thrusts, dtype=float).reshape(4, -1),
                                  (4, self.vehicles))
        k = self.advance(stamp_ns, state, thrusts)
        if k is not None:
            self.last_command = thrusts.copy()
            self._collect(k)
            # every channel has measured the block's last step: test it (a block the
            # feedback skipped, on the wall clock, is passed over, not waited for)
            while True:
                due = k >= (self.done + 2) * self.block_steps - 1 + self.lag
                if not due.any():
                    break
                self.done[due] += 1
                self._test(np.flatnonzero(due))
        out = (self.k_hat.copy(), self.std.copy(), self.decision.copy(), self.stuck.copy())
        return FaultEstimate(*(part[:, 0] for part in out) if self.single else out)

    def _collect(self, k: int) -> None:
        """Add each channel's residual of step ``k`` to the block of the step it describes."""
        seen = self.channels(k)
        index = seen.step // self.block_steps
        channel, vehicle = np.nonzero(seen.ok & (index > self.done))
        if not channel.size:
            return
        predicted, linear, by_speed = self.predict_parts(seen.thrusts, seen.attitude, seen.rates)
        jacobian = self.by_thrust(linear, by_speed, seen.thrusts) * seen.thrusts
        # A stuck thrust s is fitted as s G, G the model's derivative by the thrust: taken at
        # no less than the hover thrust, not at the command (which an active law told of a
        # stuck rotor drives to zero, where J_i / F_i is 0 and the speed's part unbounded)
        by_thrust = self.by_thrust(linear, by_speed,
                                   np.maximum(seen.thrusts, self.vehicle.hover_thrust))
        index = index[channel, vehicle]
        slot = index % self.slots
        fresh = self.block_id[slot, vehicle] != index       # a block's first sample
        if fresh.any():
            s, b = slot[fresh], vehicle[fresh]
            self.block_id[s, b] = index[fresh]
            for sums in (self.block_y, self.block_j, self.block_g, self.block_n,
                         self.block_c):
                sums[s, ..., b] = 0
        jacobian, by_thrust = jacobian[:, channel, vehicle], by_thrust[:, channel, vehicle]
        self.block_y[slot, channel, vehicle] += (seen.measured - predicted)[channel, vehicle]
        self.block_j[slot, channel, :, vehicle] += jacobian.T
        self.block_g[slot, channel, :, vehicle] += by_thrust.T
        self.block_n[slot, channel, vehicle] += 1
        if self.params.coupling_error > 0.0:        # (read only with the correction)
            self.block_c[slot, channel, vehicle] += coupling_products(seen.rates)[channel,
                                                                                  vehicle]

    def _noise(self, cols=None) -> tuple[np.ndarray, np.ndarray]:
        """The block sums' noise variance per channel (4, n) and its degrees of freedom (the
        fewest of the channels') of the vehicles ``cols`` (all by default)."""
        cols = self.columns if cols is None else cols
        weight, weight_sq = self.weight[:, cols], self.weight_sq[:, cols]
        known = np.all(weight > 0.0, axis=0)
        weight, weight_sq = np.where(known, weight, 1.0), np.where(known, weight_sq, 1.0)
        # consecutive blocks share a velocity sample: their difference has 3x the variance
        estimate = np.maximum(self.square_sum[:, cols] / weight / 3.0, self.floor)
        dof = np.min(weight ** 2 / weight_sq, axis=0)
        return np.where(known, estimate, self.floor), np.where(known, dof, math.inf)

    def _test(self, cols: np.ndarray) -> None:
        """The test of the block ``done`` of each vehicle of ``cols``: the noise, then healthy
        against the bank for all at once, then release and fit one by one for the vehicles
        with a rotor declared or healthy rejected (module docstring)."""
        slot = self.done[cols] % self.slots
        present = self.block_id[slot, cols] == self.done[cols]
        self.previous_y[:, cols[~present]] = np.nan     # no neighbour to differ from
        cols, slot = cols[present], slot[present]
        self.block_id[slot, cols] = NO_STEP
        full = self.block_n[slot, :, cols].T == self.block_steps       # (4, n)
        some = full.any(axis=0)
        cols, slot, full = cols[some], slot[some], full[:, some]
        if not cols.size:
            return
        y = self.block_y[slot, :, cols].T
        previous = self.previous_y[:, cols]
        both = full & np.isfinite(previous)
        diff = np.where(both, y - previous, 0.0)
        forget = self.noise_forget
        self.square_sum[:, cols] = np.where(both, forget * self.square_sum[:, cols] + diff ** 2,
                                            self.square_sum[:, cols])
        self.weight[:, cols] = np.where(both, forget * self.weight[:, cols] + 1.0,
                                        self.weight[:, cols])
        self.weight_sq[:, cols] = np.where(both, forget ** 2 * self.weight_sq[:, cols] + 1.0,
                                           self.weight_sq[:, cols])
        self.previous_y[:, cols] = np.where(full, y, np.nan)
        self.tested[cols] += 1
        variance, dof = self._noise(cols)
        scale = np.where(full, 1.0 / np.sqrt(variance), 0.0)      # a row not full: left out
        y = (y * scale).T                                         # (n, 4)
        jac = self.block_j[slot, :, :, cols] * scale.T[:, :, None]    # (n, 4 channels, 4)
        by_thrust = self.block_g[slot, :, :, cols] * scale.T[:, :, None]
        warm = self.tested[cols] > self.warmup_blocks
        declared = np.count_nonzero(self.decision[:, cols], axis=0)
        # the level of each vehicle's test: its channels less the common mode and the
        # declared rotors' parameters (the angular gain brings its prior's row with it)
        threshold = healthy_threshold(self.alpha_block, full.sum(axis=0) - 1 - declared, dof)
        if self.params.angular_error > 0.0:
            y, jac, by_thrust, full = with_priors(y, jac, by_thrust, full, gain_column(jac),
                                                  self.params.angular_error)
        if self.params.coupling_error > 0.0:
            products = self.block_c[slot, :, cols] * scale.T            # (n, 4), whitened
            y, jac, by_thrust, full = with_priors(
                y, jac, by_thrust, full, coupling_columns(products, y.shape[1]),
                self.params.coupling_error)
        healthy = healthy_fit(y, jac)
        alone = (declared > 0) | (warm & (healthy > threshold))
        calm = cols[~alone]
        self.k_hat[:, calm], self.std[:, calm], self.stuck[:, calm] = 1.0, 0.0, np.nan
        for b in calm[self.lead_blocks[calm] > 0]:      # healthy explains it: isolate anew
            self._restart_isolation(b)
        for n in np.flatnonzero(alone):
            rows = full[:, n]
            self._test_one(int(cols[n]), (y[n, rows], jac[n, rows], by_thrust[n, rows]),
                           float(threshold[n]), float(healthy[n]))

    def _test_one(self, b: int, rows, threshold: float, healthy: float) -> None:
        """Vehicle b's block beyond the healthy test: detection, release and fit."""
        decision = self.decision[:, b]
        stuck = tuple(int(i) for i in np.flatnonzero(decision == STUCK))
        declared = tuple(int(i) for i in np.flatnonzero(decision))
        losses = tuple(i for i in declared if i not in stuck)
        # the declared rotors' model
        baseline = hypothesis(*rows, losses, stuck)[0] if declared else healthy
        if self.tested[b] > self.warmup_blocks and len(declared) < 2:
            self._detect(b, rows, declared, losses, stuck, baseline, threshold)
        for i in declared:                      # released once it explains nothing
            without = tuple(j for j in losses if j != i)
            small = (hypothesis(*rows, without, tuple(j for j in stuck if j != i))[0]
                     - baseline) < self.release_level
            self.quiet[i, b] = self.quiet[i, b] + 1 if small else 0
            if self.quiet[i, b] >= self.params.release_blocks:
                self.decision[i, b], self.quiet[i, b] = HEALTHY, 0
        self._fit(b, rows)

    def _detect(self, b: int, rows, declared: tuple[int, ...], losses: tuple[int, ...],
                stuck: tuple[int, ...], baseline: float, threshold: float) -> None:
        """Declare what the block shows beyond the rotors already declared: the model of
        those (healthy when none) is tested against the whole bank; every fault of the bank
        lies in the span of the channels, so that test is the model's whitened residual,
        chi-square (F) with the channels less its parameters as degrees of freedom
        (``baseline``: that model's residual, ``threshold`` its level, inf with no degree of
        freedom left)."""
        if baseline <= threshold:
            return
        self.rejections[b] += 1                 # the model of the declared rotors rejected
        others = [i for i in range(4) if i not in declared]
        gain = {(i,): baseline - hypothesis(*rows, losses + (i,), stuck)[0] for i in others}
        single = max(gain, key=gain.get)
        chosen = single
        if not declared:                        # two at once, if they fit better by enough
            pairs = {}
            for pair in PAIRS:
                rss, theta, _ = hypothesis(*rows, pair, stuck)
                # two losses, each rotor making less: equal losses of two opposite rotors
                # fit as well as a common loss with the other two making more
                if np.all(theta[1:3] < 0.0):
                    pairs[pair] = baseline - rss
            best = max(pairs, key=pairs.get, default=None)
            if best is not None and pairs[best] - gain[single] > self.pair_level:
                chosen = best
            elif self.params.isolation_lead > 0.0:
                chosen = self._leader(b, gain)
                if chosen is None:
                    return
            self._restart_isolation(b)
        self.decision[list(chosen), b] = LOSS
        if not declared:
            self.window[b] = []                 # the fit starts at the declaration

    def _restart_isolation(self, b: int) -> None:
        self.lead[b], self.lead_blocks[b] = {}, 0

    def _leader(self, b: int, gain: dict) -> tuple[int] | None:
        """The single rotor to declare after this rejected block: the best of the gains
        summed over the rejected blocks in a row, once it leads the next by isolation_lead
        pair levels or isolation_blocks blocks have been summed; None before."""
        summed = self.lead[b]
        for key, value in gain.items():
            summed[key] = summed.get(key, 0.0) + value
        self.lead_blocks[b] += 1
        first, second = sorted(summed.values(), reverse=True)[:2]
        if (first - second < self.params.isolation_lead * self.pair_level
                and self.lead_blocks[b] < self.params.isolation_blocks):
            return None
        return max(summed, key=summed.get)

    def _fit(self, b: int, rows) -> None:
        """k_hat, its std and each declared rotor's kind from the last ``memory`` seconds of
        blocks since it was declared."""
        declared = tuple(int(i) for i in np.flatnonzero(self.decision[:, b]))
        self.k_hat[:, b], self.std[:, b], self.stuck[:, b] = 1.0, 0.0, np.nan
        if not declared:
            self.window[b] = []
            return
        self.window[b] = (self.window[b] + [rows])[-self.window_blocks:]
        y, jac, by_thrust = (np.concatenate(part) for part in zip(*self.window[b]))
        if len(declared) == 1:
            self._single(b, declared[0], y, jac, by_thrust)
            return
        # a pair keeps each rotor's kind: two losses, or a loss beside a stuck rotor
        stuck = tuple(i for i in declared if self.decision[i, b] == STUCK)
        losses = tuple(i for i in declared if i not in stuck)
        _, theta, cov = hypothesis(y, jac, by_thrust, losses, stuck)
        for n, i in enumerate(losses):
            self._loss(b, i, theta, cov, 1 + n)
        for n, i in enumerate(stuck):
            self._stuck(b, i, float(theta[1 + len(losses) + n]))

    def _loss(self, b: int, i: int, theta: np.ndarray, cov: np.ndarray, at: int) -> float:
        """k_hat and std of rotor i from a fit whose parameter ``at`` is its loss; returns its
        thrust relative to the others' (above 1: more than a loss allows)."""
        scale = 1.0 + theta[0]
        relative = (1.0 + theta[0] + theta[at]) / scale
        self.std[i, b] = math.sqrt(max(cov[at, at], 0.0)) / abs(scale)
        self.k_hat[i, b] = min(max(relative, 0.0), 1.0)
        self.decision[i, b] = LOSS
        return relative

    def _stuck(self, b: int, i: int, thrust: float) -> None:
        self.decision[i, b] = STUCK
        self.stuck[i, b] = max(thrust, 0.0)
        command = self.last_command[i, b]
        self.k_hat[i, b] = min(max(self.stuck[i, b] / command, 0.0), 1.0) if command > 0.0 else 0.0

    def _single(self, b: int, i: int, y: np.ndarray, jac: np.ndarray,
                by_thrust: np.ndarray) -> None:
        """One declared rotor: a loss, or stuck when its thrust is above its command or a
        stuck thrust fits the window better (module docstring)."""
        loss_rss, theta, cov = hypothesis(y, jac, by_thrust, (i,), ())
        relative = self._loss(b, i, theta, cov, 1)
        stuck_rss, stuck, _ = hypothesis(y, jac, by_thrust, (), (i,))
        above = relative - 1.0 > 3.0 * self.std[i, b]         # more thrust than commanded
        better = (loss_rss - stuck_rss > self.params.kind_margin
                  and stuck_rss * self.params.kind_ratio < loss_rss)
        if (above or better) and stuck[1] > 0.0:
            self._stuck(b, i, float(stuck[1]))


def coupling_products(rates) -> np.ndarray:
    """The rate products the inertias' coupling multiplies in each channel (4, B), CHANNELS
    order: pitch x yaw rate for roll, roll x yaw for pitch, roll x pitch for yaw, none for
    the vertical channel (model.held_input_accelerations), from the Euler rates 3 x (4, B)."""
    droll, dpitch, dyaw = rates
    return np.stack([dpitch[0] * dyaw[0], droll[1] * dyaw[1], droll[2] * dpitch[2],
                     np.zeros_like(droll[3])])


def gain_column(jac: np.ndarray) -> np.ndarray:
    """The angular gain's column (n, 4, 1) of a block's J (n, 4, 4): the angular rows of
    sum J, what the rotors' thrusts are predicted to make of the angular accelerations."""
    return (jac.sum(axis=2) * ANGULAR)[:, :, None]


def coupling_columns(products: np.ndarray, rows: int) -> np.ndarray:
    """The coupling corrections' columns (n, rows, 3): each angular channel's rate products
    (n, 4) (``coupling_products``, summed over the block and whitened) on its own row."""
    own = products[:, :, None] * np.eye(len(CHANNELS))[:, np.flatnonzero(ANGULAR)]
    return np.pad(own, ((0, 0), (0, rows - len(CHANNELS)), (0, 0)))


def with_priors(y: np.ndarray, jac: np.ndarray, by_thrust: np.ndarray, full: np.ndarray,
                columns: np.ndarray, error: float) -> tuple[np.ndarray, ...]:
    """A block's whitened sums (n, R), J (n, R, p), G (n, R, 4) and rows used (R, n) with m
    more parameters that every hypothesis fits: their columns of J (n, R, m) and, below the
    rows, one row each, its prior (x / error ~ N(0, 1)), which every vehicle uses."""
    n, m = len(y), columns.shape[2]
    prior = np.zeros((n, m, jac.shape[2] + m))
    prior[:, np.arange(m), jac.shape[2] + np.arange(m)] = 1.0 / error
    jac = np.concatenate([np.concatenate([jac, columns], axis=2), prior], axis=1)
    return (np.concatenate([y, np.zeros((n, m))], axis=1), jac,
            np.concatenate([by_thrust, np.zeros((n, m, 4))], axis=1),
            np.concatenate([full, np.ones((m, n), dtype=bool)]))


def healthy_fit(y: np.ndarray, jac: np.ndarray) -> np.ndarray:
    """The healthy hypothesis's whitened residual sum of squares of each vehicle (y (n, R),
    J (n, R, 4 + m), the m columns of the parameters every hypothesis fits after the rotors'):
    a common mode on every rotor, and those, fitted in closed form for all at once."""
    common = jac[:, :, :4].sum(axis=2)
    aa, ay = np.sum(common ** 2, axis=1), np.sum(common * y, axis=1)
    if jac.shape[2] == 4:
        c = ay / np.where(aa > 0.0, aa, 1.0)
        return np.sum((y - common * c[:, None]) ** 2, axis=1)
    if jac.shape[2] == 5:
        angular = jac[:, :, 4]
        ab, bb, by = (np.sum(common * angular, axis=1), np.sum(angular ** 2, axis=1),
                      np.sum(angular * y, axis=1))
        # (bb > 0: the prior's row; the determinant > 0 with a common mode, which that row
        # lacks)
        det = np.where(aa > 0.0, aa * bb - ab ** 2, 1.0)
        c = np.where(aa > 0.0, (bb * ay - ab * by) / det, 0.0)
        g = np.where(aa > 0.0, (aa * by - ab * ay) / det, by / bb)
        return np.sum((y - common * c[:, None] - angular * g[:, None]) ** 2, axis=1)
    # more: the normal equations, each parameter's prior row making them regular but the
    # common mode's, which is held at 0 where no row measures it
    columns = np.concatenate([common[:, :, None], jac[:, :, 4:]], axis=2)
    normal = np.swapaxes(columns, 1, 2) @ columns
    right = np.einsum('nrp,nr->np', columns, y)
    none = aa <= 0.0
    normal[none, 0, :], normal[none, :, 0], normal[none, 0, 0], right[none, 0] = 0, 0, 1, 0
    theta = np.linalg.solve(normal, right[:, :, None])[:, :, 0]
    return np.sum((y - np.einsum('nrp,np->nr', columns, theta)) ** 2, axis=1)


def hypothesis(y: np.ndarray, J: np.ndarray, G: np.ndarray, losses: tuple[int, ...],
               stuck: tuple[int, ...]) -> tuple[float, np.ndarray, np.ndarray]:
    """The fit of whitened residuals ``y`` (R,) with a common mode on every rotor not stuck,
    a loss d_i on each of ``losses`` (columns J_i: r = c sum J + d_i J_i), a thrust s_i of
    its own on each of ``stuck`` (r + J_i = s_i G_i: the healthy prediction's share of rotor
    i taken out) and, where J has a fifth column, the angular gain g; parameters (c, d...,
    s..., g)."""
    free = [j for j in range(4) if j not in stuck]
    columns = [J[:, free].sum(axis=1, keepdims=True), J[:, list(losses)], G[:, list(stuck)],
               J[:, 4:]]
    return fit(y + J[:, list(stuck)].sum(axis=1), np.hstack(columns))
