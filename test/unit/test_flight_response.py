"""A rotor failure's turn, measured alike on a log's gyro and a simulated flight: each rule of
the measurement (the hover it departs from, the onset's threshold, the slopes' window, the
span of the peak) on series whose answer is known, then on a shipped log and on the X450."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from quad_ftc_ros.bags.flight_log import label, read_log_of
from quad_ftc_ros.core.vehicle import load_model_config, thrust_from_command
from quad_ftc_ros.evaluation import flight_response
from quad_ftc_ros.evaluation.flight_response import (
    floor_given_as_none,
    floor_thrust,
    log_response,
    response,
    simulated_response,
)

RATE = 1000.0               # [Hz] of the made-up series
SEARCH = 1_000_000_000      # [ns]
# the rules' values, as docs/REPRODUCTION.md states them (not read from the module: a loosened
# rule must fail here)
ONSET_RATE = 0.05           # [rad/s]
PEAK_SPAN = 0.05            # [s]
LOG = Path(__file__).resolve().parents[2] / 'data' / 'rflymad' / 'hil_hover_motor1_k0.0.ulg'


def series(rates_of_t, seconds=1.5):
    """Stamps [ns] and body rates (N, 3) of ``rates_of_t`` (t [s] after the search: roll,
    pitch rates) from 1 s before the search."""
    t = np.arange(-1.0, seconds, 1.0 / RATE)
    roll, pitch = rates_of_t(t)
    stamps = SEARCH + np.round(t * 1e9).astype(np.int64)
    return stamps, np.column_stack([roll, pitch, np.zeros_like(t)])


def ramp(slope: float, begins: float = 0.1):
    """Both rates growing at ``slope`` [rad/s^2] from ``begins`` [s]."""
    return lambda t: (slope * np.clip(t - begins, 0.0, None),) * 2


def test_a_ramp_is_measured_at_its_slope_from_its_onset():
    turn = response(*series(ramp(30.0)), SEARCH)
    assert turn.peak == pytest.approx(30.0 * math.sqrt(2), rel=1e-9)
    # the onset: where the departure (42.4 rad/s^2 x t) first passes ONSET_RATE
    assert turn.after(SEARCH) == pytest.approx(0.1 + ONSET_RATE / (30 * math.sqrt(2)),
                                               abs=1.5 / RATE)


def test_the_onset_is_a_departure_from_the_hovers_own_rate():
    # a hover turning at 0.3 rad/s is no turn; the ramp on top of it is one
    offset = series(lambda t: tuple(0.3 + r for r in ramp(30.0)(t)))
    plain = series(ramp(30.0))
    assert response(*offset, SEARCH).onset == response(*plain, SEARCH).onset


def test_a_departure_below_the_threshold_is_no_turn():
    below = lambda t: (np.where(t > 0.1, 0.99 * ONSET_RATE, 0.0), np.zeros_like(t))  # noqa: E731
    with pytest.raises(ValueError, match='never departs from the hover by 0.05 rad/s'):
        response(*series(below), SEARCH)
    above = lambda t: (np.where(t > 0.1, 1.01 * ONSET_RATE, 0.0), np.zeros_like(t))  # noqa: E731
    assert response(*series(above), SEARCH).after(SEARCH) == pytest.approx(0.1, abs=1.5 / RATE)


def test_a_twitch_in_the_hover_before_the_search_is_not_the_turn():
    # 1 rad/s for 100 ms of the hover's 500: its median stays the hover's
    early = series(lambda t: (np.where((t > -0.3) & (t < -0.2), 1.0, 0.0) + ramp(30.0)(t)[0],
                              ramp(30.0)(t)[1]))
    assert response(*early, SEARCH).onset == response(*series(ramp(30.0)), SEARCH).onset


def test_the_peak_is_taken_within_its_span_of_the_onset():
    # 30 rad/s^2 from the onset, 300 from PEAK_SPAN + 20 ms after it: not the peak
    late = 0.1 + PEAK_SPAN + 0.02

    def steeper_later(t):
        rate = 30.0 * np.clip(t - 0.1, 0.0, None) + 270.0 * np.clip(t - late, 0.0, None)
        return rate, rate

    assert response(*series(steeper_later), SEARCH).peak == pytest.approx(30.0 * math.sqrt(2),
                                                                           rel=1e-6)
    # ... and one inside the span is
    inside = 0.1 + PEAK_SPAN - 0.02

    def steeper_inside(t):
        rate = 30.0 * np.clip(t - 0.1, 0.0, None) + 270.0 * np.clip(t - inside, 0.0, None)
        return rate, rate

    assert response(*series(steeper_inside), SEARCH).peak == pytest.approx(
        300.0 * math.sqrt(2), rel=1e-6)


def test_the_slopes_average_over_their_window():
    # a rate stepping up 0.1 rad/s every 4 ms: its differences are 0 or 100 rad/s^2, its slope
    # over 12 ms the mean, 25 rad/s^2 per axis, within the quantisation of three steps
    stairs = lambda t: (0.1 * np.floor(np.clip(t - 0.1, 0.0, None) / 0.004),) * 2  # noqa: E731
    peak = response(*series(stairs), SEARCH).peak / math.sqrt(2)
    assert 20.0 < peak < 35.0, peak


def test_no_hover_or_no_samples_is_one_clear_error():
    stamps, rates = series(ramp(30.0))
    after = stamps >= SEARCH
    with pytest.raises(ValueError, match='no rates in the 0.5 s of hover before the search'):
        response(stamps[after], rates[after], SEARCH)
    sparse = np.r_[np.flatnonzero(~after), np.flatnonzero(after)[150::100]]
    with pytest.raises(ValueError, match='fewer than 2 rates within 12 ms'):
        response(stamps[sparse], rates[sparse], SEARCH)


def test_a_logs_turn_begins_within_its_labels_interval_and_turns_like_a_total_loss():
    vehicle = load_model_config('rflymad_x450').vehicle
    log = read_log_of(LOG, vehicle)
    turn, fault = log_response(log, LOG.name), label(log)
    assert fault['last_healthy_ns'] < turn.onset * 1e9 < fault['first_faulty_ns']
    # losing the hover thrust of motor 1 (m g / 4 at 0.159 m on both axes): the vehicle
    # file's inertia puts it at 47 rad/s^2 (the log's vehicle turns harder)
    hover = vehicle.mass * vehicle.gravity / 4
    open_loop = math.sqrt(2) * 0.159099 * hover / vehicle.inertia_x
    assert open_loop < turn.peak < 2 * open_loop, (turn.peak, open_loop)


def test_the_simulated_x450_turns_by_its_loss_and_no_harder_than_its_physics():
    """The peak falls with the thrust kept; at a total loss it is at most the open-loop
    moment over the inertia (the law's counter-moment only takes from it) and most of it."""
    config = load_model_config('rflymad_x450')
    v = config.vehicle
    peaks = [simulated_response(config, k).peak for k in (0.0, 0.4, 0.8)]
    assert peaks[0] > peaks[1] > peaks[2] > 0.0
    open_loop = math.sqrt(2) * 0.159099 * (v.mass * v.gravity / 4) / v.inertia_x
    assert 0.6 * open_loop < peaks[0] <= open_loop, (peaks[0], open_loop)
    # a lighter roll and pitch inertia turns harder
    light = dataclasses.replace(config, vehicle=dataclasses.replace(
        v, inertia_x=0.7 * v.inertia_x, inertia_y=0.7 * v.inertia_y))
    assert simulated_response(light, 0.0).peak > 1.2 * peaks[0]


def test_the_motor_at_the_pwm_floor_gives_what_the_vehicle_made_less_the_others():
    """On the k0.0 log, 40-140 ms after the label: motor 2 at 1000 us gives next to nothing
    (the curve says 1.57 N); the labelled motor counted as giving none and the floor motor
    not counted among the others, the thrust made is the others' to within 0.2 N."""
    vehicle = load_model_config('rflymad_x450').vehicle
    floor = floor_thrust(read_log_of(LOG, vehicle), LOG.name, vehicle)
    assert floor.motors == (2,) and floor.samples >= 5
    assert floor.curve == pytest.approx(1.5707, abs=1e-3)
    assert -0.2 < floor.floor < 0.2 and floor.made == pytest.approx(floor.others, abs=0.2)
    assert floor.made == pytest.approx(floor.others + floor.floor)


def test_a_window_without_a_motor_at_the_floor_is_one_clear_error(monkeypatch):
    vehicle = load_model_config('rflymad_x450').vehicle
    monkeypatch.setattr(flight_response, 'FLOOR_WINDOW', (-0.5, -0.1))    # the hover before
    with pytest.raises(ValueError, match='no motor the label does not name is at the PWM floor '
                                         r'\(1000 us\) -500--100 ms'):
        floor_thrust(read_log_of(LOG, vehicle), LOG.name, vehicle)


def test_the_floor_given_as_none_changes_the_floor_commands_alone():
    vehicle = load_model_config('rflymad_x450').vehicle
    floor = thrust_from_command(vehicle, vehicle.pwm_min)
    above = thrust_from_command(vehicle, vehicle.pwm_min + 1.0)      # one microsecond up
    commands = np.array([[floor, above, 3.68, 0.0]])
    assert floor_given_as_none(commands, vehicle).tolist() == [[0.0, above, 3.68, 0.0]]
