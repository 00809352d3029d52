"""PX4 flight logs (ULog, read with pyulog) written as rosbag2 bags the graph and the estimators
read: one message per log sample on the log's own clock (PX4 boot time), no resampling.

- /imu (sensor_msgs/Imu, base_link FLU) per ``sensor_combined`` sample: its gyro and
  accelerometer, FRD -> FLU; no orientation (orientation_covariance[0] = -1).
- /quad/odom (nav_msgs/Odometry, REP 105) per ``vehicle_attitude`` sample from the first at
  which the position has one: the attitude FRD->NED turned into FLU->ENU, the newest
  ``vehicle_local_position`` at or before it (PX4 logs it at ~10 Hz) with its velocity in the
  body frame, the newest ``vehicle_angular_velocity`` at or before it, FRD -> FLU.
- /quad/thrust_cmd (sensor_msgs/JointState) per ``actuator_outputs`` sample: rotor_i = the log's
  motor i, effort = its PWM through the vehicle's thrust curve [N] (core.vehicle), 0 N below
  the curve's pwm_min (PX4's disarmed output).
- /quad/fault_state per sample of RflyMAD's fault label ``rfly_ctrl_lxl`` when the log has it:
  position = the effectiveness of motors 1..n (``controls``) from its first sample with
  ``mode`` != 0, 1 before.

The bag's record (``quad_ftc_ros.flight_log``) names the log, the vehicle, the log's
parameters and versions, takeoff (the first ``vehicle_land_detected`` sample with ``landed``
false) and the label's last healthy and first faulty samples. A file that is not a ULog or is
cut short, a log without a topic listed above, or a log of a vehicle with another rotor count
is a FlightLogError naming the file and what is wrong.
"""

from __future__ import annotations

import json
from pathlib import Path
import struct

import numpy as np
from pyulog import ULog
from pyulog.core import ULogException
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from scipy.spatial.transform import Rotation

from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.vehicle import thrust_from_command, VehicleParams

# what the bag needs of the log, and why
NEEDED = {'sensor_combined': 'the IMU', 'actuator_outputs': "the motors' PWM",
          'vehicle_attitude': 'the attitude', 'vehicle_angular_velocity': 'the body rates',
          'vehicle_local_position': 'the position and velocity'}
LABEL = 'rfly_ctrl_lxl'         # RflyMAD's fault label
LANDED = 'vehicle_land_detected'
# The default topic map's names of the roles a log gives (a test checks them against it).
TOPICS = {'imu': '/imu', 'state_in': '/quad/odom', 'thrust_cmd': '/quad/thrust_cmd',
          'fault_state': '/quad/fault_state'}
RECORD_KEY = 'quad_ftc_ros.flight_log'
# PX4's MAV_TYPE of a multicopter -> its rotor count (CA_ROTOR_COUNT says it where it exists)
MAV_TYPE_ROTORS = {2: 4, 13: 6, 14: 8, 15: 3}
ULOG_MAGIC = b'ULog\x01\x12\x35'
HEADER_BYTES = 16                # the file header; then messages of (uint16 size, uint8 type)
NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])   # also FLU <-> FRD
FRD_FLU = np.diag([1.0, -1.0, -1.0])                                      # ... up to this


class FlightLogError(QuadFtcError):
    """A flight log that cannot be imported."""


def check_whole(path: Path) -> None:
    """FlightLogError unless ``path`` is a ULog whose last message ends where the file does
    (pyulog stops silently at a message cut short)."""
    if not path.is_file():
        raise FlightLogError(f'{path}: no such file')
    data = path.read_bytes()
    if not data.startswith(ULOG_MAGIC):
        raise FlightLogError(f'{path}: not a ULog file (no ULog header)')
    at = HEADER_BYTES
    while at + 3 <= len(data):
        size, = struct.unpack_from('<H', data, at)
        at += 3 + size
    if at != len(data):
        raise FlightLogError(f'{path}: cut short (its last message lacks {at - len(data)} of '
                             f'its bytes at the end of the file, {len(data)} bytes): a truncated '
                             'log')


