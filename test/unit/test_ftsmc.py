"""The FT-SMC law: reaching law on the altitude surface, setpoint inversion, anti-windup."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose
import pytest

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.controllers.ftsmc import sat, sign
from quad_ftc_ros.core.controllers.host import ControllerHost
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.model import dynamics, PITCH, ROLL, STATE_SIZE, VX, VZ, X, YAW, Z
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()
FTSMC = parse_controller('ftsmc', 'test')
GAINS = FTSMC.params.z


def ftsmc() -> ControllerHost:
    """The bundled FT-SMC with the mixer, at 200 Hz."""
    return ControllerHost(FTSMC, CONFIG.vehicle, control_rate=200.0)


@pytest.mark.parametrize('z, vz', [(-0.1, 0.05), (0.05, -0.2), (-2.0, 0.0), (1.5, 1.0)])
def test_altitude_surface_obeys_the_reaching_law(z, vz):
    state = np.zeros(STATE_SIZE)
    state[Z], state[VZ] = z, vz
    controller = ftsmc()
    output = controller.step(0, state, Reference())
    assert not output.mix.saturated
    accel = dynamics(0.0, state, output.thrusts, CONFIG.vehicle)[VZ]
    error, error_rate = -z, -vz
    surface = error_rate + GAINS.lam * error
    surface_rate = -accel + GAINS.lam * -vz + GAINS.ki * error
    assert_allclose(output.telemetry['surfaces'][2], surface, rtol=1e-12)
    assert_allclose(surface_rate, -GAINS.switch_gain * sat(surface / GAINS.boundary),
                    rtol=1e-9, atol=1e-9)


def test_sign_and_sat():
    assert (sign(-2.0), sign(0.0), sign(3.0)) == (-1, 0, 1)
    assert (sat(-5.0), sat(0.25), sat(7.0)) == (-1.0, 0.25, 1.0)


@pytest.mark.parametrize('yaw', [0.0, 0.6, -2.0])
def test_attitude_setpoint_points_the_thrust_axis_at_the_demand(yaw):
    state = np.zeros(STATE_SIZE)
    state[X], state[YAW] = -0.3, yaw         # 0.3 m short of x_ref: tilt towards +x (world)
    controller = ftsmc()
    output = controller.step(0, state, Reference(yaw=yaw))
    roll_d, pitch_d = output.telemetry['attitude_setpoint']
    cr, sr, sp = np.cos(roll_d), np.sin(roll_d), np.sin(pitch_d)
    axis = np.array([cr * sp * np.cos(yaw) + sr * np.sin(yaw),
                     cr * sp * np.sin(yaw) - sr * np.cos(yaw)])
    assert axis[0] > 0.0 and abs(axis[1]) < 1e-12


def test_commanded_tilt_is_limited():
    state = np.zeros(STATE_SIZE)
    controller = ftsmc()
    output = controller.step(0, state, Reference(x=100.0, y=-100.0))
    roll_d, pitch_d = output.telemetry['attitude_setpoint']
    tilt = np.arccos(np.cos(roll_d) * np.cos(pitch_d))
    assert_allclose(tilt, FTSMC.params.max_tilt, rtol=1e-9)


def test_no_integral_windup_on_the_ten_metre_step():
    scenario = load_scenario('paper_fig4_ftsmc')
    controller = ftsmc()
    state = np.zeros(STATE_SIZE)
    for k in range(400):   # 2 s far from the target: |S| stays outside the boundary layer
        controller.step(k * 5_000_000, state, scenario.reference)
    for name, channel in controller.law.channels.items():
        assert abs(channel.integral) <= channel.gains.integral_limit, name
    assert controller.law.channels['x'].integral == 0.0


def test_paper_fig4_ftsmc_tracks_the_step_under_the_fault():
    result = simulate(load_scenario('paper_fig4_ftsmc'), CONFIG)
    from quad_ftc_ros.evaluation.metrics import result_metrics
    metrics = result_metrics(result)
    assert result.fault_k[-1, 0] == 0.75          # the fault is active to the end
    for axis in ('x', 'y'):
        assert metrics.axes[axis].settling_time < 8.0
        assert metrics.axes[axis].final_error < 0.05
    assert metrics.axes['z'].max_deviation < 0.2
    assert metrics.max_tilt_deg < 30.0
    assert np.abs(result.state[:, [ROLL, PITCH]]).max() < np.radians(30.0)
    assert abs(result.state[-1, VX]) < 0.01
