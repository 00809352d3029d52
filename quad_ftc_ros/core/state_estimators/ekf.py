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
    body_rates_to_euler_rates,
    euler_rates_to_body_rates,
    quaternion_to_euler,
    rotation_matrix,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.state_estimators.ekf_batch import InertialEkfBatch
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
        step = max(map(abs, map(operator.sub, values, previous)))
        if step == 0.0:
            return self.change > self.threshold
        self.change += self.WEIGHT * (step - self.change)
        return False


def _exp_floats(x: float, y: float, z: float) -> tuple[tuple[float, float, float], ...]:
    """The rotation matrix of the rotation vector (x, y, z) (Rodrigues) by rows, on floats:
    it runs once per IMU sample."""
    xx, yy, zz = x * x, y * y, z * z
    angle = math.sqrt(xx + yy + zz)
    if angle < 1e-9:
        return (1.0, -z, y), (z, 1.0, -x), (-y, x, 1.0)
    a = math.sin(angle) / angle
    b = (1.0 - math.cos(angle)) / angle ** 2
    xy, xz, yz = b * x * y, b * x * z, b * y * z
    return ((1.0 - b * (yy + zz), xy - a * z, xz + a * y),
            (xy + a * z, 1.0 - b * (xx + zz), yz - a * x),
            (xz - a * y, yz + a * x, 1.0 - b * (xx + yy)))


def _exp(w) -> np.ndarray:
    """Rotation matrix of the rotation vector w (Rodrigues)."""
    return np.array(_exp_floats(float(w[0]), float(w[1]), float(w[2])))


