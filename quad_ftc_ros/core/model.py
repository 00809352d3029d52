"""The paper's 12-state quadrotor (eq. 1, 2, 5 as docs/PAPER.md resolves them) and its
integrator."""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.core.xp import SCALAR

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
    """Eq. 2 on the vehicle's rotors: control efforts U1..U4 produced by the thrusts F1..F4.

    U1 = sum F [N]; U2, U3 = roll and pitch moments / l [N]; U4 = (d/b) sum s_i F_i [N m]
    (core.vehicle; for the paper's plus frame U2 = F4 - F2, U3 = F3 - F1,
    U4 = (d/b)(F2 + F4 - F1 - F3)).
    """
    layout = vehicle.layout
    forces = list(thrusts)
    return np.array([
        forces[0] + forces[1] + forces[2] + forces[3],
        layout.roll_effort(forces),
        layout.pitch_effort(forces),
        vehicle.drag_coeff / vehicle.thrust_coeff * layout.signed_sum(forces),
    ])


def residual_rotor_speed(thrusts, vehicle: VehicleParams, xp=SCALAR):
    """Signed residual speed Omega_bar = sum s_i Omega_i [rad/s] (Omega2 + Omega4 - Omega1 -
    Omega3 on the plus frame), Omega_i = sqrt(F_i / b)."""
    sqrt, maximum, b = xp.sqrt, xp.maximum, vehicle.thrust_coeff
    forces = xp.unstack(thrusts)
    (m0, m1), (p0, p1) = vehicle.layout.same_spin     # as Layout.signed_sum, written out
    return (sqrt(maximum(forces[p0], 0.0) / b) + sqrt(maximum(forces[p1], 0.0) / b)
            - sqrt(maximum(forces[m0], 0.0) / b) - sqrt(maximum(forces[m1], 0.0) / b))


def dynamics(t: float, state: np.ndarray, thrusts: np.ndarray, vehicle: VehicleParams,
             rotor_speed_residual: float | None = None, force=None) -> np.ndarray:
    """f(t, x, F) -> dx/dt of the rigid body under rotor thrusts F (time-invariant; t unused).

    ``rotor_speed_residual`` overrides Omega_bar (used by the rotor model, whose speeds are
    states); by default it follows from the thrusts, Omega_i = sqrt(F_i / b). ``force``: an
    external force in ``world`` [N] (the disturbance), adding F/m to the accelerations.
    """
    del t
    efforts = allocation(thrusts, vehicle)
    omega = (residual_rotor_speed(thrusts, vehicle)
             if rotor_speed_residual is None else rotor_speed_residual)
    accelerations = held_input_accelerations(vehicle, *efforts, omega, force=force)
    _, vx, _, vy, _, vz, roll, droll, pitch, dpitch, yaw, dyaw = state.tolist()
    ax, ay, az, ddroll, ddpitch, ddyaw = accelerations(roll, pitch, yaw, droll, dpitch, dyaw)
    return np.array([vx, ax, vy, ay, vz, az, droll, ddroll, dpitch, ddpitch, dyaw, ddyaw])


def held_input_accelerations(vehicle: VehicleParams, u1, u2, u3, u4, omega, xp=SCALAR, *,
                             force=None):
    """The dynamic rows of dx/dt for efforts U1..U4, Omega_bar and the external force held.

    Returns f(roll, pitch, yaw, roll_rate, pitch_rate, yaw_rate) -> (ddx, ddy, ddz, dd roll,
    dd pitch, dd yaw); the other rows are kinematic (d position = velocity, d angle = rate).
    Arguments are floats (SCALAR) or (B,) arrays (BATCH); ``force`` (3 of them, world frame
    [N]) adds F/m to ddx, ddy, ddz, and None leaves the undisturbed arithmetic as it was.
    """
    cos, sin = xp.cos, xp.sin
    m, g = vehicle.mass, vehicle.gravity
    ix, iy, iz = vehicle.inertia_x, vehicle.inertia_y, vehicle.inertia_z
    roll_gyro = vehicle.rotor_inertia * omega / ix
    pitch_gyro = vehicle.rotor_inertia * omega / iy
    roll_torque = vehicle.arm_length * u2 / ix
    pitch_torque = vehicle.arm_length * u3 / iy
    yaw_torque = u4 / iz
    thrust_accel = u1 / m
    kyz, kzx, kxy = (iy - iz) / ix, (iz - ix) / iy, (ix - iy) / iz

    def accelerations(roll, pitch, yaw, droll, dpitch, dyaw):
        cr, sr = cos(roll), sin(roll)
        cp, sp = cos(pitch), sin(pitch)
        cy, sy = cos(yaw), sin(yaw)
        cr_sp = cr * sp
        return (
            thrust_accel * (cr_sp * cy + sr * sy),
            thrust_accel * (cr_sp * sy - sr * cy),
            thrust_accel * cr * cp - g,
            kyz * dpitch * dyaw - roll_gyro * dpitch + roll_torque,
            kzx * droll * dyaw + pitch_gyro * droll + pitch_torque,
            kxy * droll * dpitch + yaw_torque,
        )
    if force is None:
        return accelerations
    fx, fy, fz = (f / m for f in force)

    def disturbed(roll, pitch, yaw, droll, dpitch, dyaw):
        ax, ay, az, *angular = accelerations(roll, pitch, yaw, droll, dpitch, dyaw)
        return (ax + fx, ay + fy, az + fz, *angular)
    return disturbed