def read_log(path: Path) -> ULog:
    """The log, whole (check_whole), with every topic NEEDED."""
    check_whole(path)
    try:
        log = ULog(str(path))
    except (ULogException, ValueError, struct.error) as exc:
        raise FlightLogError(f'{path}: not a readable ULog ({exc})') from None
    names = {data.name for data in log.data_list}
    missing = [f'{name} ({why})' for name, why in NEEDED.items() if name not in names]
    if missing:
        raise FlightLogError(f'{path}: no {", ".join(missing)}: cannot import it')
    return log


def read_log_of(path: Path, vehicle: VehicleParams) -> ULog:
    """read_log of a log whose motors the vehicle's thrust curve can read: PWM commands and
    the vehicle's rotor count."""
    log = read_log(path)
    if vehicle.command != 'pwm':
        raise FlightLogError(f'{path}: vehicle {vehicle.name} takes thrusts in newtons and a PX4 '
                             "log's motors PWM: give a vehicle with a PWM thrust curve "
                             '(thrust.command: pwm)')
    rotors = len(vehicle.rotor_x)
    count = rotor_count(log)
    if count is None:
        raise FlightLogError(f'{path}: its parameters give no rotor count (CA_ROTOR_COUNT or a '
                             'multicopter MAV_TYPE)')
    if count != rotors:
        raise FlightLogError(f'{path}: a vehicle with {count} rotors; {vehicle.name} has '
                             f'{rotors}')
    return log


def rotor_count(log: ULog) -> int | None:
    """The log's rotor count from its parameters (CA_ROTOR_COUNT, else MAV_TYPE); None when
    they do not say."""
    params = log.initial_parameters
    if 'CA_ROTOR_COUNT' in params:
        return int(params['CA_ROTOR_COUNT'])
    return MAV_TYPE_ROTORS.get(int(params.get('MAV_TYPE', -1)))


def _data(log: ULog, name: str) -> dict:
    return log.get_dataset(name).data


def _ns(stamps) -> np.ndarray:
    return np.asarray(stamps, dtype=np.int64) * 1000        # PX4: microseconds


def _newest(at: np.ndarray, stamps: np.ndarray) -> np.ndarray:
    """Index of the newest of ``stamps`` at or before each of ``at`` (-1: none yet)."""
    return np.searchsorted(stamps, at, side='right') - 1


def flu_enu_attitude(q_wxyz: np.ndarray) -> Rotation:
    """PX4's attitude (FRD body to NED, w x y z) as the rotation FLU body to ENU."""
    frd_ned = Rotation.from_quat(np.column_stack([q_wxyz[:, 1:], q_wxyz[:, 0]]))
    return Rotation.from_matrix(NED_ENU @ frd_ned.as_matrix() @ FRD_FLU)


def frd_to_flu(vectors: np.ndarray) -> np.ndarray:
    return vectors * np.array([1.0, -1.0, -1.0])


def ned_to_enu(vectors: np.ndarray) -> np.ndarray:
    return vectors @ NED_ENU.T


def _columns(data: dict, names: list[str]) -> np.ndarray:
    return np.column_stack([np.asarray(data[name], dtype=float) for name in names])


def label(log: ULog) -> dict | None:
    """RflyMAD's fault label: its stamps [ns], the effectiveness of each motor at each (1
    before its first sample with mode != 0), the last healthy and first faulty stamps and the
    effectiveness at the first faulty one (None without a fault); None when the log has
    none."""
    if LABEL not in {data.name for data in log.data_list}:
        return None
    data = _data(log, LABEL)
    stamps = _ns(data['timestamp'])
    faulty = np.asarray(data['mode']) != 0
    count = sum(1 for key in data if key.startswith('controls['))
    k = _columns(data, [f'controls[{i}]' for i in range(count)])
    k = np.where(faulty[:, None], k, 1.0)
    if not faulty.any():
        healthy, first, first_k = int(stamps[-1]), None, None
    else:
        at = int(np.argmax(faulty))
        healthy, first, first_k = (int(stamps[at - 1]) if at else None), int(stamps[at]), k[at]
    return {'stamps': stamps, 'k': k, 'last_healthy_ns': healthy, 'first_faulty_ns': first,
            'first_faulty_k': first_k}


