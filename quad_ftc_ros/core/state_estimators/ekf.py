"""``ekf``: an error-state Kalman filter of the vehicle's pose from an IMU and motion capture
(derived in docs/STATE_ESTIMATION.md).

Nominal state: position p and velocity v in ``world``, attitude R (base_link to world), gyro
bias b_g and accelerometer bias b_a; error state (15): dp, dv, dtheta (a small rotation in the
body frame, R_true = R Exp(dtheta)), db_g, db_a. Each IMU sample (stamped at the end of the
interval it closes) propagates it: w = gyro - b_g, f = accel - b_a, R <- R Exp(w dt),
a = R f + g, p <- p + v dt + a dt^2 / 2, v <- v + a dt. Each mocap pose is fused at the time
it describes: the filter keeps its states after every IMU sample over ``history`` seconds, goes
back to the one at the pose's stamp, fuses the pose there (position and attitude residuals,
innovation gate), and carries the fusion's correction forward through the states since
(latency included): each later state moves by the correction's transport dx_j = Phi dx and its
covariance by Phi (P+ - P-) Phi^T, Phi the product of the transitions stored when the state was
propagated. That is the full re-propagation to first order in the correction (the transitions
are not re-linearized about the corrected states) at a fraction of its cost. The first pose
places the prior's position and attitude (on a rig the scenario's initial state is a guess);
its velocity and the biases start from the prior, and the states since are propagated again
from it (a jump of the prior is not small).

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

import numpy as np

from quad_ftc_ros.core.frames import (
    body_rates_to_euler_rates,
    euler_rates_to_body_rates,
    quaternion_to_euler,
    rotation_matrix,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.timebase import NS_PER_S, seconds_to_ns
from quad_ftc_ros.core.vehicle import VehicleParams

I3 = np.eye(3)
P, V, TH, BG, BA = (slice(3 * i, 3 * i + 3) for i in range(5))   # error-state blocks
MEASURED = np.r_[0:3, 6:9]       # the error states a pose measures: position, attitude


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
        step = max(abs(a - b) for a, b in zip(values, previous))
        if step == 0.0:
            return self.change > self.threshold
        self.change += self.WEIGHT * (step - self.change)
        return False


def _skew(w) -> np.ndarray:
    x, y, z = w
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _exp(w) -> np.ndarray:
    """Rotation matrix of the rotation vector w (Rodrigues), written out on floats: it runs
    once per IMU sample and per carried correction."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    xx, yy, zz = x * x, y * y, z * z
    angle = math.sqrt(xx + yy + zz)
    if angle < 1e-9:
        return np.array([[1.0, -z, y], [z, 1.0, -x], [-y, x, 1.0]])
    a = math.sin(angle) / angle
    b = (1.0 - math.cos(angle)) / angle ** 2
    xy, xz, yz = b * x * y, b * x * z, b * y * z
    return np.array([[1.0 - b * (yy + zz), xy - a * z, xz + a * y],
                     [xy + a * z, 1.0 - b * (xx + zz), yz - a * x],
                     [xz - a * y, yz + a * x, 1.0 - b * (xx + yy)]])


