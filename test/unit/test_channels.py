"""What a fault estimator measures from the delayed feedback: the batch's rings give each
vehicle exactly the measurements of FeedbackChannels, and a channel waits for the rates it
needs when they are fed back later than its own component."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.estimators.channels import CHANNELS, FeedbackBatch, FeedbackChannels
from quad_ftc_ros.core.params import load_yaml
from quad_ftc_ros.core.scenario import parse_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.fdi import result_fdi_metrics
from test.conftest import REPO

CONFIG = load_model_config()
PERIOD_NS = 5_000_000


def test_a_batch_measures_for_each_vehicle_what_its_own_channels_measure():
    """Five vehicles with their own delays (0..20 ms on every state), a rotor lag, random
    feedback and commands, and 35 ms of feedback lost: every measurement, its presence, its
    thrusts, attitude, prediction and derivative equal, vehicle by vehicle."""
    vehicle = dataclasses.replace(CONFIG.vehicle, motor_time_constant=0.02)
    rng = np.random.default_rng(3)
    delays = rng.integers(0, 5, size=(12, 5)) * 0.005
    batch = FeedbackBatch(vehicle, control_rate=200.0, delays=delays)
    alone = [FeedbackChannels(vehicle, control_rate=200.0, delays=delays[:, b])
             for b in range(5)]
    compared = 0
    for k in range(300):
        if 100 <= k < 107:
            continue
        state, thrusts = rng.standard_normal((12, 5)) * 0.1, 1.5 + rng.standard_normal((4, 5))
        step = batch.advance(k * PERIOD_NS, state, thrusts)
        assert [one.advance(k * PERIOD_NS, state[:, b], thrusts[:, b])
                for b, one in enumerate(alone)] == [step] * 5
        seen = batch.channels(step)
        predicted, jacobian = batch.predict(seen.thrusts, seen.attitude, seen.rates)
        for c, (component, output) in enumerate(CHANNELS):
            for b, one in enumerate(alone):
                wanted = one.measurement(step, component, output)
                assert (wanted is not None) == bool(seen.ok[c, b]), (k, b, component)
                if wanted is None:
                    continue
                compared += 1
                p, j = one.predict(np.ones(4), wanted.thrusts, wanted.attitude, wanted.rates,
                                   output)
                assert wanted.measured == seen.measured[c, b] and wanted.step == seen.step[c, b]
                np.testing.assert_allclose(p, predicted[c, b], rtol=1e-12, atol=1e-12)
                np.testing.assert_allclose(j, jacobian[:, c, b], rtol=1e-12, atol=1e-12)
                assert np.array_equal(wanted.thrusts, seen.thrusts[:, c, b])
                assert wanted.attitude == tuple(part[c, b] for part in seen.attitude)
    assert compared > 4000


@pytest.mark.parametrize('estimator', ['ekf', 'mm'])
def test_a_channel_waits_for_rates_fed_back_after_its_own_component(estimator):
    """The roll rate 20 ms late, everything else at once: the pitch, yaw and vertical
    channels need the roll rate of their own time, so they are measured 20 ms late too
    (measured at their component's delay, they would wait for ever and see nothing)."""
    record = {**load_yaml(REPO / 'msg_configs' / 'scenarios' / 'hover_fault.yaml'),
              'duration': 2.5, 'estimator': estimator, 'delays': {'roll_rate': 0.02},
              'faults': [{'rotor': 2, 'k': 0.6, 'start': 1.0}]}
    result = simulate(parse_scenario(record, 'test'), CONFIG)
    figures = result_fdi_metrics(result)
    assert figures.detection_time < 0.3 and figures.isolated == 1.0, figures
    np.testing.assert_allclose(result.fault_estimate[-1], [1.0, 0.6, 1.0, 1.0], atol=0.02)
