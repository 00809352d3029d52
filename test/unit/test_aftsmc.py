"""The active FT-SMC: told of the fault one detection delay late, it allocates with the
estimate (the applied thrusts then produce U exactly), and its switch is bumpless."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.testing import assert_allclose
import pytest

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.controllers.host import ControllerHost
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.model import allocation, STATE_SIZE
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.metrics import result_metrics

CONFIG = load_model_config()
ONSET = 400                # rotor 1 at k = 0.75 from t = 2 s = step 400


def flown_by(law: str, scenario: str = 'paper_fig4_ftsmc', **params):
    spec = parse_controller({'name': law, 'params': params}, 'test')
    return simulate(load_scenario(scenario).with_controller(spec), CONFIG)


def test_the_fault_is_known_one_detection_delay_late_and_then_allocated_around():
    active, passive = flown_by('aftsmc', detection_delay=0.01), flown_by('ftsmc')
    lag = 2                                                    # 10 ms at 200 Hz
    # until the report arrives the active law commands what the passive one does
    assert_allclose(active.thrust_cmd[:ONSET + lag], passive.thrust_cmd[:ONSET + lag], atol=0)
    assert not np.allclose(active.thrust_cmd[ONSET + lag], passive.thrust_cmd[ONSET + lag])
    # from then on what the rotors produce is what the law asked for, wherever it is feasible
    later = range(ONSET + lag, len(active.t))
    produced = np.array([allocation(active.thrust_applied[k], CONFIG.vehicle) for k in later])
    feasible = np.all(active.thrust_cmd[list(later)] < CONFIG.vehicle.max_thrust - 1e-9, axis=1)
    assert feasible.mean() > 0.9
    assert_allclose(produced[feasible], active.effort[list(later)][feasible], atol=1e-9)


def test_the_switch_restores_the_integrals_of_the_onset_step():
    spec = parse_controller({'name': 'aftsmc', 'params': {'detection_delay': 0.02}}, 'test')
    host = ControllerHost(spec, CONFIG.vehicle, control_rate=200.0)
    state, reference = np.zeros(STATE_SIZE), load_scenario('nominal').reference
    healthy, faulty = np.ones(4), np.array([0.75, 1.0, 1.0, 1.0])
    integrals = []
    for k in range(12):
        state[4] = -0.01 * k                       # sinking: the z integral runs
        report = healthy if k < 9 else faulty      # the fault acted from step 9 - 4 = 5
        host.step(k * 5_000_000, state, reference, report)
        integrals.append([c.integral for c in host.law.channels.values()])
    z = list(host.law.channels).index('z')
    assert integrals[8][z] != integrals[5][z]      # it had integrated on
    # at step 9 the integrals went back to those after step 5, then integrated once more
    expected = integrals[5][z] + 0.01 * 9 * 0.005
    assert_allclose(integrals[9][z], expected, rtol=1e-12)


def test_a_lost_rotor_is_not_inverted():
    scenario = load_scenario('paper_fig4_ftsmc')
    lost = dataclasses.replace(scenario, faults=(Fault(rotor=2, k=0.0, start=2.0),),
                               duration=3.0).with_controller(parse_controller('aftsmc', 't'))
    with np.errstate(all='ignore'):
        result = simulate(lost, CONFIG)
    assert np.all(np.isfinite(result.thrust_cmd))
    assert result.thrust_cmd.max() <= CONFIG.vehicle.max_thrust


def test_a_detection_delay_below_one_period_is_refused():
    spec = parse_controller({'name': 'aftsmc', 'params': {'detection_delay': 0.001}}, 'test')
    with pytest.raises(ConfigError, match='at least one control period'):
        ControllerHost(spec, CONFIG.vehicle, control_rate=200.0)


def test_active_beats_passive_on_the_altitude_dip_of_fig4():
    active = result_metrics(flown_by('aftsmc'))
    passive = result_metrics(flown_by('ftsmc'))
    assert active.axes['z'].max_deviation < 0.2 * passive.axes['z'].max_deviation
