"""The paper's 12-state quadrotor (eq. 1, 2, 5 as PAPER_NOTES resolves them) and its integrator."""

from __future__ import annotations

import math

import numpy as np

from quad_ftc_ros.core.params import VehicleParams

STATE_NAMES = ('x', 'vx', 'y', 'vy', 'z', 'vz',
               'roll', 'roll_rate', 'pitch', 'pitch_rate', 'yaw', 'yaw_rate')
STATE_SIZE = len(STATE_NAMES)
X, VX, Y, VY, Z, VZ, ROLL, ROLL_RATE, PITCH, PITCH_RATE, YAW, YAW_RATE = range(STATE_SIZE)
POSITION = [X, Y, Z]
VELOCITY = [VX, VY, VZ]
ANGLES = [ROLL, PITCH, YAW]
ANGLE_RATES = [ROLL_RATE, PITCH_RATE, YAW_RATE]
ROTORS = 4


def allocation(thrusts: np.ndarray, vehicle: VehicleParams) -> np.ndarray:
    """Eq. 2: control efforts U1..U4 produced by the rotor thrusts F1..F4.

    U1 = sum F [N]; U2 = F4 - F2 [N]; U3 = F3 - F1 [N]; U4 = (d/b)(F2 + F4 - F1 - F3) [N m].
    """
    f1, f2, f3, f4 = thrusts
    return np.array([
        f1 + f2 + f3 + f4,
        f4 - f2,
        f3 - f1,
        vehicle.drag_coeff / vehicle.thrust_coeff * (f2 + f4 - f1 - f3),
    ])


def residual_rotor_speed(thrusts: np.ndarray, vehicle: VehicleParams) -> float:
    """Signed residual speed Omega_bar = Omega2 + Omega4 - Omega1 - Omega3 [rad/s]."""
    speeds = np.sqrt(np.maximum(thrusts, 0.0) / vehicle.thrust_coeff)
    return float(speeds[1] + speeds[3] - speeds[0] - speeds[2])


def dynamics(t: float, state: np.ndarray, thrusts: np.ndarray, vehicle: VehicleParams,
             rotor_speed_residual: float | None = None) -> np.ndarray:
    """f(t, x, F) -> dx/dt of the rigid body under rotor thrusts F (time-invariant; t unused).

    ``rotor_speed_residual`` overrides Omega_bar (used by the rotor model, whose speeds are
    states); by default it follows from the thrusts, Omega_i = sqrt(F_i / b).
    """
    del t
    efforts = allocation(thrusts, vehicle)
    omega = (residual_rotor_speed(thrusts, vehicle)
             if rotor_speed_residual is None else rotor_speed_residual)
    return np.array(held_input_derivative(vehicle, *efforts, omega)(state.tolist()))


def held_input_derivative(vehicle: VehicleParams, u1: float, u2: float, u3: float, u4: float,
                          omega: float):
    """dx/dt as a function of the state alone, for efforts U1..U4 and Omega_bar held fixed.

    Plain floats instead of small numpy arrays: this is the integrator's inner loop.
    """
    m, g = vehicle.mass, vehicle.gravity
    ix, iy, iz = vehicle.inertia_x, vehicle.inertia_y, vehicle.inertia_z
    roll_gyro = vehicle.rotor_inertia * omega / ix
    pitch_gyro = vehicle.rotor_inertia * omega / iy
    roll_torque = vehicle.arm_length * u2 / ix
    pitch_torque = vehicle.arm_length * u3 / iy
    yaw_torque = u4 / iz
    thrust_accel = u1 / m
    kyz, kzx, kxy = (iy - iz) / ix, (iz - ix) / iy, (ix - iy) / iz

    def derivative(s):
        _, vx, _, vy, _, vz, roll, droll, pitch, dpitch, yaw, dyaw = s
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        return (
            vx, thrust_accel * (cr * sp * cy + sr * sy),
            vy, thrust_accel * (cr * sp * sy - sr * cy),
            vz, thrust_accel * cr * cp - g,
            droll, kyz * dpitch * dyaw - roll_gyro * dpitch + roll_torque,
            dpitch, kzx * droll * dyaw + pitch_gyro * droll + pitch_torque,
            dyaw, kxy * droll * dpitch + yaw_torque,
        )
    return derivative


def rk4_held(derivative, state: list[float], dt: float, steps: int) -> list[float]:
    """``steps`` classical Runge-Kutta steps of a time-invariant dx/dt = derivative(x)."""
    half, sixth = dt / 2.0, dt / 6.0
    for _ in range(steps):
        k1 = derivative(state)
        k2 = derivative([x + half * d for x, d in zip(state, k1)])
        k3 = derivative([x + half * d for x, d in zip(state, k2)])
        k4 = derivative([x + dt * d for x, d in zip(state, k3)])
        state = [x + sixth * (a + 2.0 * b + 2.0 * c + d)
                 for x, a, b, c, d in zip(state, k1, k2, k3, k4)]
    return state


def rk4_step(func, t: float, state: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of dx/dt = func(t, x)."""
    k1 = func(t, state)
    k2 = func(t + dt / 2, state + dt / 2 * k1)
    k3 = func(t + dt / 2, state + dt / 2 * k2)
    k4 = func(t + dt, state + dt * k3)
    return state + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