def takeoff_ns(log: ULog) -> int | None:
    """The first vehicle_land_detected sample with landed false [ns]; None without one."""
    if LANDED not in {data.name for data in log.data_list}:
        return None
    data = _data(log, LANDED)
    flying = np.flatnonzero(np.asarray(data['landed']) == 0)
    return int(_ns(data['timestamp'])[flying[0]]) if len(flying) else None


def import_log(path: Path, vehicle: VehicleParams, bag: Path) -> dict[str, int]:
    """Write the bag of the log at ``path`` for ``vehicle`` (module docstring); the messages
    per topic."""
    path, bag = Path(path), Path(bag)
    log = read_log_of(path, vehicle)
    rotors = len(vehicle.rotor_x)
    if bag.exists():
        raise FlightLogError(f'{bag}: already exists (give a new folder for the bag)')
    store = get_typestore(Stores.ROS2_JAZZY)
    messages = {'imu': _imu(store, log), 'state_in': _odometry(store, log),
                'thrust_cmd': _thrusts(store, log, vehicle)}
    fault = label(log)
    if fault is not None:
        messages['fault_state'] = _fault_states(store, fault, rotors)
    types = {'imu': 'sensor_msgs/msg/Imu', 'state_in': 'nav_msgs/msg/Odometry',
             'thrust_cmd': 'sensor_msgs/msg/JointState',
             'fault_state': 'sensor_msgs/msg/JointState'}
    record = {'log': path.name, 'vehicle': vehicle.name, 'takeoff_ns': takeoff_ns(log),
              'label': None if fault is None else {
                  'last_healthy_ns': fault['last_healthy_ns'],
                  'first_faulty_ns': fault['first_faulty_ns']},
              'info': {key: str(value) for key, value in log.msg_info_dict.items()},
              'parameters': log.initial_parameters}
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connections = {role: writer.add_connection(TOPICS[role], types[role], typestore=store)
                   for role in messages}
    ordered = sorted(((stamp, role, msg) for role, items in messages.items()
                      for stamp, msg in items), key=lambda item: item[0])
    for stamp, role, msg in ordered:
        writer.write(connections[role], stamp, store.serialize_cdr(msg, types[role]))
    writer.set_custom_data(RECORD_KEY, json.dumps(record, sort_keys=True, default=float))
    writer.close()
    return {TOPICS[role]: len(items) for role, items in messages.items()}


def _header(store, stamp: int, frame: str):
    Header, Time = store.types['std_msgs/msg/Header'], store.types['builtin_interfaces/msg/Time']
    return Header(stamp=Time(sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000),
                  frame_id=frame)


def _vector(store, values):
    return store.types['geometry_msgs/msg/Vector3'](*(float(v) for v in values))


def imu_arrays(log: ULog) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The log's IMU: stamps [ns], body rates [rad/s] and specific force [m/s^2], FLU."""
    data = _data(log, 'sensor_combined')
    return (_ns(data['timestamp']),
            frd_to_flu(_columns(data, [f'gyro_rad[{i}]' for i in range(3)])),
            frd_to_flu(_columns(data, [f'accelerometer_m_s2[{i}]' for i in range(3)])))


def pwm_arrays(log: ULog, rotors: int) -> tuple[np.ndarray, np.ndarray]:
    """The motors' commands as logged: stamps [ns] and PWM [us] of the first ``rotors``."""
    data = _data(log, 'actuator_outputs')
    return _ns(data['timestamp']), _columns(data, [f'output[{i}]' for i in range(rotors)])


