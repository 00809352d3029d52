"""PX4 flight logs into bags: every shipped RflyMAD log imported and checked against the ULog
itself (one message per sample, the log's clock, frames, units), and every bad log one line,
exit 2."""

from __future__ import annotations

import json
import math

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from pyulog import ULog
from scipy.spatial.transform import Rotation

from quad_ftc_ros import cli
from quad_ftc_ros.bags.flight_log import FlightLogError, import_log, RECORD_KEY, TOPICS
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import config_dir, load_yaml
from quad_ftc_ros.core.vehicle import load_model_config
from test.conftest import REPO

LOGS = sorted((REPO / 'data' / 'rflymad').glob('*.ulg'))
VEHICLE = load_model_config('rflymad_x450').vehicle
INDEX = {name: i for i, name in enumerate(STATE_NAMES)}


def column(data: dict, names: list[str]) -> np.ndarray:
    return np.column_stack([np.asarray(data[name], dtype=float) for name in names])


@pytest.fixture(scope='module')
def imported(tmp_path_factory):
    """Each shipped log and its bag."""
    out = {}
    for path in LOGS:
        bag = tmp_path_factory.mktemp('logs') / path.stem
        import_log(path, VEHICLE, bag)
        out[path.name] = (ULog(str(path)), read_bag(bag))
    return out


def test_five_logs_are_shipped_with_the_dataset_named():
    assert len(LOGS) == 5 and sum(p.stat().st_size for p in LOGS) <= 15e6
    assert 'Le, X., Jin, B., Cui, G., Dai, X., Quan, Q.' in (
        REPO / 'data' / 'rflymad' / 'README.md').read_text()


def test_the_topics_are_the_default_topic_maps():
    topics = load_yaml(config_dir() / 'topics' / 'sim.yaml')['topics']
    assert all(topics[role]['name'] == name for role, name in TOPICS.items())


@pytest.mark.parametrize('name', [p.name for p in LOGS])
def test_one_message_per_log_sample_on_the_logs_clock(imported, name):
    log, bag = imported[name]
    imu, thrust = log.get_dataset('sensor_combined').data, log.get_dataset('actuator_outputs').data
    assert_array_equal(bag['/imu'].stamp_ns, imu['timestamp'].astype(np.int64) * 1000)
    assert_array_equal(bag['/imu'].log_ns, bag['/imu'].stamp_ns)
    assert_array_equal(bag['/quad/thrust_cmd'].stamp_ns,
                       thrust['timestamp'].astype(np.int64) * 1000)
    attitude = log.get_dataset('vehicle_attitude').data['timestamp'].astype(np.int64) * 1000
    first = log.get_dataset('vehicle_local_position').data['timestamp'][0] * 1000
    assert_array_equal(bag['/quad/odom'].stamp_ns, attitude[attitude >= first])
    label = log.get_dataset('rfly_ctrl_lxl').data
    assert_array_equal(bag['/quad/fault_state'].stamp_ns,
                       label['timestamp'].astype(np.int64) * 1000)


@pytest.mark.parametrize('name', [p.name for p in LOGS])
def test_frames_are_flu_and_enu(imported, name):
    log, bag = imported[name]
    imu = log.get_dataset('sensor_combined').data
    gyro = column(imu, [f'gyro_rad[{i}]' for i in range(3)])
    accel = column(imu, [f'accelerometer_m_s2[{i}]' for i in range(3)])
    # REP 103: x forward, y left, z up; PX4's body is forward, right, down
    values = bag['/imu'].values['imu']
    assert_allclose(values[:, 0:3], gyro * [1, -1, -1], atol=1e-6)
    assert_allclose(values[:, 3:6], accel * [1, -1, -1], atol=1e-5)
    state = bag['/quad/odom'].values['state']
    attitude = log.get_dataset('vehicle_attitude').data
    stamps = attitude['timestamp'].astype(np.int64) * 1000
    kept = stamps >= bag['/quad/odom'].stamp_ns[0]
    q = column(attitude, [f'q[{i}]' for i in range(4)])[kept]
    yaw, pitch, roll = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_euler('ZYX').T   # PX4's own
    assert_allclose(state[:, INDEX['roll']], roll, atol=1e-6)
    assert_allclose(state[:, INDEX['pitch']], -pitch, atol=1e-6)
    turn = np.angle(np.exp(1j * (state[:, INDEX['yaw']] - (math.pi / 2 - yaw))))
    assert np.abs(turn).max() < 1e-6                          # heading from east, not north
    local = log.get_dataset('vehicle_local_position').data
    held = np.searchsorted(local['timestamp'].astype(np.int64) * 1000,
                           bag['/quad/odom'].stamp_ns, side='right') - 1
    for axis, ned, sign in (('x', 'y', 1), ('y', 'x', 1), ('z', 'z', -1),
                            ('vx', 'vy', 1), ('vy', 'vx', 1), ('vz', 'vz', -1)):
        assert_allclose(state[:, INDEX[axis]], sign * np.asarray(local[ned])[held], atol=1e-4,
                        err_msg=axis)


