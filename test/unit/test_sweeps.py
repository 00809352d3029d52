"""The delay search finds a known optimum; the fault envelope respects the physical bound."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quad_ftc_ros.campaigns.sweeps import delay_search, fault_envelope, physical_bound
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.model import STATE_NAMES, X
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.criteria import transient_cost

CONFIG = load_model_config()


def synthetic_cost(result) -> float:
    """A bowl in the delays each run had, its bottom at 20 ms for roll and 0 for x."""
    delays = result.scenario.delays
    return 1.0 + (delays[STATE_NAMES.index('roll')] - 0.02) ** 2 + delays[X] ** 2


@pytest.mark.slow
def test_delay_search_finds_a_known_optimum():
    grid = np.arange(0, 11) * 0.005
    # (1 s, before the fault: the cost is synthetic, and a fault after the end is refused)
    scenario = dataclasses.replace(load_scenario('paper_fig4_dsf'), duration=1.0, faults=())
    curves = delay_search(scenario, states=['roll', 'x'], cost=synthetic_cost,
                          grids={'roll': grid, 'x': grid}, workers=2)
    roll, x = curves
    assert roll.optimum == pytest.approx(0.02) and roll.shape == 'improves, then deteriorates'
    assert x.optimum == 0.0 and x.shape == 'deteriorates from zero'
    assert roll.cost_at(0.02) == pytest.approx(1.0 + 0.25 ** 2)   # x stays at Table I


def test_transient_cost_is_worse_for_a_large_uniform_delay():
    scenario = load_scenario('paper_fig4_ftsmc')
    slow = dataclasses.replace(scenario, delays=np.full(12, 0.1))
    assert (transient_cost(simulate(slow, CONFIG))
            > 2 * transient_cost(simulate(scenario, CONFIG)))


@pytest.mark.slow
def test_fault_envelope_never_goes_below_the_physical_bound():
    weak = dataclasses.replace(CONFIG, vehicle=dataclasses.replace(
        CONFIG.vehicle, max_thrust=1.05 * CONFIG.vehicle.hover_thrust))
    bound = physical_bound(weak)
    assert bound == pytest.approx(1 / 1.05)
    scenario = parse_scenario({'name': 'small_step', 'duration': 8.0,
                               'reference': {'x': 0.5, 'y': 0.5},
                               'faults': [{'rotor': 1, 'k': 1.0, 'start': 1.0}]}, 'test')
    ks = np.round(np.arange(1.0, 0.89, -0.01), 6)
    envelope = fault_envelope(scenario, ks=ks, config=weak, workers=2)
    for rotor, k in envelope.items():
        assert not math.isnan(k), f'rotor {rotor} does not even track healthy'
        assert k >= bound - 1e-9, f'rotor {rotor}: k = {k} below the bound {bound:.3f}'
