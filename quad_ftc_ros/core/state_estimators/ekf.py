"""``ekf``: an error-state Kalman filter of the vehicle's pose from an IMU and motion capture
(derived in docs/STATE_ESTIMATION.md).

Nominal state: position p and velocity v in ``world``, attitude R (base_link to world), gyro
bias b_g and accelerometer bias b_a; error state (15): dp, dv, dtheta (a small rotation in the
body frame, R_true = R Exp(dtheta)), db_g, db_a. Each IMU sample (stamped at the end of the
interval it closes) moves the nominal state: w = gyro - b_g, f = accel - b_a, R <- R Exp(w dt),
a = R f + g, p <- p + v dt + a dt^2 / 2, v <- v + a dt. The covariance moves once per step,
by the transition over the step's samples (``_interval``). Each mocap pose is fused at the time
it describes: the filter keeps its state after every step over ``history`` seconds, goes back
to the one at or before the pose's stamp (and through the samples to that stamp), fuses the
pose there (position and attitude residuals, innovation gate), and carries the fusion's
correction forward through the states since (latency included): each later state moves by the
correction's transport dx_j = Phi dx and its covariance by Phi (P+ - P-) Phi^T, Phi the product
of the transitions stored when the state was propagated. That is the full re-propagation to
first order in the correction (the transitions are not re-linearized about the corrected
states) at a fraction of its cost. The first pose places the prior's position and attitude (on
a rig the scenario's initial state is a guess); its velocity and the biases start from the
prior, and the states since are propagated again from it (a jump of the prior is not small).
The arithmetic on the matrices is core/state_estimators/kernels.py's (compiled), shared with
the batch (ekf_batch).

Sensor warnings: ``mocap_lost`` (no pose fused for ``mocap_timeout``), ``mocap_frozen`` (a frozen
pose, not fused), ``mocap_rejected`` (a pose outside the gate), ``mocap_late`` (older than the
history), ``imu_lost`` (no sample for ``imu_timeout``), ``imu_frozen`` (a frozen sample, not
used). A sample is frozen when it repeats the previous one exactly although the sensor's
samples have been varying (the recent mean change between them above ``frozen_change``): a
noisy sensor or a vehicle in motion does not repeat itself, while a noise-free sensor on a
vehicle at rest does, and its repeats are good data. A refused pose's warning holds until a
pose is fused again, a frozen sample's until a sample is used.
Without a pose the estimate dead-reckons on the IMU and its covariance widens; once
``mocap_lost`` is raised the gate is open for the next pose (a filter that has drifted must not
lock its fixes out). Without an IMU sample the estimate is the newest one, held: its std grows
with the time since that sample as an unknown acceleration ``lost_accel`` (and angular
acceleration ``lost_angular_accel``) would move the vehicle, so a held estimate goes stale for
the controller's fallback (position 1-sigma over 0.2 m 0.2 s after the last sample, by the
defaults) instead of being flown on as if fresh.
"""

from __future__ import annotations

import dataclasses
import math
import operator

import numpy as np

