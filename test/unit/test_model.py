"""Rigid-body model, allocation and the RK4 integrator against scipy."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose
import pytest
from scipy.integrate import solve_ivp

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.model import (
    allocation,
    dynamics,
    PITCH,
    ROLL,
    STATE_SIZE,
    VZ,
    X,
    Y,
    YAW,
    YAW_RATE,
    Z,
)
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()
VEHICLE = CONFIG.vehicle


def test_hover_is_an_equilibrium():
    hover = np.full(4, VEHICLE.mass * VEHICLE.gravity / 4)
    state = np.zeros(STATE_SIZE)
    state[[X, Y, Z, YAW]] = [1.0, -2.0, 3.0, 0.7]
    assert_allclose(dynamics(0.0, state, hover, VEHICLE), np.zeros(STATE_SIZE), atol=1e-12)


def test_free_fall_without_thrust():
    plant = Plant(VEHICLE, CONFIG.rotor, substeps=5, initial_state=np.zeros(STATE_SIZE))
    for _ in range(200):
        plant.step(np.zeros(4), 0.005)
    assert_allclose(plant.state[Z], -0.5 * VEHICLE.gravity * 1.0 ** 2, rtol=1e-12)
    assert_allclose(plant.state[VZ], -VEHICLE.gravity, rtol=1e-12)


def test_pure_yaw_torque_spins_only_yaw():
    hover = VEHICLE.mass * VEHICLE.gravity / 4
    delta = 0.1
    thrusts = np.array([hover - delta, hover + delta, hover - delta, hover + delta])
    deriv = dynamics(0.0, np.zeros(STATE_SIZE), thrusts, VEHICLE)
    expected = VEHICLE.drag_coeff / VEHICLE.thrust_coeff * 4 * delta / VEHICLE.inertia_z
    assert_allclose(deriv[YAW_RATE], expected, rtol=1e-12)
    others = np.delete(deriv, YAW_RATE)
    assert_allclose(others, np.zeros(STATE_SIZE - 1), atol=1e-12)


def test_allocation_matches_eq2():
    thrusts = np.array([1.0, 2.0, 3.0, 4.0])
    u = allocation(thrusts, VEHICLE)
    ratio = VEHICLE.drag_coeff / VEHICLE.thrust_coeff
    assert_allclose(u, [10.0, 2.0, 2.0, ratio * (2 + 4 - 1 - 3)], rtol=1e-14)


def test_roll_torque_rolls_towards_the_weak_side():
    # Rotor 4 (left, +y_b) stronger than rotor 2: positive roll torque (right wing down, REP 103).
    hover = VEHICLE.mass * VEHICLE.gravity / 4
    thrusts = np.array([hover, hover - 0.05, hover, hover + 0.05])
    assert dynamics(0.0, np.zeros(STATE_SIZE), thrusts, VEHICLE)[ROLL + 1] > 0.0
    thrusts = np.array([hover - 0.05, hover, hover + 0.05, hover])   # rear stronger
    assert dynamics(0.0, np.zeros(STATE_SIZE), thrusts, VEHICLE)[PITCH + 1] > 0.0


@pytest.mark.parametrize('scenario_name', ['paper_fig4_ftsmc'])
def test_rk4_agrees_with_solve_ivp_over_the_paper_scenario(scenario_name):
    scenario = load_scenario(scenario_name)
    result = simulate(scenario, CONFIG)
    dt = scenario.period_ns / 1e9
    state = scenario.initial_state.copy()
    worst_position = worst_angle = 0.0
    for k in range(scenario.steps):
        applied = result.thrust_applied[k]
        solution = solve_ivp(lambda t, x: dynamics(t, x, applied, VEHICLE), (0.0, dt), state,
                             method='DOP853', rtol=1e-10, atol=1e-12)
        state = solution.y[:, -1]
        reference = result.state[k + 1] if k + 1 < scenario.steps else result.final_state
        worst_position = max(worst_position, np.abs(state[[X, Y, Z]] - reference[[X, Y, Z]]).max())
        worst_angle = max(worst_angle,
                          np.abs(state[[ROLL, PITCH, YAW]] - reference[[ROLL, PITCH, YAW]]).max())
    assert worst_position < 1e-6
    assert worst_angle < 1e-6
