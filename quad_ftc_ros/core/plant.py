"""The simulated vehicle: rigid body, rotor limits and optional motors, integrated by RK4."""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.core.model import (
    allocation,
    dynamics,
    held_input_accelerations,
    residual_rotor_speed,
    rk4_rigid_body,
    rk4_step,
    STATE_SIZE,
)
from quad_ftc_ros.core.rotor import limit_thrusts, MotorModel
from quad_ftc_ros.core.vehicle import lag_shares, RotorParams, VehicleParams
from quad_ftc_ros.core.xp import SCALAR


class Plant:
    """Integrates the quadrotor over one control period under zero-order-hold thrusts.

    With ``xp=BATCH`` it integrates B vehicles at once: the state is (12, B) and the thrusts
    (4, B); the motor model is then not available.
    """

    def __init__(self, vehicle: VehicleParams, rotor: RotorParams, *, substeps: int,
                 initial_state: np.ndarray, xp=SCALAR) -> None:
        self.vehicle = vehicle
        self.substeps = substeps
        self.xp = xp
        self.state = np.array(initial_state, dtype=float)
        if self.state.shape[0] != STATE_SIZE or self.state.ndim != (1 if xp is SCALAR else 2):
            raise ValueError(f'initial state must have {STATE_SIZE} entries per vehicle')
        if rotor.enabled and xp is not SCALAR:
            raise ValueError('the motor model runs one vehicle at a time (rotor.enabled)')
        self.motors = MotorModel(rotor, vehicle) if rotor.enabled else None
        self.sampled: list = []      # (state, world acceleration) per IMU sample of a step
        # The thrust each rotor produces when it lags its command (motor_time_constant > 0).
        self.lagged = (np.full((4,) + self.state.shape[1:], vehicle.hover_thrust, dtype=float)
                       if np.any(np.asarray(vehicle.motor_time_constant) > 0.0) else None)

    def step(self, thrusts: np.ndarray, period: float, force=None, *,
             samples: int = 0) -> np.ndarray:
        """Advance by ``period`` seconds with the applied thrusts and the external force
        (``world`` [N], (3,) or (3, B); None: no force) held; return the new state.

        ``samples`` n > 0 (dividing the sub-steps) keeps in ``sampled`` the state and the
        world acceleration (ddx, ddy, ddz) at the end of each n-th of the period, for the IMU;
        the integration is the same sub-step for sub-step, so the state is too."""
        held = limit_thrusts(np.asarray(thrusts, dtype=float), self.vehicle)
        dt = period / self.substeps
        chunks = samples or 1
        per_chunk = self.substeps // chunks
        self.sampled = []
        if self.lagged is not None:
            return self._step_lagged(held, dt, chunks, per_chunk, force, samples)
        if self.motors is None:
            xp = self.xp
            accelerations = held_input_accelerations(
                self.vehicle, *xp.unstack(allocation(held, self.vehicle)),
                residual_rotor_speed(held, self.vehicle, xp), xp,
                force=None if force is None else xp.unstack(force))
            state = xp.unstack(self.state)
            for _ in range(chunks):
                state = rk4_rigid_body(accelerations, state, dt, per_chunk)
                if samples:
                    self.sampled.append((self._sample(state),
                                         accelerations(*state[6::2], *state[7::2])[:3]))
            self.state = xp.stack(state)
            return self.state
        voltage = self.motors.voltage(held)
        joint = np.concatenate([self.state, self.motors.speeds])

        def derivative(t, s):
            return self._with_motors(t, s, voltage, force)
        for _ in range(chunks):
            for _ in range(per_chunk):
                joint = rk4_step(derivative, 0.0, joint, dt)
            if samples:
                self.sampled.append((joint[:STATE_SIZE].copy(),
                                     derivative(0.0, joint)[1:6:2]))
        self.state, self.motors.speeds = joint[:STATE_SIZE], joint[STATE_SIZE:]
        return self.state

    def _step_lagged(self, held, dt: float, chunks: int, per_chunk: int, force,
                     samples: int) -> np.ndarray:
        """The rigid body under rotors whose thrust follows its command through a first-order
        lag: each sub-step is flown on the lag's exact mean thrust over it."""
        xp, vehicle = self.xp, self.vehicle
        decay, mean_share = lag_shares(vehicle.motor_time_constant, dt)
        state = xp.unstack(self.state)
        accelerations = None
        for _ in range(chunks):
            for _ in range(per_chunk):
                mean = held + (self.lagged - held) * mean_share
                accelerations = held_input_accelerations(
                    vehicle, *xp.unstack(allocation(mean, vehicle)),
                    residual_rotor_speed(mean, vehicle, xp), xp,
                    force=None if force is None else xp.unstack(force))
                state = rk4_rigid_body(accelerations, state, dt, 1)
                self.lagged = held + (self.lagged - held) * decay
            if samples:
                self.sampled.append((self._sample(state),
                                     accelerations(*state[6::2], *state[7::2])[:3]))
        self.state = xp.stack(state)
        return self.state

    def _sample(self, state: list):
        """A sampled state: the 12 floats as they are for one vehicle (the suite reads them
        so), (12, B) for a batch."""
        return state if self.xp is SCALAR else self.xp.stack(state)

    def _with_motors(self, t: float, joint: np.ndarray, voltage: np.ndarray,
                     force) -> np.ndarray:
        speeds = joint[STATE_SIZE:]
        residual = float(self.vehicle.layout.signed_sum(list(speeds)))
        body = dynamics(t, joint[:STATE_SIZE], self.motors.thrusts(speeds), self.vehicle,
                        rotor_speed_residual=residual, force=force)
        return np.concatenate([body, self.motors.speed_derivative(speeds, voltage)])

    def produced_thrusts(self, applied: np.ndarray) -> np.ndarray:
        """Thrust the rotors actually produce now for the applied command [N]."""
        if self.lagged is not None:
            return self.lagged.copy()
        if self.motors is None:
            return limit_thrusts(np.asarray(applied, dtype=float), self.vehicle)
        return self.motors.thrusts(self.motors.speeds)
