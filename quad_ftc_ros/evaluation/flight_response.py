"""How hard a vehicle turns when a rotor fails, measured alike on a flight log's gyro and on a
simulated flight's body rates, so that the simulator's vehicle can be set against the log's
(docs/REPRODUCTION.md, "The X450 simulated against the logs' fault").

- the response begins at the first sample after ``search_from`` whose roll-pitch rate departs
  from the hover's (its median over the HOVER_SPAN before ``search_from``: a gust or a
  twitch there moves it not) by more than ONSET_RATE;
- the angular acceleration at a sample: the least-squares slopes of the roll and pitch rates
  over the SLOPE_SPAN centred on it, their magnitude; the response's peak: its largest over the
  PEAK_SPAN from the onset (before the controller's counter-moment has built up through the
  motor lag and the saturated rotors: a loss's turn is the plant's then, whatever the law).

``floor_thrust`` reads what a motor commanded at the PWM floor gives after the fault: over
FLOOR_WINDOW from the label's first faulty sample, at each command where a motor the label
does not name is at pwm_min, the thrust the vehicle makes (the accelerometer's z times the
mass: the mean vertical specific force is the thrusts over the mass) less the curve's thrusts
of the other motors the label does not name, the labelled motors taken as giving none (their
turn is a total loss's, above).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_ftc_ros.bags.flight_log import imu_arrays, label, pwm_arrays, thrust_arrays
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.frames import euler_rates_to_body_rates
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.core.vehicle import ModelConfig, thrust_from_command, VehicleParams

HOVER_SPAN = 0.5        # [s] before the search: the hover's rate
ONSET_RATE = 0.05       # [rad/s] a departure from it (the HIL logs' gyro noise: ~0.005)
SLOPE_SPAN = 0.012      # [s] the slopes' window (~3 samples of a log's 222 Hz gyro)
PEAK_SPAN = 0.05        # [s] after the onset, the peak is taken over
FLOOR_WINDOW = (0.04, 0.14)     # [s] after the label's first faulty sample (the floor motor
                                # has come down through its lag; the vehicle not yet tumbled)
# the simulated failure: the bundled X450 hover, motor 1 failing at FAILS_AT
HOVER_SCENARIO = 'x450_hover'
FAILS_AT = 1.0          # [s]
SIMULATED_FOR = 0.3     # [s] after it
SIMULATED_RATE = 1000.0     # [Hz] the slopes' window then holds 12 steps


@dataclasses.dataclass(frozen=True)
class Response:
    """A rotor failure's turn: when it begins, how hard at its peak."""

    onset: float            # [s] on the series' clock
    peak: float             # [rad/s^2] roll-pitch angular acceleration
    peak_after: float       # [s] from the onset

    def after(self, origin_ns: int) -> float:
        """The onset [s] after ``origin_ns`` (before it: negative)."""
        return self.onset - origin_ns / NS_PER_S


def response(stamps_ns: np.ndarray, rates: np.ndarray, search_from_ns: int) -> Response:
    """The response (module docstring) of body rates ``rates`` (N, 3) [rad/s] at ``stamps_ns``
    (N,); ValueError, naming what is missing, when there is none to measure."""
    stamps_ns, rates = np.asarray(stamps_ns, dtype=np.int64), np.asarray(rates, dtype=float)
    t = (stamps_ns - search_from_ns) / NS_PER_S
    hover = (t >= -HOVER_SPAN) & (t < 0.0)
    if not hover.any():
        raise ValueError(f'no rates in the {HOVER_SPAN:g} s of hover before the search (from '
                         f'{search_from_ns / NS_PER_S:.3f} s)')
    roll_pitch = rates[:, :2]
    departure = np.hypot(*(roll_pitch - np.median(roll_pitch[hover], axis=0)).T)
    out = np.flatnonzero((t >= 0.0) & (departure > ONSET_RATE))
    if not len(out):
        raise ValueError(f'the roll-pitch rate never departs from the hover by {ONSET_RATE:g} '
                         f'rad/s after {search_from_ns / NS_PER_S:.3f} s')
    onset = t[out[0]]
    peak, peak_at = -math.inf, math.nan
    for i in np.flatnonzero((t >= onset) & (t <= onset + PEAK_SPAN)):
        near = np.abs(t - t[i]) <= SLOPE_SPAN / 2
        if near.sum() < 2:
            continue
        span = t[near] - t[near].mean()
        slopes = span @ (roll_pitch[near] - roll_pitch[near].mean(axis=0)) / (span @ span)
        magnitude = float(np.hypot(*slopes))
        if magnitude > peak:
            peak, peak_at = magnitude, float(t[i] - onset)
    if peak_at != peak_at:
        raise ValueError(f'fewer than 2 rates within {SLOPE_SPAN * 1e3:g} ms of each other '
                         f'after the onset at {search_from_ns / NS_PER_S + onset:.3f} s')
    return Response(float(search_from_ns / NS_PER_S + onset), peak, peak_at)


