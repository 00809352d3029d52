"""quad-ftc identify: what a flight log's healthy hover tells of its vehicle, with intervals, and
what it cannot tell; each rule on both sides."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyulog import ULog

from quad_ftc_ros import cli
from quad_ftc_ros.bags.flight_log import FlightLogError
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.identify import (
    Fit,
    identify,
    LAG_PINNED,
    lag_pinned,
    lagged,
    LEAST_HOVER,
    regress,
)
from test.conftest import REPO

LOGS = REPO / 'data' / 'rflymad'
HIL = LOGS / 'hil_hover_motor1_k0.0.ulg'
SIL = LOGS / 'sil_hover_motor1_k0.4.ulg'
VEHICLE = load_model_config('rflymad_x450').vehicle


@pytest.fixture(scope='module')
def hil():
    return identify(HIL, VEHICLE)


def test_the_hover_gives_the_thrust_coefficient_by_the_weight(hil):
    ct = hil.fits[0]
    assert ct.name.startswith('thrust coefficient') and ct.determined
    assert ct.low < ct.value < ct.high and abs(ct.value / VEHICLE.thrust_coeff - 1.0) < 0.03
    force, per_mass = hil.specific_force      # the accelerometer's check beside it
    assert abs(per_mass - VEHICLE.gravity) < 0.3 and 9.0 < force < 10.5


def test_the_moment_fits_come_with_intervals_and_the_vehicle_they_give(hil):
    names = [fit.name for fit in hil.fits]
    assert names[1:] == ['roll inertia Ix', 'pitch inertia Iy', 'rotor drag Cm (Iz kept)']
    assert all(fit.determined and fit.low < fit.value < fit.high for fit in hil.fits)
    v = hil.vehicle
    assert (v.inertia_x, v.inertia_y, v.drag_coeff) == tuple(f.value for f in hil.fits[1:])
    assert v.inertia_z == VEHICLE.inertia_z and v.name == 'rflymad_x450_identified'
    assert v.motor_time_constant in hil.lag_residuals


def test_a_log_whose_commands_are_logged_at_10_hz_gives_no_moment_fit():
    sil = identify(SIL, VEHICLE)
    assert sil.command_rate < 20.0 and [f.name for f in sil.fits] == [sil.fits[0].name]
    assert 'not fitted: the commands are logged at 10 Hz' in dict(sil.rows())['moments']


@pytest.mark.parametrize('best, pinned', [(1.0 - LAG_PINNED - 0.01, True),
                                          (1.0 - LAG_PINNED + 0.01, False)])
def test_a_lag_is_pinned_down_only_by_a_residual_that_much_smaller(best, pinned):
    assert lag_pinned({0.0: best, 0.01: 1.0, 0.02: 0.999}) is pinned


def test_an_interval_that_reaches_zero_or_infinity_is_not_determined():
    assert Fit('a', 'u', 1.0, 0.5, 2.0, 1.0, 0.1).determined
    assert not Fit('a', 'u', 1.0, -0.5, 2.0, 1.0, 0.1).determined
    assert not Fit('a', 'u', 1.0, 0.5, math.inf, 1.0, 0.1).determined
    assert 'not determined' in Fit('a', 'u', 1.0, 0.5, math.inf, 1.0, 0.1).row()[1]


def test_regress_finds_a_known_slope_within_its_interval():
    rng = np.random.default_rng(3)
    x = rng.normal(size=4000)
    slope, half, rms = regress(x, 2.5 * x + 0.3 + rng.normal(scale=0.5, size=x.size))
    assert abs(slope - 2.5) < half < 0.05 and rms == pytest.approx(0.5, rel=0.05)


def test_lagged_thrust_follows_a_step_by_its_time_constant():
    stamps = (np.arange(101) * 1e6).astype(np.int64)          # 1 ms apart
    command = np.where(np.arange(101)[:, None] >= 1, 1.0, 0.0) * np.ones((1, 4))
    out = lagged(stamps, command, 0.02)
    assert out[1, 0] == 0.0 and out[21, 0] == pytest.approx(1.0 - math.exp(-1.0), rel=1e-9)
    np.testing.assert_array_equal(lagged(stamps, command, 0.0), command)


def test_identify_writes_a_vehicle_file_that_reads_back(tmp_path, capsys, hil):
    out = tmp_path / 'x450.yaml'
    assert cli.main(['identify', str(HIL), '--vehicle', 'rflymad_x450', '--out', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'thrust coefficient Ct [N s^2]' in printed and 'motor time constant' in printed
    read = load_model_config(str(out)).vehicle
    assert read.name == 'rflymad_x450_identified'
    assert read.inertia_x == pytest.approx(hil.vehicle.inertia_x, rel=1e-12)
    assert read.drag_coeff == pytest.approx(hil.vehicle.drag_coeff, rel=1e-12)
    assert read.thrust_coeff == pytest.approx(hil.vehicle.thrust_coeff, rel=1e-12)
    assert '# each fit, its 95 % interval' in out.read_text()
    assert cli.main(['identify', str(HIL), '--vehicle', 'rflymad_x450', '--out', str(out)]) == 2
    assert 'already exists' in capsys.readouterr().err


@pytest.fixture(scope='module')
def short_logs(tmp_path_factory):
    """A log cut before its hover is long enough, and one that never takes off."""
    folder = tmp_path_factory.mktemp('short')
    log = ULog(str(HIL))
    takeoff = next(t for t, landed in zip(log.get_dataset('vehicle_land_detected').data[
        'timestamp'], log.get_dataset('vehicle_land_detected').data['landed']) if not landed)
    short = ULog(str(HIL))
    label = short.get_dataset('rfly_ctrl_lxl').data
    label['mode'][label['timestamp'] > takeoff + (2.0 + LEAST_HOVER) * 1e6] = 1
    short.write_ulog(str(folder / 'short.ulg'))
    grounded = ULog(str(HIL))
    grounded.get_dataset('vehicle_land_detected').data['landed'][:] = 1
    grounded.write_ulog(str(folder / 'grounded.ulg'))
    return folder


@pytest.mark.parametrize('file, says', [('short.ulg', 'is shorter than 3 s'),
                                        ('grounded.ulg', 'no takeoff')])
def test_a_log_without_a_hover_is_one_line_and_exit_2(short_logs, capsys, file, says):
    with pytest.raises(FlightLogError, match=says):
        identify(short_logs / file, VEHICLE)
    assert cli.main(['identify', str(short_logs / file), '--vehicle', 'rflymad_x450']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err, err
