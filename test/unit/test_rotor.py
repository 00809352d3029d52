"""Thrust limits and the optional DC-motor model."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.testing import assert_allclose

from quad_ftc_ros.core.model import STATE_SIZE, Z
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()


def test_thrust_is_limited_to_zero_and_fmax():
    plant = Plant(CONFIG.vehicle, CONFIG.rotor, substeps=5, initial_state=np.zeros(STATE_SIZE))
    assert_allclose(plant.produced_thrusts(np.array([-1.0, 9.0, 1.0, 2.0])),
                    [0.0, CONFIG.vehicle.max_thrust, 1.0, 2.0])


def test_motor_model_settles_on_the_commanded_thrust_with_a_lag():
    rotor = dataclasses.replace(CONFIG.rotor, enabled=True)
    plant = Plant(CONFIG.vehicle, rotor, substeps=5, initial_state=np.zeros(STATE_SIZE))
    command = np.full(4, 2.0)
    plant.step(command, 0.005)
    first = plant.produced_thrusts(command)
    assert np.all(first < 1.7)          # one period in, still near hover thrust (1.59 N)
    for _ in range(600):
        plant.step(command, 0.005)
    assert_allclose(plant.produced_thrusts(command), command, rtol=1e-6)
    assert plant.state[Z] > 0.0         # more than hover thrust: climbing