@pytest.mark.parametrize('name', [p.name for p in LOGS])
def test_the_hover_thrust_is_the_weight_and_the_label_is_the_fault_state(imported, name):
    log, bag = imported[name]
    record = json.loads(bag.custom_data[RECORD_KEY])
    assert record['log'] == name and record['vehicle'] == 'rflymad_x450'
    assert record['parameters']['MAV_TYPE'] == 2
    takeoff, onset = record['takeoff_ns'], record['label']['last_healthy_ns']
    thrust = bag['/quad/thrust_cmd']
    hover = (thrust.stamp_ns > takeoff + 5e9) & (thrust.stamp_ns < onset - 5e8)
    weight = VEHICLE.mass * VEHICLE.gravity
    assert abs(thrust.values['effort'][hover].sum(axis=1).mean() / weight - 1.0) < 0.10
    label = log.get_dataset('rfly_ctrl_lxl').data
    faulty = np.asarray(label['mode']) != 0
    fault = bag['/quad/fault_state'].values['position']
    assert_array_equal(fault[~faulty], 1.0)
    assert_allclose(fault[faulty], column(label, [f'controls[{i}]' for i in range(4)])[faulty])
    first = int(np.argmax(faulty))
    assert record['label']['first_faulty_ns'] == int(label['timestamp'][first]) * 1000
    assert onset == int(label['timestamp'][first - 1]) * 1000


@pytest.fixture(scope='module')
def bad_logs(tmp_path_factory):
    """A truncated log, one without actuator outputs, a hexacopter's and a file that is not a
    ULog, each made from a shipped log."""
    folder = tmp_path_factory.mktemp('bad')
    source = LOGS[0]
    data = source.read_bytes()
    (folder / 'truncated.ulg').write_bytes(data[:len(data) // 2])
    names = [d.name for d in ULog(str(source)).data_list if d.name != 'actuator_outputs']
    ULog(str(source), message_name_filter_list=names).write_ulog(str(folder / 'no_pwm.ulg'))
    hexa = ULog(str(source))
    hexa.initial_parameters['MAV_TYPE'] = 13
    hexa.write_ulog(str(folder / 'hexa.ulg'))
    (folder / 'text.ulg').write_text('not a flight log\n')
    return folder


@pytest.mark.parametrize('file, says', [
    ('truncated.ulg', 'cut short (its last message lacks'),
    ('no_pwm.ulg', "no actuator_outputs (the motors' PWM): cannot import it"),
    ('hexa.ulg', 'a vehicle with 6 rotors; rflymad_x450 has 4'),
    ('text.ulg', 'not a ULog file (no ULog header)')])
def test_a_bad_log_is_one_line_and_exit_2(bad_logs, tmp_path, capsys, file, says):
    with pytest.raises(FlightLogError, match=says.replace('(', r'\(').replace(')', r'\)')):
        import_log(bad_logs / file, VEHICLE, tmp_path / 'bag')
    status = cli.main(['import', str(bad_logs / file), '--vehicle', 'rflymad_x450', '--bag',
                       str(tmp_path / 'bag')])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and says in err, err
    assert not (tmp_path / 'bag').exists()                    # nothing half written


def test_a_vehicle_in_newtons_or_a_bag_that_exists_is_refused(tmp_path, capsys):
    newtons = load_model_config('os4').vehicle
    with pytest.raises(FlightLogError, match='takes thrusts in newtons'):
        import_log(LOGS[0], newtons, tmp_path / 'bag')
    (tmp_path / 'bag').mkdir()
    assert cli.main(['import', str(LOGS[0]), '--vehicle', 'rflymad_x450', '--bag',
                     str(tmp_path / 'bag')]) == 2
    assert 'already exists' in capsys.readouterr().err
    assert cli.main(['import', str(tmp_path / 'none.ulg'), '--vehicle', 'rflymad_x450',
                     '--bag', str(tmp_path / 'b')]) == 2
    assert 'no such file' in capsys.readouterr().err


def test_the_disarmed_output_makes_no_thrust(imported):
    log, bag = imported[LOGS[0].name]
    pwm = log.get_dataset('actuator_outputs').data['output[0]']
    effort = bag['/quad/thrust_cmd'].values['effort'][:, 0]
    assert (pwm < VEHICLE.pwm_min).any() and np.all(effort[pwm < VEHICLE.pwm_min] == 0.0)
    assert np.all(effort[pwm >= VEHICLE.pwm_min] > 0.0)

