"""Eq. 13 as resolved: the mixer inverts eq. 2, and its saturation policy."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.testing import assert_allclose
import pytest

from quad_ftc_ros.core.mixer import mix, mixing_matrix
from quad_ftc_ros.core.model import allocation
from quad_ftc_ros.core.vehicle import load_model_config

VEHICLE = load_model_config().vehicle


def test_mixing_matrix_is_the_inverse_of_allocation():
    columns = np.stack([allocation(e, VEHICLE) for e in np.eye(4)], axis=1)
    assert_allclose(mixing_matrix(VEHICLE) @ columns, np.eye(4), atol=1e-12)


def test_allocation_of_mixer_is_identity_for_random_feasible_efforts():
    rng = np.random.default_rng(7)
    for _ in range(500):
        thrusts = rng.uniform(0.0, VEHICLE.max_thrust, 4)
        efforts = allocation(thrusts, VEHICLE)
        result = mix(efforts, VEHICLE)
        assert not result.saturated
        assert_allclose(allocation(result.thrusts, VEHICLE), efforts, rtol=1e-10, atol=1e-12)
        assert_allclose(result.thrusts, mixing_matrix(VEHICLE) @ efforts, atol=1e-12)


def test_yaw_gives_way_first():
    hover = 4 * VEHICLE.hover_thrust
    efforts = np.array([hover, 0.2, -0.1, 0.5])   # far more yaw torque than the rotors have
    result = mix(efforts, VEHICLE)
    produced = allocation(result.thrusts, VEHICLE)
    assert result.saturated and 0.0 < result.yaw_scale < 1.0
    assert_allclose(produced[:3], efforts[:3], atol=1e-12)      # U1..U3 kept exactly
    assert 0.0 < produced[3] < efforts[3]


def test_thrust_gives_way_before_roll_and_pitch():
    efforts = np.array([4 * VEHICLE.max_thrust, 1.0, 0.0, 0.0])  # full throttle plus roll
    result = mix(efforts, VEHICLE)
    produced = allocation(result.thrusts, VEHICLE)
    assert result.attitude_scale == 1.0 and result.thrust_shift < 0.0
    assert_allclose(produced[1:3], efforts[1:3], atol=1e-12)
    assert produced[0] < efforts[0]


def test_roll_and_pitch_scale_only_beyond_the_rotor_span():
    efforts = np.array([4 * VEHICLE.hover_thrust, 10.0, 0.0, 0.0])
    result = mix(efforts, VEHICLE)
    assert result.attitude_scale < 1.0
    assert result.thrusts.min() >= 0.0 and result.thrusts.max() <= VEHICLE.max_thrust


@pytest.mark.parametrize('u1', [-5.0, 0.0, 100.0])
def test_thrusts_always_within_limits(u1):
    rng = np.random.default_rng(3)
    small = dataclasses.replace(VEHICLE, max_thrust=1.7)
    for _ in range(200):
        efforts = np.concatenate([[u1], rng.normal(0.0, 2.0, 3)])
        thrusts = mix(efforts, small).thrusts
        assert thrusts.min() >= 0.0 and thrusts.max() <= small.max_thrust


# --- allocation with an active law's estimate ----------------------------------------------

def test_with_an_estimate_the_produced_thrusts_give_u_exactly():
    rng = np.random.default_rng(11)
    for _ in range(300):
        k_hat = rng.uniform(0.3, 1.0, 4)
        produced = rng.uniform(0.0, 1.0, 4) * k_hat * VEHICLE.max_thrust
        efforts = allocation(produced, VEHICLE)
        result = mix(efforts, VEHICLE, effectiveness=k_hat)
        assert not result.saturated
        assert np.all((result.thrusts >= 0.0) & (result.thrusts <= VEHICLE.max_thrust + 1e-12))
        assert_allclose(allocation(k_hat * result.thrusts, VEHICLE), efforts, atol=1e-10)


def test_with_an_estimate_saturation_keeps_each_rotor_within_what_it_can_give():
    k_hat = np.array([0.5, 1.0, 1.0, 1.0])
    hover = VEHICLE.mass * VEHICLE.gravity
    efforts = np.array([hover, 0.0, 0.2, 0.02])     # asks rotor 1 beyond k_hat F_max
    result = mix(efforts, VEHICLE, effectiveness=k_hat)
    assert result.saturated and result.yaw_scale != 1.0     # yaw gives way first
    assert np.all((result.thrusts >= 0.0) & (result.thrusts <= VEHICLE.max_thrust + 1e-12))
    produced = allocation(k_hat * result.thrusts, VEHICLE)
    assert_allclose(produced[:3], efforts[:3], atol=1e-9)  # thrust and attitude kept


def test_equal_estimates_of_one_give_the_passive_mix_bit_for_bit():
    rng = np.random.default_rng(5)
    for _ in range(200):
        efforts = rng.normal([6.4, 0.0, 0.0, 0.0], [4.0, 2.0, 2.0, 0.1])
        passive = mix(efforts, VEHICLE)
        assert np.array_equal(mix(efforts, VEHICLE, effectiveness=np.ones(4)).thrusts,
                              passive.thrusts)


def test_a_stuck_rotor_is_a_known_term_and_the_others_allocate_the_rest():
    stuck = np.array([np.nan, 1.2, np.nan, np.nan])      # rotor 2 gives 1.2 N, whatever
    hover = VEHICLE.mass * VEHICLE.gravity
    efforts = np.array([hover, 0.05, -0.1, 0.0])
    result = mix(efforts, VEHICLE, stuck=stuck)
    produced = result.thrusts.copy()
    produced[1] = 1.2
    got = allocation(produced, VEHICLE)
    assert_allclose(got[:3], efforts[:3], atol=1e-9)        # yaw is what gives way
    assert result.thrusts[1] == 0.0