def thrust_arrays(log: ULog, vehicle: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """The motors' commands: stamps [ns] and thrusts [N] through the vehicle's curve (0 N
    below its pwm_min, PX4's disarmed output: the ESC does not turn the motor)."""
    stamps, pwm = pwm_arrays(log, len(vehicle.rotor_x))
    return stamps, np.where(pwm < vehicle.pwm_min, 0.0, thrust_from_command(vehicle, pwm))


def _imu(store, log: ULog) -> list[tuple[int, object]]:
    Imu = store.types['sensor_msgs/msg/Imu']
    Quaternion = store.types['geometry_msgs/msg/Quaternion']
    stamps, gyro, accel = imu_arrays(log)
    unknown = np.zeros(9)
    unknown[0] = -1.0
    return [(int(t), Imu(header=_header(store, int(t), 'base_link'),
                         orientation=Quaternion(0.0, 0.0, 0.0, 1.0),
                         orientation_covariance=unknown, angular_velocity=_vector(store, w),
                         angular_velocity_covariance=np.zeros(9),
                         linear_acceleration=_vector(store, a),
                         linear_acceleration_covariance=np.zeros(9)))
            for t, w, a in zip(stamps, gyro, accel)]


def _odometry(store, log: ULog) -> list[tuple[int, object]]:
    types = store.types
    attitude, rates = _data(log, 'vehicle_attitude'), _data(log, 'vehicle_angular_velocity')
    local = _data(log, 'vehicle_local_position')
    stamps = _ns(attitude['timestamp'])
    at_position = _newest(stamps, _ns(local['timestamp']))
    at_rate = _newest(stamps, _ns(rates['timestamp']))
    keep = (at_position >= 0) & (at_rate >= 0)
    turn = flu_enu_attitude(_columns(attitude, [f'q[{i}]' for i in range(4)])[keep])
    quat = turn.as_quat()                                       # x y z w
    position = ned_to_enu(_columns(local, ['x', 'y', 'z'])[at_position[keep]])
    velocity = turn.inv().apply(ned_to_enu(_columns(local, ['vx', 'vy', 'vz'])[at_position[keep]]))
    body = frd_to_flu(_columns(rates, [f'xyz[{i}]' for i in range(3)])[at_rate[keep]])
    zero = np.zeros(36)
    out = []
    for t, p, q, v, w in zip(stamps[keep], position, quat, velocity, body):
        pose = types['geometry_msgs/msg/PoseWithCovariance'](
            pose=types['geometry_msgs/msg/Pose'](types['geometry_msgs/msg/Point'](*map(float, p)),
                                                  types['geometry_msgs/msg/Quaternion'](
                                                      *map(float, q))), covariance=zero)
        twist = types['geometry_msgs/msg/TwistWithCovariance'](
            twist=types['geometry_msgs/msg/Twist'](_vector(store, v), _vector(store, w)),
            covariance=zero)
        out.append((int(t), types['nav_msgs/msg/Odometry'](
            header=_header(store, int(t), 'world'), child_frame_id='base_link', pose=pose,
            twist=twist)))
    return out


def _joint_state(store, stamp: int, rotors: int, position=(), effort=()):
    return store.types['sensor_msgs/msg/JointState'](
        header=_header(store, stamp, 'base_link'),
        name=[f'rotor_{i + 1}' for i in range(rotors)],
        position=np.asarray(position, dtype=float), velocity=np.zeros(0),
        effort=np.asarray(effort, dtype=float))


def _thrusts(store, log: ULog, vehicle: VehicleParams) -> list[tuple[int, object]]:
    stamps, thrust = thrust_arrays(log, vehicle)
    return [(int(t), _joint_state(store, int(t), len(vehicle.rotor_x), effort=f))
            for t, f in zip(stamps, thrust)]


def _fault_states(store, fault: dict, rotors: int) -> list[tuple[int, object]]:
    return [(int(t), _joint_state(store, int(t), rotors, position=k[:rotors]))
            for t, k in zip(fault['stamps'], fault['k'])]