def _log(r: np.ndarray) -> np.ndarray:
    """Rotation vector of the rotation matrix r."""
    cos = min(1.0, max(-1.0, (r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0))
    angle = math.acos(cos)
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    if angle < 1e-9:
        return vee
    return angle / math.sin(angle) * vee


def _quaternion_matrix(quat) -> np.ndarray:
    x, y, z, w = quat
    return np.array(rotation_matrix(*quaternion_to_euler((x, y, z, w))))


class _Node:
    """The filter at one IMU stamp: nominal state, covariance, the sample that led here, the
    error state's transition over it (None at the first node and at a pose's stamp), and how
    many of the filter's corrections it has had (``seen``: those numbered below)."""

    __slots__ = ('stamp', 'p', 'v', 'r', 'bg', 'ba', 'cov', 'sample', 'phi', 'seen')

    def __init__(self, stamp, p, v, r, bg, ba, cov, sample, phi, seen) -> None:
        self.stamp, self.p, self.v, self.r = stamp, p, v, r
        self.bg, self.ba, self.cov, self.sample, self.phi = bg, ba, cov, sample, phi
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
    """The built-in state estimator (see the module)."""

    Params = InertialEkfParams

    def __init__(self, vehicle: VehicleParams, params: InertialEkfParams, *,
                 control_rate: float, initial_state) -> None:
        del control_rate
        self.params = params
        self.gravity = np.array([0.0, 0.0, -vehicle.gravity])
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.mocap_noise = np.diag([params.position_noise ** 2] * 3
                                   + [params.attitude_noise ** 2] * 3)
        self._blocks_of: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.reset()

    def reset(self) -> None:
        x, vx, y, vy, z, vz, roll, _, pitch, _, yaw, _ = self.initial_state
        p = self.params
        cov = np.diag([p.initial_position_std ** 2] * 3 + [p.initial_velocity_std ** 2] * 3
                      + [p.initial_attitude_std ** 2] * 3 + [p.initial_gyro_bias_std ** 2] * 3
                      + [p.initial_accel_bias_std ** 2] * 3)
        self.nodes: list[_Node] = [_Node(
            None, np.array([x, y, z]), np.array([vx, vy, vz]),
            np.array(rotation_matrix(roll, pitch, yaw)), np.zeros(3), np.zeros(3), cov, None,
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
    def _chain(self, start: _Node, samples: list, stamps: list[int]) -> list[_Node]:
        """The nodes after ``start`` propagated through ``samples``, the j-th to ``stamps[j]``
        (its sample's stamp, or a pose's within it)."""
        nodes, node = [], start
        for sample, stamp in zip(samples, stamps):
            node = self._propagate(node, sample, stamp)
            nodes.append(node)
        return nodes

    def _propagate(self, node: _Node, sample, stamp: int) -> _Node:
        """The node propagated by ``sample`` to ``stamp``: the nominal state, and the error
        state's transition to first order in dt (the dt^2 terms of the position rows left
        out) applied to the covariance."""
        dt = (stamp - node.stamp) / NS_PER_S
        gyro, accel, bg, ba = sample.gyro, sample.accel, node.bg, node.ba
        turn = _exp(((gyro[0] - bg[0]) * dt, (gyro[1] - bg[1]) * dt, (gyro[2] - bg[2]) * dt))
        f = (accel[0] - ba[0], accel[1] - ba[1], accel[2] - ba[2])
        r = node.r @ turn
        dv = (r @ f + self.gravity) * dt
        v = node.v + dv
        p = node.p + (node.v + 0.5 * dv) * dt
        phi, q = self._constant_blocks(dt)
        r_dt = r * dt
        phi[V, TH] = -r_dt @ _skew(f)
        phi[V, BA] = -r_dt
        phi[TH, TH] = turn.T
        cov = phi @ node.cov @ phi.T + q
        return _Node(stamp, p, v, r, bg, ba, cov, sample, phi, node.seen)

    def _constant_blocks(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """A new transition matrix with its blocks that depend on ``dt`` alone filled, and
        the process noise Q over ``dt`` (both kept per dt: the samples' periods repeat)."""
        kept = self._blocks_of.get(dt)
        if kept is None:
            phi = np.eye(15)
            phi[P, V] = I3 * dt
            phi[TH, BG] = -I3 * dt
            prm = self.params
            q = np.zeros(15)
            q[V] = (prm.accel_noise * dt) ** 2
            q[TH] = (prm.gyro_noise * dt) ** 2
            q[BG] = prm.gyro_bias_walk ** 2 * dt
            q[BA] = prm.accel_bias_walk ** 2 * dt
            kept = self._blocks_of[dt] = (phi, np.diag(q))
        return kept[0].copy(), kept[1]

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
        self.nodes += self._chain(self.nodes[-1], used, [s.stamp_ns for s in used])

    # -- mocap ---------------------------------------------------------------------------------
    def _fuse(self, node: _Node, pose, gate: bool) -> tuple[_Node, bool]:
        """The node with the pose fused; False when the ``gate`` rejected it. The pose
        measures the position and the attitude: H selects those six error states."""
        r_meas = _quaternion_matrix(pose.quaternion)
        residual = np.concatenate([np.asarray(pose.position) - node.p, _log(node.r.T @ r_meas)])
        cov_h = node.cov[:, MEASURED]                          # P H^T
        s_inv = np.linalg.inv(cov_h[MEASURED] + self.mocap_noise)
        if gate and self.params.gate > 0.0 and residual @ s_inv @ residual > self.params.gate:
            return node, False
        gain = cov_h @ s_inv
        dx = gain @ residual
        joseph = np.eye(15)
        joseph[:, MEASURED] -= gain                            # I - K H
        cov = joseph @ node.cov @ joseph.T + gain @ self.mocap_noise @ gain.T
        return _Node(node.stamp, node.p + dx[P], node.v + dx[V], node.r @ _exp(dx[TH]),
                     node.bg + dx[BG], node.ba + dx[BA], 0.5 * (cov + cov.T), node.sample,
                     node.phi, node.seen), True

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
        if between:       # propagate to the pose's time with the sample that spans it
            base, = self._chain(base, [after[0].sample], [pose.stamp_ns])
        lost = pose.stamp_ns - self._last_fix() > seconds_to_ns(self.params.mocap_timeout)
        fused, accepted = self._fuse(base, pose, gate=not lost)
        if not accepted:
            return 'mocap_rejected'
        # (a pose newer than the newest sample is fused there: its time is not reached yet)
        kept = self.nodes[:i + 1] if between else self.nodes[:i] + [fused]
        if self.fused_at is None:
            self.nodes = kept + self._propagated(fused, after)
        else:
            self.nodes = kept + self._corrected(base, fused, after, within=between)
        self.fused_at = pose.stamp_ns
        return None

    def _propagated(self, start: _Node, after: list[_Node]) -> list[_Node]:
        """``after`` propagated again from ``start`` through their samples."""
        return self._chain(start, [node.sample for node in after],
                           [node.stamp for node in after])

    def _corrected(self, base: _Node, fused: _Node, after: list[_Node], *,
                   within: bool) -> list[_Node]:
        """``after`` with the fusion at ``base`` carried forward to first order: the newest
        moved now by the correction dx and the covariance's change transported through the
        transitions stored in each node (the first from the pose's stamp when the pose fell
        ``within`` its sample); those before it when a pose needs them (``_catch_up``)."""
        if not after:
            return []
        dx = np.concatenate([fused.p - base.p, fused.v - base.v, _log(base.r.T @ fused.r),
                             fused.bg - base.bg, fused.ba - base.ba])
        change = fused.cov - base.cov
        first = (self._chain(base, [after[0].sample], [after[0].stamp])[0].phi if within
                 else after[0].phi)
        transport = first
        for node in after[1:]:
            transport = node.phi @ transport
        self.made += 1
        if len(after) > 1:
            self.corrections.append(_Correction(self.made - 1, after[:-1], first, dx, change))
        return after[:-1] + [self._moved(after[-1], transport, dx, change)]

    def _moved(self, node: _Node, transport: np.ndarray, dx: np.ndarray,
               change: np.ndarray) -> _Node:
        """``node`` with a correction (dx, change) carried to it by ``transport``."""
        d = transport @ dx
        cov = node.cov + transport @ change @ transport.T
        return _Node(node.stamp, node.p + d[P], node.v + d[V], node.r @ _exp(d[TH]),
                     node.bg + d[BG], node.ba + d[BA], 0.5 * (cov + cov.T), node.sample,
                     node.phi, self.made)

    def _catch_up(self, i: int) -> None:
        """Give the i-th node the corrections it has not had, oldest first."""
        node = self.nodes[i]
        seen = node.seen
        if seen == self.made:
            return
        for correction in self.corrections:
            if correction.number >= seen:
                transport = correction.transport(node.stamp)
                if transport is not None:
                    node = self._moved(node, transport, correction.dx, correction.change)
        node.seen = self.made
        self.nodes[i] = node

    def _aligned(self, node: _Node, pose) -> _Node:
        """The node moved to the pose's position and attitude, its velocity and biases kept."""
        return _Node(node.stamp, np.array(pose.position, dtype=float), node.v,
                     _quaternion_matrix(pose.quaternion), node.bg, node.ba, node.cov,
                     node.sample, node.phi, node.seen)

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
        prm = self.params
        oldest = stamp_ns - seconds_to_ns(prm.history)
        while len(self.nodes) > 1 and self.nodes[1].stamp <= oldest:
            self.nodes.pop(0)
        while self.corrections and self.corrections[0].covers[-1].stamp < self.nodes[0].stamp:
            self.corrections.pop(0)
        if stamp_ns - self._last_fix() > seconds_to_ns(prm.mocap_timeout):
            warnings.add('mocap_lost')
        newest = self.nodes[-1]
        if stamp_ns - newest.stamp > seconds_to_ns(prm.imu_timeout):
            warnings.add('imu_lost')
        return self._estimate(newest, (stamp_ns - newest.stamp) / NS_PER_S,
                              tuple(sorted(warnings)))

    def _estimate(self, node: _Node, held: float, warnings: tuple[str, ...]) -> StateEstimate:
        """The estimate of ``node``, ``held`` seconds after its IMU sample (0 while samples
        come): its std grown by what the unknown accelerations may have done since."""
        r = node.r
        roll = math.atan2(r[2, 1], r[2, 2])
        pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
        yaw = math.atan2(r[1, 0], r[0, 0])
        # the newest sample used, less the gyro bias as the poses since have corrected it
        rates = self.rates if node.sample is None else np.asarray(node.sample.gyro) - node.bg
        droll, dpitch, dyaw = body_rates_to_euler_rates(roll, pitch, tuple(rates))
        state = np.array([node.p[0], node.v[0], node.p[1], node.v[1], node.p[2], node.v[2],
                          roll, droll, pitch, dpitch, yaw, dyaw])
        prm = self.params
        var = np.diag(node.cov).copy()
        rate_std = math.hypot(prm.gyro_noise, math.sqrt(max(var[BG].max(), 0.0)))
        if held > 0.0:
            var[P] += (0.5 * prm.lost_accel * held ** 2) ** 2
            var[V] += (prm.lost_accel * held) ** 2
            var[TH] += (0.5 * prm.lost_angular_accel * held ** 2) ** 2
            rate_std = math.hypot(rate_std, prm.lost_angular_accel * held)
        std = np.sqrt(np.array([var[0], var[3], var[1], var[4], var[2], var[5],
                                var[6], rate_std ** 2, var[7], rate_std ** 2, var[8],
                                rate_std ** 2]))
        return StateEstimate(state, std, warnings)