def rk4_rigid_body(accelerations, state: list, dt: float, steps: int) -> list:
    """``steps`` classical Runge-Kutta steps of the 12-state body under held inputs.

    The arithmetic of textbook RK4 on the 12-vector, with the kinematic rows written out
    (k of a position is the stage's velocity, k of an angle the stage's rate) instead of
    computed: this is the simulation's inner loop. Components are floats or arrays alike.
    """
    x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw = state
    half, sixth = dt / 2.0, dt / 6.0
    for _ in range(steps):
        ax1, ay1, az1, dp1, dq1, dr1 = accelerations(roll, pitch, yaw, droll, dpitch, dyaw)
        vx2, vy2, vz2 = vx + half * ax1, vy + half * ay1, vz + half * az1
        p2, q2, r2 = droll + half * dp1, dpitch + half * dq1, dyaw + half * dr1
        ax2, ay2, az2, dp2, dq2, dr2 = accelerations(
            roll + half * droll, pitch + half * dpitch, yaw + half * dyaw, p2, q2, r2)
        vx3, vy3, vz3 = vx + half * ax2, vy + half * ay2, vz + half * az2
        p3, q3, r3 = droll + half * dp2, dpitch + half * dq2, dyaw + half * dr2
        ax3, ay3, az3, dp3, dq3, dr3 = accelerations(
            roll + half * p2, pitch + half * q2, yaw + half * r2, p3, q3, r3)
        vx4, vy4, vz4 = vx + dt * ax3, vy + dt * ay3, vz + dt * az3
        p4, q4, r4 = droll + dt * dp3, dpitch + dt * dq3, dyaw + dt * dr3
        ax4, ay4, az4, dp4, dq4, dr4 = accelerations(
            roll + dt * p3, pitch + dt * q3, yaw + dt * r3, p4, q4, r4)
        x = x + sixth * (vx + 2.0 * (vx2 + vx3) + vx4)
        y = y + sixth * (vy + 2.0 * (vy2 + vy3) + vy4)
        z = z + sixth * (vz + 2.0 * (vz2 + vz3) + vz4)
        roll = roll + sixth * (droll + 2.0 * (p2 + p3) + p4)
        pitch = pitch + sixth * (dpitch + 2.0 * (q2 + q3) + q4)
        yaw = yaw + sixth * (dyaw + 2.0 * (r2 + r3) + r4)
        vx = vx + sixth * (ax1 + 2.0 * (ax2 + ax3) + ax4)
        vy = vy + sixth * (ay1 + 2.0 * (ay2 + ay3) + ay4)
        vz = vz + sixth * (az1 + 2.0 * (az2 + az3) + az4)
        droll = droll + sixth * (dp1 + 2.0 * (dp2 + dp3) + dp4)
        dpitch = dpitch + sixth * (dq1 + 2.0 * (dq2 + dq3) + dq4)
        dyaw = dyaw + sixth * (dr1 + 2.0 * (dr2 + dr3) + dr4)
    return [x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw]


def rk4_step(func, t: float, state: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of dx/dt = func(t, x)."""
    k1 = func(t, state)
    k2 = func(t + dt / 2, state + dt / 2 * k1)
    k3 = func(t + dt / 2, state + dt / 2 * k2)
    k4 = func(t + dt, state + dt * k3)
    return state + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
