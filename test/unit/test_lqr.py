"""The LQR law: its linear model is the Jacobian of eq. 1/5 at hover, its gains solve the CARE,
and it is -K (state - reference) while the attitude setpoint is inside the tilt limit."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose
import pytest
from scipy.linalg import solve_continuous_are

from quad_ftc_ros.core.controllers.base import LawInputs
from quad_ftc_ros.core.controllers.lqr import hover_model, Lqr, lqr_gains
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.mixer import mixing_matrix
from quad_ftc_ros.core.model import dynamics, PITCH, ROLL, STATE_NAMES, STATE_SIZE, X, Y, YAW
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.vehicle import load_model_config

VEHICLE = load_model_config().vehicle
PARAMS = parse_controller('lqr', 'test').params
HOVER_INPUTS = LawInputs(np.full(4, VEHICLE.hover_thrust))


def test_the_hover_model_is_the_jacobian_of_the_nonlinear_model():
    a, b = hover_model(VEHICLE)
    mixer = mixing_matrix(VEHICLE)
    u_hover = np.array([VEHICLE.mass * VEHICLE.gravity, 0.0, 0.0, 0.0])

    def f(state, efforts):
        return dynamics(0.0, state, mixer @ efforts, VEHICLE)

    hover, step = np.zeros(STATE_SIZE), 1e-6
    jac_x = np.column_stack([(f(hover + step * e, u_hover) - f(hover - step * e, u_hover))
                             / (2 * step) for e in np.eye(STATE_SIZE)])
    jac_u = np.column_stack([(f(hover, u_hover + step * e) - f(hover, u_hover - step * e))
                             / (2 * step) for e in np.eye(4)])
    assert_allclose(a, jac_x, atol=1e-6)
    assert_allclose(b, jac_u, atol=1e-6)


def test_gains_solve_the_riccati_equation_and_stabilise_the_hover_model():
    a, b = hover_model(VEHICLE)
    k = lqr_gains(VEHICLE, PARAMS)
    q = np.diag([getattr(PARAMS.q, n) for n in STATE_NAMES])
    r = np.diag([PARAMS.r.u1, PARAMS.r.u2, PARAMS.r.u3, PARAMS.r.u4])
    p = solve_continuous_are(a, b, q, r)
    assert_allclose(a.T @ p + p @ a - p @ b @ k + q, 0.0, atol=1e-8)
    assert np.linalg.eigvals(a - b @ k).real.max() < -0.1
    # four decoupled chains: every gain outside them is zero
    blocks = {0: ('z', 'vz'), 1: ('y', 'vy', 'roll', 'roll_rate'),
              2: ('x', 'vx', 'pitch', 'pitch_rate'), 3: ('yaw', 'yaw_rate')}
    for row, names in blocks.items():
        outside = [i for i, n in enumerate(STATE_NAMES) if n not in names]
        assert np.abs(k[row, outside]).max() < 1e-9 * np.abs(k[row]).max()


def test_inside_the_tilt_limit_the_law_is_minus_k_times_the_error():
    law = Lqr(VEHICLE, PARAMS, control_rate=200.0)
    rng = np.random.default_rng(3)
    reference = Reference(x=0.3, y=-0.2, z=0.1, yaw=0.0)
    for _ in range(20):
        state = rng.normal(scale=0.02, size=STATE_SIZE)
        state[YAW] = 0.0                  # the yaw frame is the world frame
        state[[ROLL, PITCH]] = 0.0        # so that cos(roll) cos(pitch) = 1
        error = state - np.array([reference.x, 0, reference.y, 0, reference.z, 0,
                                  0, 0, 0, 0, reference.yaw, 0])
        out = law.update(0, state, reference, HOVER_INPUTS)
        expected = -law.gains @ error + [VEHICLE.mass * VEHICLE.gravity, 0, 0, 0]
        assert_allclose(out.efforts, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('yaw', [0.7, -2.5])
def test_horizontal_errors_are_taken_in_the_yaw_frame(yaw):
    law = Lqr(VEHICLE, PARAMS, control_rate=200.0)
    body = np.zeros(STATE_SIZE)
    body[X], body[Y] = -0.2, 0.1           # error in the frame turned by the yaw
    turned = body.copy()
    turned[X] = np.cos(yaw) * body[X] - np.sin(yaw) * body[Y]
    turned[Y] = np.sin(yaw) * body[X] + np.cos(yaw) * body[Y]
    turned[YAW] = yaw
    level = law.update(0, body, Reference(), HOVER_INPUTS)
    rotated = law.update(0, turned, Reference(yaw=yaw), HOVER_INPUTS)
    assert_allclose(rotated.efforts, level.efforts, atol=1e-12)


def test_the_attitude_setpoint_respects_the_tilt_limit():
    law = Lqr(VEHICLE, PARAMS, control_rate=200.0)
    out = law.update(0, np.zeros(STATE_SIZE), Reference(x=50.0, y=-40.0), HOVER_INPUTS)
    roll_d, pitch_d = out.telemetry['attitude_setpoint']
    assert_allclose(np.hypot(roll_d, pitch_d), PARAMS.max_tilt, rtol=1e-12)
    assert pitch_d > 0.0 and roll_d > 0.0   # towards +x (pitch up) and -y (roll right)


def test_a_yaw_error_turns_the_vehicle_towards_the_reference_and_the_yaw_rate_is_damped():
    law = Lqr(VEHICLE, PARAMS, control_rate=200.0)
    hover = np.zeros(STATE_SIZE)
    towards = law.update(0, hover, Reference(yaw=0.2), HOVER_INPUTS)
    back = law.update(0, hover, Reference(yaw=-0.2), HOVER_INPUTS)
    spinning = hover.copy()
    spinning[YAW + 1] = 0.5                          # yaw rate > 0, yaw on the reference
    damped = law.update(0, spinning, Reference(), HOVER_INPUTS)
    u4 = [np.asarray(getattr(out, 'efforts', out))[3] for out in (towards, back, damped)]
    # U4 > 0 accelerates the yaw (eq. 1: psi'' = U4 / I_z): towards a reference ahead of it,
    # against a positive rate.
    assert u4[0] > 0.0 > u4[1]
    assert u4[0] == pytest.approx(-u4[1], rel=1e-12)
    assert u4[2] < 0.0