def fault_of(log, name: str) -> dict:
    """The fault label (``flight_log.label``) of a ULog (``flight_log.read_log_of``);
    ValueError, naming the log ``name``, for one without a fault in it."""
    fault = label(log)
    if fault is None or fault['first_faulty_ns'] is None:
        raise ValueError(f'{name}: no fault in its label: no response to measure')
    return fault


def log_response(log, name: str) -> Response:
    """The response in the log (read by ``flight_log.read_log_of``; ``name`` for its errors)
    after its label's last healthy sample."""
    stamps, gyro, _ = imu_arrays(log)
    return response(stamps, gyro, fault_of(log, name)['last_healthy_ns'])


def simulated_rates(result) -> tuple[np.ndarray, np.ndarray]:
    """A simulated flight's stamps [ns] and body rates (N, 3) [rad/s] from its true state."""
    state = result.state
    p, q, r = euler_rates_to_body_rates(state[:, 6], state[:, 8],
                                        (state[:, 7], state[:, 9], state[:, 11]), np)
    return np.asarray(np.round(result.t * NS_PER_S), dtype=np.int64), np.column_stack([p, q, r])


def simulated_response(config: ModelConfig, k: float) -> Response:
    """The response of ``config``'s vehicle (in HOVER_SCENARIO, at SIMULATED_RATE) when motor
    1 keeps ``k`` of its thrust from FAILS_AT on; its onset on the simulation's clock."""
    base = {key: value for key, value in load_scenario(HOVER_SCENARIO).record().items()
            if key != 'source'}
    scenario = parse_scenario({**base, 'duration': FAILS_AT + SIMULATED_FOR,
                               'control_rate': SIMULATED_RATE,
                               'faults': [{'rotor': 1, 'k': float(k), 'start': FAILS_AT,
                                           'end': None}]}, f'{HOVER_SCENARIO}_motor1_k{k:g}')
    return response(*simulated_rates(simulate(scenario, config)), int(FAILS_AT * NS_PER_S))


@dataclasses.dataclass(frozen=True)
class FloorThrust:
    """What the motors at the PWM floor give after a fault, against the curve."""

    motors: tuple[int, ...]     # 1-based, those at the floor in the window
    samples: int                # commands in the window with one at the floor
    made: float                 # [N] the thrust the vehicle made (mean)
    others: float               # [N] the curve's of the unlabelled motors not at the floor
    floor: float                # [N] what the floor motors gave: made - others
    curve: float                # [N] what the curve says they give


def floor_thrust(log, name: str, vehicle: VehicleParams) -> FloorThrust:
    """``FloorThrust`` of the log (as ``log_response``; module docstring); ValueError when
    no motor the label does not name is at the floor in FLOOR_WINDOW."""
    fault = fault_of(log, name)
    first = fault['first_faulty_ns']
    labelled = fault['first_faulty_k'][:len(vehicle.rotor_x)] < 1.0
    command_ns, thrust = thrust_arrays(log, vehicle)
    _, pwm = pwm_arrays(log, len(vehicle.rotor_x))
    imu_ns, _, accel = imu_arrays(log)
    t = (command_ns - first) / NS_PER_S
    at_floor = (np.abs(pwm - vehicle.pwm_min) < 0.5) & ~labelled       # (PX4 clamps to it)
    use = (t >= FLOOR_WINDOW[0]) & (t <= FLOOR_WINDOW[1]) & at_floor.any(axis=1)
    if not use.any():
        raise ValueError(f'{name}: no motor the label does not name is at the PWM '
                         f'floor ({vehicle.pwm_min:g} us) {FLOOR_WINDOW[0] * 1e3:g}-'
                         f'{FLOOR_WINDOW[1] * 1e3:g} ms after its first faulty sample')
    nearest = np.clip(np.searchsorted(imu_ns, command_ns[use]), 0, len(imu_ns) - 1)
    made = accel[nearest, 2] * vehicle.mass
    others = np.where(~labelled & ~at_floor[use], thrust[use], 0.0).sum(axis=1)
    floors = at_floor[use]
    return FloorThrust(tuple(int(m) + 1 for m in np.flatnonzero(floors.any(axis=0))),
                       int(use.sum()), float(made.mean()), float(others.mean()),
                       float((made - others).mean()),
                       float((floors * thrust_from_command(vehicle, vehicle.pwm_min)).sum(axis=1)
                             .mean()))


def floor_given_as_none(commands: np.ndarray, vehicle: VehicleParams) -> np.ndarray:
    """Commanded thrusts [N] (flight_fdi's grid) with those at the curve's floor (a PWM at
    pwm_min, read through the curve) given as 0 N: what the floor motors of the HIL logs gave,
    to ask whether a fault estimator's declarations come from the floor."""
    floor = thrust_from_command(vehicle, vehicle.pwm_min)
    return np.where(np.abs(commands - floor) < 1e-9, 0.0, commands)
