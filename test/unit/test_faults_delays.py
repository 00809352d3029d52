"""LOE fault schedule and the per-state delay line."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.delays import delay_vector, StateDelayLine, TABLE_I
from quad_ftc_ros.core.faults import Fault, FaultSchedule
from quad_ftc_ros.core.model import STATE_NAMES, STATE_SIZE
from quad_ftc_ros.core.scenario import load_scenario

PERIOD = 5_000_000   # 200 Hz [ns]


def test_fault_onset_and_offset_at_the_exact_step():
    schedule = FaultSchedule([Fault(rotor=3, k=0.6, start=1.0, end=1.5)])
    stamps = np.arange(400) * PERIOD
    k3 = np.array([schedule.effectiveness(int(s))[2] for s in stamps])
    assert_array_equal(np.nonzero(k3 < 1.0)[0], np.arange(200, 300))
    assert np.all(k3[200:300] == 0.6)
    others = np.array([np.delete(schedule.effectiveness(int(s)), 2) for s in stamps])
    assert np.all(others == 1.0)


def test_applied_thrust_scales_only_the_faulty_rotor():
    schedule = FaultSchedule([Fault(rotor=1, k=0.75, start=0.0)])
    assert_allclose(schedule.apply(0, np.array([2.0, 1.0, 1.0, 1.0])), [1.5, 1.0, 1.0, 1.0])


def test_scenario_fault_reaches_the_plant_from_its_step():
    result = simulate(load_scenario('paper_fig4_ftsmc'))
    onset = 400   # 2.0 s at 200 Hz
    assert np.all(result.fault_k[:onset] == 1.0)
    assert np.all(result.fault_k[onset:, 0] == 0.75) and np.all(result.fault_k[:, 1:] == 1.0)
    assert_allclose(result.thrust_applied[onset:, 0], 0.75 * result.thrust_cmd[onset:, 0])
    assert_array_equal(result.thrust_applied[:onset], result.thrust_cmd[:onset])


def test_every_component_is_delayed_by_its_own_tau():
    delays = delay_vector(TABLE_I)
    line = StateDelayLine(delays)
    lags = np.round(delays * 1e9 / PERIOD).astype(int)
    history = np.arange(300)[:, None] * 100.0 + np.arange(STATE_SIZE)[None, :]
    for k in range(300):
        line.push(k * PERIOD, history[k])
        released = line.release(k * PERIOD)
        expected = history[np.maximum(k - lags, 0), np.arange(STATE_SIZE)]
        assert_array_equal(released, expected)


def test_delay_line_between_stamps_and_before_the_first_sample():
    line = StateDelayLine(delay_vector({'x': 0.25}))
    line.push(1_000_000_000, np.full(STATE_SIZE, 1.0))
    line.push(1_100_000_000, np.full(STATE_SIZE, 2.0))
    assert line.release(1_100_000_000)[STATE_NAMES.index('x')] == 1.0   # nothing 0.25 s old
    line.push(1_260_000_000, np.full(STATE_SIZE, 3.0))
    # t - tau = 1.01 s: the latest sample at or before it is the one stamped 1.0 s.
    assert line.release(1_260_000_000)[STATE_NAMES.index('x')] == 1.0
    line.push(1_360_000_000, np.full(STATE_SIZE, 4.0))
    assert line.release(1_360_000_000)[STATE_NAMES.index('x')] == 2.0
    assert line.release(1_360_000_000)[STATE_NAMES.index('y')] == 4.0


def test_delay_line_refuses_time_going_backwards():
    line = StateDelayLine(np.zeros(STATE_SIZE))
    line.push(10, np.zeros(STATE_SIZE))
    with pytest.raises(ValueError, match='older than the last sample'):
        line.push(5, np.zeros(STATE_SIZE))


def test_dsf_scenario_feeds_back_table_i_delays():
    result = simulate(load_scenario('paper_fig4_dsf'))
    x = STATE_NAMES.index('x')
    lag = 50   # 0.25 s
    assert_array_equal(result.state_delayed[lag:, x], result.state[:-lag, x])
