"""The state estimator on a flight log: the SIL log's IMU and a pose stream made from its
ground truth, judged against that truth; EKF2 beside it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pyulog import ULog

from quad_ftc_ros.bags.flight_log import FlightLogError, read_log
from quad_ftc_ros.core.state_estimators.registry import parse_state_estimator
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.flight_state import hover, poses, PoseStream, run_on_log, Truth
from quad_ftc_ros.reports.flight_logs import times_better
from test.conftest import REPO

SIL = REPO / 'data' / 'rflymad' / 'sil_hover_motor1_k0.4.ulg'
HIL = REPO / 'data' / 'rflymad' / 'hil_hover_motor1_k0.0.ulg'
VEHICLE = load_model_config('rflymad_x450').vehicle
EKF = parse_state_estimator('ekf', 'test')


@pytest.fixture(scope='module')
def judged():
    return run_on_log(SIL, EKF, VEHICLE)


def test_the_ekf_on_the_sil_logs_imu_tracks_the_ground_truth(judged):
    own, ekf2 = judged
    assert own.position_rms < 0.01 and own.attitude_rms < 0.002 and own.velocity_rms < 0.05
    # EKF2 has no motion capture: judged the same way, it is the coarser reference
    assert ekf2.position_rms > own.position_rms and ekf2.warned == {}


def test_a_noisier_pose_stream_gives_larger_errors(judged):
    noisy, _ = run_on_log(SIL, EKF, VEHICLE, stream=PoseStream(position_noise=0.02,
                                                               attitude_noise=0.02))
    assert noisy.position_rms > 2 * judged[0].position_rms
    assert noisy.attitude_rms > 2 * judged[0].attitude_rms


def test_the_pose_stream_has_its_rate_latency_and_noise():
    log = read_log(SIL)
    truth = Truth(log, SIL)
    start, end = hover(log, SIL)
    stream = PoseStream(rate=40.0, latency=0.02, position_noise=0.0, attitude_noise=0.0)
    made = poses(truth, start, end, stream)
    described = np.array([pose.stamp_ns for _, pose in made])
    assert np.all(np.diff(described) == 25_000_000)
    assert all(delivered - pose.stamp_ns == 20_000_000 for delivered, pose in made)
    exact = np.array([pose.position for _, pose in made])
    np.testing.assert_allclose(exact, truth.position_at(described), atol=1e-12)
    noisy = poses(truth, start, end, dataclasses.replace(stream, position_noise=0.01))
    spread = np.array([pose.position for _, pose in noisy]) - exact
    assert 0.008 < spread.std() < 0.012
    again = poses(truth, start, end, dataclasses.replace(stream, position_noise=0.01))
    assert [p for _, p in again] == [p for _, p in noisy]           # seeded


def test_a_log_without_ground_truth_is_one_line():
    with pytest.raises(FlightLogError, match='no vehicle_local_position_groundtruth, '
                       'vehicle_attitude_groundtruth'):
        run_on_log(HIL, EKF, VEHICLE)


def test_the_hover_ends_at_the_labels_last_healthy_sample():
    log = ULog(str(SIL))
    start, end = hover(log, SIL)
    lxl = log.get_dataset('rfly_ctrl_lxl').data
    healthy = lxl['timestamp'][np.flatnonzero(lxl['mode'] == 0)[-1]] * 1000
    assert end == healthy and end - start > 10e9


@pytest.mark.parametrize('own, reference, words', [
    (1.0, 4.0, '4.0x smaller'), (4.0, 1.0, '4.0x larger'), (2.0, 2.0, 'as large')])
def test_an_error_against_the_references(own, reference, words):
    assert times_better(own, reference) == words