from quad_ftc_ros.core.frames import (
    euler_rates_to_body_rates,
    quaternion_to_euler,
    rotation_matrix,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.state_estimators import kernels
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.state_estimators.ekf_batch import InertialEkfBatch
from quad_ftc_ros.core.timebase import NS_PER_S, seconds_to_ns
from quad_ftc_ros.core.vehicle import VehicleParams


@dataclasses.dataclass(frozen=True)
class InertialEkfParams:
    """The filter's noise model, prior, gate and timeouts (SI units)."""

    gyro_noise: float = param(0.005, 'gyro white noise, std per sample [rad/s]', low=0.0)
    accel_noise: float = param(0.05, 'accelerometer white noise, std per sample [m/s^2]',
                               low=0.0)
    gyro_bias_walk: float = param(0.002, 'gyro bias random walk [rad/s/sqrt(s)]', low=0.0)
    accel_bias_walk: float = param(0.02, 'accelerometer bias random walk [m/s^2/sqrt(s)]',
                                   low=0.0)
    position_noise: float = param(0.001, 'mocap position noise, std per axis [m]', low=0.0)
    attitude_noise: float = param(0.002, 'mocap attitude noise, std per axis [rad]', low=0.0)
    initial_position_std: float = param(0.05, 'prior std of the position [m]', low=0.0)
    initial_velocity_std: float = param(0.1, 'prior std of the velocity [m/s]', low=0.0)
    initial_attitude_std: float = param(0.05, 'prior std of the attitude [rad]', low=0.0)
    initial_gyro_bias_std: float = param(0.02, 'prior std of the gyro bias [rad/s]', low=0.0)
    initial_accel_bias_std: float = param(0.2, 'prior std of the accelerometer bias [m/s^2]',
                                          low=0.0)
    gate: float = param(30.0, 'innovation gate: a pose whose NIS (6 dof) exceeds it is '
                        'rejected [1]', low=0.0)
    history: float = param(0.25, 'how far back a pose may be fused [s]', low=0.0)
    mocap_timeout: float = param(0.05, 'no pose fused for this long raises mocap_lost [s]',
                                 low=0.0)
    imu_timeout: float = param(0.02, 'no IMU sample for this long of stamp time (the '
                               'samples\' clock) raises imu_lost [s]',
                               low=0.0)
    lost_accel: float = param(10.0, 'without an IMU sample the held estimate allows this '
                              'acceleration: its position std grows as a t^2 / 2 [m/s^2]',
                              low=0.0)
    lost_angular_accel: float = param(50.0, 'and this angular acceleration: its attitude std '
                                      'grows as a t^2 / 2, its rates\' as a t [rad/s^2]',
                                      low=0.0)
    frozen_change: float = param(1e-9, 'a sample that repeats the previous one is frozen when '
                                 'the mean change between the sensor\'s recent samples '
                                 'exceeds this [SI units of the sensor]', low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (math.isfinite(value) and value >= 0.0):
                return field.name, f'must be a finite number >= 0, got {value!r}'
        if self.position_noise <= 0.0 or self.attitude_noise <= 0.0:
            return 'position_noise', 'the mocap noise must be > 0 (the update divides by it)'
        for name in ('mocap_timeout', 'imu_timeout'):
            if getattr(self, name) <= 0.0:
                return name, (f'must be > 0 s (0 would say the sensor is lost at every step), '
                              f'got {getattr(self, name)!r}')
        return None


class RepeatWatch:
    """Whether a sensor's sample is frozen: it repeats the previous one exactly although the
    sensor's samples have been varying. The variation is the mean absolute change between
    consecutive samples (largest channel), averaged over about ``1 / WEIGHT`` samples and
    not updated by repeats (a long freeze does not teach it that the sensor is still)."""

    WEIGHT = 0.1

    def __init__(self, threshold: float) -> None:
        self.threshold = threshold
        self.previous: tuple[float, ...] | None = None
        self.change = 0.0

    def frozen(self, values: tuple[float, ...]) -> bool:
        """Take a sample; True when it is frozen."""
        previous, self.previous = self.previous, values
        if previous is None:
            return False
        step = max(map(abs, map(operator.sub, values, previous)))
        if step == 0.0:
            return self.change > self.threshold
        self.change += self.WEIGHT * (step - self.change)
        return False


def _quaternion_matrix(quat) -> np.ndarray:
    x, y, z, w = quat
    return np.array(rotation_matrix(*quaternion_to_euler((x, y, z, w))))


class _Node:
    """The filter at the end of a step's samples (or at a pose's stamp): nominal state,
    covariance, the samples that led here (the last may span beyond ``stamp``), the error
    state's transition over them (None at the first node), and how many of the filter's
    corrections it has had (``seen``: those numbered below)."""

    __slots__ = ('stamp', 'p', 'v', 'r', 'bg', 'ba', 'cov', 'samples', 'phi', 'seen')

    def __init__(self, stamp, p, v, r, bg, ba, cov, samples, phi, seen) -> None:
        self.stamp, self.p, self.v, self.r = stamp, p, v, r
        self.bg, self.ba, self.cov, self.samples, self.phi = bg, ba, cov, samples, phi
        self.seen = seen


class _Correction:
    """A fusion not yet carried to the states between its pose and the newest sample:
    ``covers`` (as they were), of which the first is reached by ``first`` from the pose's
    stamp and each next by its own transition; the error ``dx`` and the covariance's
    ``change`` at the pose."""

    __slots__ = ('number', 'covers', 'first', 'dx', 'change')

    def __init__(self, number, covers, first, dx, change) -> None:
        self.number, self.covers, self.first = number, covers, first
        self.dx, self.change = dx, change

    def transport(self, stamp: int) -> np.ndarray | None:
        """The transition from the pose to the covered state at ``stamp`` (None when it is
        not covered)."""
        if not self.covers[0].stamp <= stamp <= self.covers[-1].stamp:
            return None
        transport = self.first
        for node in self.covers[1:]:
            if node.stamp > stamp:
                break
            transport = node.phi @ transport
        return transport


class InertialEkf:
    """The built-in state estimator (see the module). With an initial state of shape (12, B)
    the factory builds the InertialEkfBatch of B vehicles (``batches``)."""

    Params = InertialEkfParams
    batches = True

    def __new__(cls, vehicle: VehicleParams, params: InertialEkfParams, *,
                control_rate: float, initial_state):
        if np.ndim(initial_state) == 2:
            return InertialEkfBatch(vehicle, params, control_rate=control_rate,
                                    initial_state=initial_state,
                                    repeat_weight=RepeatWatch.WEIGHT)
        return super().__new__(cls)

    def __init__(self, vehicle: VehicleParams, params: InertialEkfParams, *,
                 control_rate: float, initial_state) -> None:
        del control_rate
        self.params = params
        self.gravity = np.array([0.0, 0.0, -vehicle.gravity])
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.mocap_noise, self.noise_by_sq, self.noise_by_span = kernels.noises(params)
        # (the clocks' thresholds in ns, once: the step reads them every time)
        self.history_ns = seconds_to_ns(params.history)
        self.mocap_timeout_ns = seconds_to_ns(params.mocap_timeout)
        self.imu_timeout_ns = seconds_to_ns(params.imu_timeout)
        kernels.warm(batch=False)
        self.reset()

    def reset(self) -> None:
        x, vx, y, vy, z, vz, roll, _, pitch, _, yaw, _ = self.initial_state
        p = self.params
        cov = np.diag([p.initial_position_std ** 2] * 3 + [p.initial_velocity_std ** 2] * 3
                      + [p.initial_attitude_std ** 2] * 3 + [p.initial_gyro_bias_std ** 2] * 3
                      + [p.initial_accel_bias_std ** 2] * 3)
        self.nodes: list[_Node] = [_Node(
            None, np.array([x, y, z]), np.array([vx, vy, vz]),
            np.array(rotation_matrix(roll, pitch, yaw)), np.zeros(3), np.zeros(3), cov, (),
            None, 0)]
        self.corrections: list[_Correction] = []   # oldest first
        self.made = 0                               # corrections numbered so far
        droll, dpitch, dyaw = self.initial_state[7::2]
        self.rates = np.array(euler_rates_to_body_rates(roll, pitch, (droll, dpitch, dyaw)))
        # (the prior's body rates, until a sample is used)
        self.imu_repeats = RepeatWatch(self.params.frozen_change)
        self.pose_repeats = RepeatWatch(self.params.frozen_change)
        self.fused_at: int | None = None
        self.started_at: int | None = None
        self.imu_warning: str | None = None      # held until a sample is used
        self.pose_warning: str | None = None     # held until a pose is fused

    # -- propagation ---------------------------------------------------------------------------
    def _interval(self, start: _Node, samples: list, end: int) -> _Node:
        """The node at ``end`` propagated from ``start`` through ``samples``: each sample
        spans from the one before (``start``'s stamp for the first) to its stamp, the last
        to ``end`` when it spans it (kernels.interval: the nominal state sample by sample,
        the covariance once by the interval's transition)."""
        stamps = np.array([sample.stamp_ns for sample in samples], dtype=np.int64)
        data = np.array([sample.gyro + sample.accel for sample in samples],
                        dtype=float).reshape(-1, 6)
        p, v, r = np.empty(3), np.empty(3), np.empty((3, 3))
        phi, cov = np.eye(15), np.empty((15, 15))
        kernels.interval(stamps, data, len(samples), start.stamp, end, start.p, start.v,
                         start.r, start.bg, start.ba, start.cov, self.gravity[2],
                         self.noise_by_sq, self.noise_by_span, p, v, r, phi[:9], cov)
        return _Node(end, p, v, r, start.bg, start.ba, cov, tuple(samples), phi, start.seen)

    def _add_imu(self, imu: list) -> None:
        """Propagate through the step's samples, each used unless already used (or out of
        order) or frozen; ``imu_warning`` says what the last sample was."""
        used, newest = [], self.nodes[-1].stamp
        for sample in imu:
            if sample.stamp_ns <= newest:
                continue                        # no news: the warning stays what it was
            if self.imu_repeats.frozen((*sample.gyro, *sample.accel)):
                self.imu_warning = 'imu_frozen'
                continue
            used.append(sample)
            newest = sample.stamp_ns
            self.imu_warning = None
        if used:
            self.nodes.append(self._interval(self.nodes[-1], used, used[-1].stamp_ns))

    # -- mocap ---------------------------------------------------------------------------------
    def _fuse(self, node: _Node, pose, gate: bool) -> tuple[_Node, bool]:
        """The node with the pose fused (kernels.fuse); False when the ``gate`` rejected it.
        The pose measures the position and the attitude: H selects those six error states."""
        p, v, bg, ba = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
        r, cov = np.empty((3, 3)), np.empty((15, 15))
        nis = kernels.fuse(np.asarray(pose.position, dtype=float),
                           _quaternion_matrix(pose.quaternion), self.mocap_noise, node.p,
                           node.v, node.r, node.bg, node.ba, node.cov, p, v, r, bg, ba, cov)
        if gate and self.params.gate > 0.0 and nis > self.params.gate:
            return node, False
        return _Node(node.stamp, p, v, r, bg, ba, cov, node.samples, node.phi, node.seen), True

    def _add_pose(self, pose) -> str | None:
        """Fuse a pose at the time it describes; the name of a warning when it is not."""
        if self.pose_repeats.frozen((*pose.position, *pose.quaternion)):
            return 'mocap_frozen'
        if pose.stamp_ns < self.nodes[0].stamp:
            return 'mocap_late'
        i = len(self.nodes) - 1     # the newest node at or before the pose (poses are recent)
        while self.nodes[i].stamp > pose.stamp_ns:
            i -= 1
        self._catch_up(i)
        if self.fused_at is None:       # the first pose places the prior (a rig's start)
            self.nodes[i] = self._aligned(self.nodes[i], pose)
        base, after = self.nodes[i], self.nodes[i + 1:]
        between = bool(after) and pose.stamp_ns > base.stamp
        if between:       # to the pose's time through the samples up to it (the last spans it)
            samples = after[0].samples
            cut = next(j for j, sample in enumerate(samples) if sample.stamp_ns >= pose.stamp_ns)
            base = self._interval(base, samples[:cut + 1], pose.stamp_ns)
            first = self._interval(base, samples, after[0].stamp).phi
        lost = pose.stamp_ns - self._last_fix() > self.mocap_timeout_ns
        fused, accepted = self._fuse(base, pose, gate=not lost)
        if not accepted:
            return 'mocap_rejected'
        if between:
            kept, after = self._joined(i, fused, after, first)
        else:
            # (a pose newer than the newest sample is fused there: its time is not reached)
            kept = self.nodes[:i] + [fused]
        if self.fused_at is None:
            self.nodes = kept + self._propagated(fused, after)
        else:
            self.nodes = kept + self._corrected(base, fused, after)
        self.fused_at = pose.stamp_ns
        return None

    def _joined(self, i: int, fused: _Node, after: list[_Node], first: np.ndarray
                ) -> tuple[list[_Node], list[_Node]]:
        """(the states kept, those after) when a pose fused between the i-th state and the
        next: the fused state joins the history at the pose's time, and the next state is
        reached from it by ``first``. A later pose in the same interval so starts from this
        fusion; from the state before it, its information would be counted twice where the
        two corrections meet, and the covariance could lose its rank."""
        nxt = after[0]
        return self.nodes[:i + 1] + [fused], [_Node(
            nxt.stamp, nxt.p, nxt.v, nxt.r, nxt.bg, nxt.ba, nxt.cov, nxt.samples, first,
            nxt.seen)] + after[1:]

    def _propagated(self, start: _Node, after: list[_Node]) -> list[_Node]:
        """``after`` propagated again from ``start`` through their samples."""
        nodes, node = [], start
        for later in after:
            node = self._interval(node, later.samples, later.stamp)
            nodes.append(node)
        return nodes

    def _corrected(self, base: _Node, fused: _Node, after: list[_Node]) -> list[_Node]:
        """``after`` with the fusion at ``base`` carried forward to first order: the newest
        moved now by the correction dx and the covariance's change transported through the
        transitions stored in each node (the first's from the pose's time); those before it
        when a pose needs them (``_catch_up``)."""
        if not after:
            return []
        dx = np.empty(15)
        kernels.error(base.p, base.v, base.r, base.bg, base.ba, fused.p, fused.v, fused.r,
                      fused.bg, fused.ba, dx)
        change = fused.cov - base.cov
        first = transport = after[0].phi
        for node in after[1:]:
            transport = node.phi @ transport
        self.made += 1
        newest = self._moved(after[-1], transport, dx, change)
        if not self._holds(newest.cov):
            # The carry is first order in each sample's dt: across a long gap between samples
            # (a stalled driver) it can take away more than the covariance holds. The states
            # after are then propagated again from the fusion, as for the first pose.
            return self._propagated(fused, after)
        if len(after) > 1:
            self.corrections.append(_Correction(self.made - 1, after[:-1], first, dx, change))
        return after[:-1] + [newest]

    def _moved(self, node: _Node, transport: np.ndarray, dx: np.ndarray,
               change: np.ndarray) -> _Node:
        """``node`` with a correction (dx, change) carried to it by ``transport``."""
        p, v, bg, ba = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
        r, cov = np.empty((3, 3)), np.empty((15, 15))
        kernels.moved(transport[:9], dx, change, node.p, node.v, node.r, node.bg, node.ba,
                      node.cov, p, v, r, bg, ba, cov)
        return _Node(node.stamp, p, v, r, bg, ba, cov, node.samples, node.phi, self.made)

    @staticmethod
    def _holds(cov: np.ndarray) -> bool:
        """Whether a carried covariance is still one (finite, positive definite)."""
        return bool(kernels.holds(cov))

    def _catch_up(self, i: int) -> None:
        """Give the i-th node the corrections it has not had, oldest first."""
        node = self.nodes[i]
        seen = node.seen
        if seen == self.made:
            return
        first = len(self.corrections)      # (numbered in order: those from ``seen`` on)
        while first and self.corrections[first - 1].number >= seen:
            first -= 1
        for correction in self.corrections[first:]:
            transport = correction.transport(node.stamp)
            if transport is not None:
                node = self._moved(node, transport, correction.dx, correction.change)
        node.seen = self.made
        self.nodes[i] = node

    def _aligned(self, node: _Node, pose) -> _Node:
        """The node moved to the pose's position and attitude, its velocity and biases kept."""
        return _Node(node.stamp, np.array(pose.position, dtype=float), node.v,
                     _quaternion_matrix(pose.quaternion), node.bg, node.ba, node.cov,
                     node.samples, node.phi, node.seen)

    def _last_fix(self) -> int:
        """The stamp of the last pose fused (the start when none was)."""
        return self.started_at if self.fused_at is None else self.fused_at

    # -- the step ------------------------------------------------------------------------------
    def update(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        if self.started_at is None:       # the prior describes the first step's stamp
            self.started_at = self.nodes[0].stamp = stamp_ns
        self._add_imu(imu)
        for pose in mocap:
            self.pose_warning = self._add_pose(pose)
        warnings = {w for w in (self.imu_warning, self.pose_warning) if w}
        oldest = stamp_ns - self.history_ns
        while len(self.nodes) > 1 and self.nodes[1].stamp <= oldest:
            self.nodes.pop(0)
        while self.corrections and self.corrections[0].covers[-1].stamp < self.nodes[0].stamp:
            self.corrections.pop(0)
        if stamp_ns - self._last_fix() > self.mocap_timeout_ns:
            warnings.add('mocap_lost')
        newest = self.nodes[-1]
        if stamp_ns - newest.stamp > self.imu_timeout_ns:
            warnings.add('imu_lost')
        return self._estimate(newest, (stamp_ns - newest.stamp) / NS_PER_S,
                              tuple(sorted(warnings)))

    def _estimate(self, node: _Node, held: float, warnings: tuple[str, ...]) -> StateEstimate:
        """The estimate of ``node``, ``held`` seconds after its IMU sample (0 while samples
        come; kernels.estimate): its std grown by what the unknown accelerations may have
        done since. Its rates: the newest sample used, less the gyro bias as the poses since
        have corrected it."""
        rates = (np.subtract(node.samples[-1].gyro, node.bg) if node.samples else self.rates)
        state, std = np.empty(12), np.empty(12)
        prm = self.params
        kernels.estimate(node.p, node.v, node.r, node.bg, node.cov, rates, held, prm.gyro_noise,
                         prm.lost_accel, prm.lost_angular_accel, state, std)
        return StateEstimate(state, std, warnings)