def _log(r: np.ndarray) -> np.ndarray:
    """Rotation vector of the rotation matrix r."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r.tolist()
    cos = min(1.0, max(-1.0, (r00 + r11 + r22 - 1.0) / 2.0))
    angle = math.acos(cos)
    vee = ((r21 - r12) / 2.0, (r02 - r20) / 2.0, (r10 - r01) / 2.0)
    if angle < 1e-9:
        return np.array(vee)
    scale = angle / math.sin(angle)
    return np.array([scale * vee[0], scale * vee[1], scale * vee[2]])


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
        self.mocap_noise = np.diag([params.position_noise ** 2] * 3
                                   + [params.attitude_noise ** 2] * 3)
        # (the clocks' thresholds in ns, once: the step reads them every time)
        self.history_ns = seconds_to_ns(params.history)
        self.mocap_timeout_ns = seconds_to_ns(params.mocap_timeout)
        self.imu_timeout_ns = seconds_to_ns(params.imu_timeout)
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
        to ``end`` when it spans it. The nominal state moves sample by sample; the
        covariance once, by the interval's transition to first order in each sample's dt
        (the dt^2 terms of each sample left out, as for one sample): with R_k after sample
        k, U the sum of R_k f_k dt_k and S of R_k dt_k, (v, theta) is -[U]x R_0, (v, b_a)
        -S, (theta, theta) R_m^T R_0, (theta, b_g) -R_m^T S, and the position rows hold the
        running sums of those over dt."""
        prm = self.params
        # on floats: numpy's cost per call on 3-vectors would be most of the filter's time
        bg0, bg1, bg2 = start.bg.tolist()
        ba0, ba1, ba2 = start.ba.tolist()
        px, py, pz = start.p.tolist()
        vx, vy, vz = start.v.tolist()
        r0 = (q00, q01, q02), (q10, q11, q12), (q20, q21, q22) = start.r.tolist()   # R_0
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r0
        gz = float(self.gravity[2])
        ux = uy = uz = wx = wy = wz = 0.0
        s00 = s01 = s02 = s10 = s11 = s12 = s20 = s21 = s22 = 0.0
        p00 = p01 = p02 = p10 = p11 = p12 = p20 = p21 = p22 = 0.0
        t, span, sq = start.stamp, 0.0, 0.0
        for sample in samples:
            if sample.stamp_ns <= t:
                continue             # all before the start (a pose's within the interval)
            stamp = min(sample.stamp_ns, end)
            dt = (stamp - t) / NS_PER_S
            t = stamp
            g, a = sample.gyro, sample.accel
            (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = _exp_floats(
                (g[0] - bg0) * dt, (g[1] - bg1) * dt, (g[2] - bg2) * dt)
            r00, r01, r02 = (r00 * e00 + r01 * e10 + r02 * e20, r00 * e01 + r01 * e11 + r02 * e21,
                             r00 * e02 + r01 * e12 + r02 * e22)
            r10, r11, r12 = (r10 * e00 + r11 * e10 + r12 * e20, r10 * e01 + r11 * e11 + r12 * e21,
                             r10 * e02 + r11 * e12 + r12 * e22)
            r20, r21, r22 = (r20 * e00 + r21 * e10 + r22 * e20, r20 * e01 + r21 * e11 + r22 * e21,
                             r20 * e02 + r21 * e12 + r22 * e22)
            fx, fy, fz = a[0] - ba0, a[1] - ba1, a[2] - ba2
            sx = (r00 * fx + r01 * fy + r02 * fz) * dt
            sy = (r10 * fx + r11 * fy + r12 * fz) * dt
            sz = (r20 * fx + r21 * fy + r22 * fz) * dt
            dvz = sz + gz * dt
            px += (vx + 0.5 * sx) * dt
            py += (vy + 0.5 * sy) * dt
            pz += (vz + 0.5 * dvz) * dt
            vx, vy, vz = vx + sx, vy + sy, vz + dvz
            wx, wy, wz = wx + ux * dt, wy + uy * dt, wz + uz * dt
            ux, uy, uz = ux + sx, uy + sy, uz + sz
            p00, p01, p02 = p00 + s00 * dt, p01 + s01 * dt, p02 + s02 * dt
            p10, p11, p12 = p10 + s10 * dt, p11 + s11 * dt, p12 + s12 * dt
            p20, p21, p22 = p20 + s20 * dt, p21 + s21 * dt, p22 + s22 * dt
            s00, s01, s02 = s00 + r00 * dt, s01 + r01 * dt, s02 + r02 * dt
            s10, s11, s12 = s10 + r10 * dt, s11 + r11 * dt, s12 + r12 * dt
            s20, s21, s22 = s20 + r20 * dt, s21 + r21 * dt, s22 + r22 * dt
            span += dt
            sq += dt * dt
        # the transition's blocks on floats too, then its nine moving rows in one conversion
        # (p, theta) = -[W]x R_0 and (v, theta) = -[U]x R_0
        a00, a01, a02 = wz * q10 - wy * q20, wz * q11 - wy * q21, wz * q12 - wy * q22
        a10, a11, a12 = wx * q20 - wz * q00, wx * q21 - wz * q01, wx * q22 - wz * q02
        a20, a21, a22 = wy * q00 - wx * q10, wy * q01 - wx * q11, wy * q02 - wx * q12
        b00, b01, b02 = uz * q10 - uy * q20, uz * q11 - uy * q21, uz * q12 - uy * q22
        b10, b11, b12 = ux * q20 - uz * q00, ux * q21 - uz * q01, ux * q22 - uz * q02
        b20, b21, b22 = uy * q00 - ux * q10, uy * q01 - ux * q11, uy * q02 - ux * q12
        # (theta, theta) = R_m^T R_0 and (theta, b_g) = -R_m^T S
        c00 = r00 * q00 + r10 * q10 + r20 * q20
        c01 = r00 * q01 + r10 * q11 + r20 * q21
        c02 = r00 * q02 + r10 * q12 + r20 * q22
        c10 = r01 * q00 + r11 * q10 + r21 * q20
        c11 = r01 * q01 + r11 * q11 + r21 * q21
        c12 = r01 * q02 + r11 * q12 + r21 * q22
        c20 = r02 * q00 + r12 * q10 + r22 * q20
        c21 = r02 * q01 + r12 * q11 + r22 * q21
        c22 = r02 * q02 + r12 * q12 + r22 * q22
        d00 = -(r00 * s00 + r10 * s10 + r20 * s20)
        d01 = -(r00 * s01 + r10 * s11 + r20 * s21)
        d02 = -(r00 * s02 + r10 * s12 + r20 * s22)
        d10 = -(r01 * s00 + r11 * s10 + r21 * s20)
        d11 = -(r01 * s01 + r11 * s11 + r21 * s21)
        d12 = -(r01 * s02 + r11 * s12 + r21 * s22)
        d20 = -(r02 * s00 + r12 * s10 + r22 * s20)
        d21 = -(r02 * s01 + r12 * s11 + r22 * s21)
        d22 = -(r02 * s02 + r12 * s12 + r22 * s22)
        rows = [
            [1.0, 0.0, 0.0, span, 0.0, 0.0, a00, a01, a02, 0.0, 0.0, 0.0, -p00, -p01, -p02],
            [0.0, 1.0, 0.0, 0.0, span, 0.0, a10, a11, a12, 0.0, 0.0, 0.0, -p10, -p11, -p12],
            [0.0, 0.0, 1.0, 0.0, 0.0, span, a20, a21, a22, 0.0, 0.0, 0.0, -p20, -p21, -p22],
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, b00, b01, b02, 0.0, 0.0, 0.0, -s00, -s01, -s02],
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, b10, b11, b12, 0.0, 0.0, 0.0, -s10, -s11, -s12],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, b20, b21, b22, 0.0, 0.0, 0.0, -s20, -s21, -s22],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, c00, c01, c02, d00, d01, d02, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, c10, c11, c12, d10, d11, d12, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, c20, c21, c22, d20, d21, d22, 0.0, 0.0, 0.0]]
        phi = np.eye(15)
        phi[:9] = rows
        noise_v, noise_t = prm.accel_noise ** 2 * sq, prm.gyro_noise ** 2 * sq
        walk_g, walk_a = prm.gyro_bias_walk ** 2 * span, prm.accel_bias_walk ** 2 * span
        cov = np.dot(np.dot(phi, start.cov), phi.T)
        cov.flat[::16] += (0.0, 0.0, 0.0, noise_v, noise_v, noise_v, noise_t, noise_t,
                           noise_t, walk_g, walk_g, walk_g, walk_a, walk_a, walk_a)
        p, v = np.array([px, py, pz]), np.array([vx, vy, vz])
        r = np.array([[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]])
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
        """The node with the pose fused; False when the ``gate`` rejected it. The pose
        measures the position and the attitude: H selects those six error states."""
        r_meas = _quaternion_matrix(pose.quaternion)
        residual = np.concatenate([np.asarray(pose.position) - node.p, _log(node.r.T @ r_meas)])
        cov_h = node.cov[:, MEASURED]                          # P H^T
        s = cov_h[MEASURED] + self.mocap_noise
        s_inv = np.linalg.inv(s)
        if gate and self.params.gate > 0.0 and residual @ s_inv @ residual > self.params.gate:
            return node, False
        gain = cov_h @ s_inv
        dx = gain @ residual
        # the Joseph form (I - K H) P (I - K H)^T + K R K^T, multiplied out: P - K C^T - C K^T
        # + K S K^T with C = P H^T (it holds for any K, so it keeps the Joseph form's guard
        # against a gain that is not quite optimal)
        spread = gain @ cov_h.T
        cov = node.cov - spread - spread.T + gain @ s @ gain.T
        return _Node(node.stamp, node.p + dx[P], node.v + dx[V], node.r @ _exp(dx[TH]),
                     node.bg + dx[BG], node.ba + dx[BA], 0.5 * (cov + cov.T), node.samples,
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
        dx = np.concatenate([fused.p - base.p, fused.v - base.v, _log(base.r.T @ fused.r),
                             fused.bg - base.bg, fused.ba - base.ba])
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
        d = transport @ dx
        cov = node.cov + transport @ change @ transport.T
        return _Node(node.stamp, node.p + d[P], node.v + d[V], node.r @ _exp(d[TH]),
                     node.bg + d[BG], node.ba + d[BA], 0.5 * (cov + cov.T), node.samples,
                     node.phi, self.made)

    @staticmethod
    def _holds(cov: np.ndarray) -> bool:
        """Whether a carried covariance is still one (finite, positive definite)."""
        try:
            np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            return False
        return bool(np.isfinite(cov).all())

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
        come): its std grown by what the unknown accelerations may have done since."""
        (r00, _, _), (r10, _, _), (r20, r21, r22) = node.r.tolist()
        roll = math.atan2(r21, r22)
        pitch = math.asin(max(-1.0, min(1.0, -r20)))
        yaw = math.atan2(r10, r00)
        # the newest sample used, less the gyro bias as the poses since have corrected it
        if node.samples:
            (g0, g1, g2), (b0, b1, b2) = node.samples[-1].gyro, node.bg.tolist()
            rates = (g0 - b0, g1 - b1, g2 - b2)
        else:
            rates = tuple(self.rates.tolist())
        droll, dpitch, dyaw = body_rates_to_euler_rates(roll, pitch, rates)
        (x, y, z), (vx, vy, vz) = node.p.tolist(), node.v.tolist()
        state = np.array([x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw])
        prm = self.params
        var = node.cov.diagonal().tolist()
        rate_std = math.hypot(prm.gyro_noise, math.sqrt(max(max(var[BG]), 0.0)))
        vp, vv, vt = var[P], var[V], var[TH]
        if held > 0.0:
            grow_p = (0.5 * prm.lost_accel * held ** 2) ** 2
            grow_v = (prm.lost_accel * held) ** 2
            grow_t = (0.5 * prm.lost_angular_accel * held ** 2) ** 2
            vp, vv, vt = ([value + grow_p for value in vp], [value + grow_v for value in vv],
                          [value + grow_t for value in vt])
            rate_std = math.hypot(rate_std, prm.lost_angular_accel * held)
        rate_var = rate_std ** 2
        std = np.sqrt([vp[0], vv[0], vp[1], vv[1], vp[2], vv[2],
                       vt[0], rate_var, vt[1], rate_var, vt[2], rate_var])
        return StateEstimate(state, std, warnings)
