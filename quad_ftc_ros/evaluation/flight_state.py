"""A state estimator on a flight log's IMU (``quad-ftc state-log``): the log's own
``sensor_combined`` samples, and a motion-capture pose stream made from the simulator's ground
truth of a SIL log (``vehicle_local_position_groundtruth`` at ~10 Hz, linearly interpolated;
``vehicle_attitude_groundtruth`` at ~110 Hz, the nearest sample), at ``pose_rate`` [Hz],
``latency`` [s] late and with ``position_noise`` [m] and ``attitude_noise`` [rad] of white
noise (seeded). The estimator steps at ``control_rate`` from the hover's start, its prior the
truth there, each step given the IMU samples stamped and the poses delivered since the last.

It is judged against the ground truth at the truth's own samples (position and velocity at the
~10 Hz position samples, attitude at the attitude samples) over the hover: from takeoff + 2 s
to the label's last healthy sample (the fault's tumble saturates the gyro). PX4's own EKF2
(``vehicle_local_position``, ``vehicle_attitude``) is judged the same way beside it, for
reference only: a pose made from EKF2 would make the comparison circular.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from quad_ftc_ros.bags.flight_log import (
    FlightLogError,
    flu_enu_attitude,
    imu_arrays,
    label,
    ned_to_enu,
    read_log,
    takeoff_ns,
)
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample
from quad_ftc_ros.core.state_estimators.host import StateEstimatorHost
from quad_ftc_ros.core.state_estimators.registry import StateEstimatorSpec
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.core.vehicle import VehicleParams

TRUTH_POSITION = 'vehicle_local_position_groundtruth'
TRUTH_ATTITUDE = 'vehicle_attitude_groundtruth'
HOVER_AFTER = 2.0           # [s] after takeoff the judged hover begins


@dataclasses.dataclass(frozen=True)
class PoseStream:
    """How the motion capture is made from the ground truth."""

    rate: float = 50.0              # [Hz]
    latency: float = 0.010          # [s]
    position_noise: float = 0.001   # [m]
    attitude_noise: float = 0.002   # [rad]
    seed: int = 0


@dataclasses.dataclass(frozen=True)
class LogEstimation:
    """The errors of one estimate against the ground truth over the hover (largest axis)."""

    position_rms: float     # [m]
    velocity_rms: float     # [m/s]
    attitude_rms: float     # [rad]
    position_peak: float
    attitude_peak: float
    warned: dict            # warning name -> steps it was raised (the estimator's; none for EKF2)

    def rows(self) -> list[tuple[str, str]]:
        return [('position error RMS / peak [mm]',
                 f'{self.position_rms * 1e3:.1f} / {self.position_peak * 1e3:.1f}'),
                ('velocity error RMS [mm/s]', f'{self.velocity_rms * 1e3:.1f}'),
                ('attitude error RMS / peak [mrad]',
                 f'{self.attitude_rms * 1e3:.2f} / {self.attitude_peak * 1e3:.2f}'),
                ('sensor warnings [steps]', ', '.join(f'{name} {count}' for name, count
                                                      in self.warned.items()) or 'none')]


def _stamps(data: dict) -> np.ndarray:
    return np.asarray(data['timestamp'], dtype=np.int64) * 1000


def _columns(data: dict, names) -> np.ndarray:
    return np.column_stack([np.asarray(data[n], dtype=float) for n in names])


class Truth:
    """The ground truth of a SIL log, ENU / FLU."""

    def __init__(self, log, path: Path) -> None:
        names = {d.name for d in log.data_list}
        missing = [n for n in (TRUTH_POSITION, TRUTH_ATTITUDE) if n not in names]
        if missing:
            raise FlightLogError(f'{path}: no {", ".join(missing)} (a SIL log has the '
                                 "simulator's ground truth; a HIL or real one does not)")
        position = log.get_dataset(TRUTH_POSITION).data
        self.position_ns = _stamps(position)
        self.position = ned_to_enu(_columns(position, ['x', 'y', 'z']))
        self.velocity = ned_to_enu(_columns(position, ['vx', 'vy', 'vz']))
        attitude = log.get_dataset(TRUTH_ATTITUDE).data
        self.attitude_ns = _stamps(attitude)
        self.attitude = flu_enu_attitude(_columns(attitude, [f'q[{i}]' for i in range(4)]))

    def position_at(self, stamps: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(stamps, self.position_ns, self.position[:, i])
                                for i in range(3)])

    def attitude_at(self, stamps: np.ndarray) -> Rotation:
        slerp = Slerp(self.attitude_ns.astype(float), self.attitude)
        return slerp(np.clip(stamps, self.attitude_ns[0], self.attitude_ns[-1]).astype(float))


def hover(log, path: Path) -> tuple[int, int]:
    start = takeoff_ns(log)
    fault = label(log)
    if start is None:
        raise FlightLogError(f'{path}: no takeoff: no hover to judge an estimator on')
    end = fault['last_healthy_ns'] if fault is not None else log.last_timestamp * 1000
    return int(start + HOVER_AFTER * NS_PER_S), int(end)


def poses(truth: Truth, start: int, end: int, stream: PoseStream):
    """(delivery stamp [ns], MocapSample) of the pose stream over [start, end]."""
    stamps = np.arange(start, end, NS_PER_S / stream.rate).astype(np.int64)
    rng = np.random.default_rng(stream.seed)
    position = truth.position_at(stamps) + rng.normal(scale=stream.position_noise,
                                                      size=(len(stamps), 3))
    turn = Rotation.from_rotvec(rng.normal(scale=stream.attitude_noise, size=(len(stamps), 3)))
    quat = (truth.attitude_at(stamps) * turn).as_quat()
    late = int(stream.latency * NS_PER_S)
    return [(int(t) + late, MocapSample(int(t), tuple(map(float, p)), tuple(map(float, q))))
            for t, p, q in zip(stamps, position, quat)]


def run_on_log(path: Path, spec: StateEstimatorSpec, vehicle: VehicleParams, *,
               control_rate: float = 250.0, stream: PoseStream = PoseStream()
               ) -> tuple[LogEstimation, LogEstimation]:
    """The estimator of ``spec`` on the SIL log at ``path``, and EKF2, judged (module
    docstring)."""
    path = Path(path)
    log = read_log(path)
    truth = Truth(log, path)
    start, end = hover(log, path)
    imu_ns, gyro, accel = imu_arrays(log)
    period = NS_PER_S / control_rate
    steps = np.arange(start, end, period).astype(np.int64)
    prior = _state(truth.position_at(steps[:1])[0], truth.attitude_at(steps[:1])[0],
                   np.array([np.interp(steps[0], truth.position_ns, truth.velocity[:, i])
                             for i in range(3)]))
    host = StateEstimatorHost(spec, vehicle, control_rate=control_rate, initial_state=prior)
    stream_poses = poses(truth, start, end, stream)
    imu_at, pose_at = np.searchsorted(imu_ns, start), 0
    estimates, warned = [], {}
    for stamp in steps:
        imu = []
        while imu_at < len(imu_ns) and imu_ns[imu_at] <= stamp:
            imu.append(ImuSample(int(imu_ns[imu_at]), tuple(map(float, gyro[imu_at])),
                                 tuple(map(float, accel[imu_at]))))
            imu_at += 1
        mocap = []
        while pose_at < len(stream_poses) and stream_poses[pose_at][0] <= stamp:
            mocap.append(stream_poses[pose_at][1])
            pose_at += 1
        estimate = host.step(int(stamp), imu, mocap)
        for name in estimate.warnings:
            warned[name] = warned.get(name, 0) + 1
        estimates.append(estimate.state)
    states = np.array(estimates)
    own = _judge(truth, steps, states[:, [0, 2, 4]], states[:, [1, 3, 5]],
                 _attitudes(states), warned)
    return own, _ekf2(log, truth, start, end)


def _state(position, attitude: Rotation, velocity) -> np.ndarray:
    roll, pitch, yaw = _euler(attitude)
    return np.array([position[0], velocity[0], position[1], velocity[1], position[2],
                     velocity[2], roll, 0.0, pitch, 0.0, yaw, 0.0])


def _euler(attitude: Rotation) -> tuple[float, float, float]:
    yaw, pitch, roll = attitude.as_euler('ZYX')       # the paper's Z-Y-X angles
    return float(roll), float(pitch), float(yaw)


def _attitudes(states: np.ndarray) -> Rotation:
    return Rotation.from_euler('ZYX', states[:, [10, 8, 6]])


def _judge(truth: Truth, stamps, position, velocity, attitude: Rotation,
           warned: dict) -> LogEstimation:
    """The errors of an estimate on ``stamps`` at the truth's samples within them."""
    at = (truth.position_ns >= stamps[0]) & (truth.position_ns <= stamps[-1])
    where = truth.position_ns[at]
    p_err = np.column_stack([np.interp(where, stamps, position[:, i]) for i in range(3)]) \
        - truth.position[at]
    v_err = np.column_stack([np.interp(where, stamps, velocity[:, i]) for i in range(3)]) \
        - truth.velocity[at]
    a_at = (truth.attitude_ns >= stamps[0]) & (truth.attitude_ns <= stamps[-1])
    estimated = Slerp(np.asarray(stamps, dtype=float), attitude)(
        truth.attitude_ns[a_at].astype(float))
    a_err = (truth.attitude[a_at].inv() * estimated).as_rotvec()
    rms = lambda e: float(np.sqrt(np.mean(e ** 2, axis=0)).max())          # noqa: E731
    peak = lambda e: float(np.abs(e).max())                                 # noqa: E731
    return LogEstimation(rms(p_err), rms(v_err), rms(a_err), peak(p_err), peak(a_err), warned)


def _ekf2(log, truth: Truth, start: int, end: int) -> LogEstimation:
    local = log.get_dataset('vehicle_local_position').data
    attitude = log.get_dataset('vehicle_attitude').data
    p_ns, a_ns = _stamps(local), _stamps(attitude)
    use = (p_ns >= start) & (p_ns <= end)
    a_use = (a_ns >= start) & (a_ns <= end)
    # judged on the EKF2 samples' grid, the truth interpolated to it
    stamps = p_ns[use]
    grid_attitude = Slerp(a_ns[a_use].astype(float), flu_enu_attitude(
        _columns(attitude, [f'q[{i}]' for i in range(4)])[a_use]))
    inside = np.clip(stamps, a_ns[a_use][0], a_ns[a_use][-1]).astype(float)
    return _judge(truth, stamps, ned_to_enu(_columns(local, ['x', 'y', 'z'])[use]),
                  ned_to_enu(_columns(local, ['vx', 'vy', 'vz'])[use]), grid_attitude(inside),
                  {})
