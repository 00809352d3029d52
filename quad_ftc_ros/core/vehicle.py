"""The vehicle: one quadrotor airframe read from ``msg_configs/vehicles/NAME.yaml``.

This is the one module that knows where the rotors are. It turns a vehicle file (mass,
inertia, rotor positions and spins, thrust curve) into ``VehicleParams`` and the ``Layout``
the plant, the mixer, the laws and the estimators take their geometry from:

- efforts U1..U4 from rotor thrusts F (eq. 2 generalised): U1 = sum F_i [N];
  U2 = sum (y_i / l) F_i and U3 = sum (-x_i / l) F_i [N], so that the roll and pitch moments
  are l U2 and l U3 [N m] as in the paper; U4 = (d / b) sum s_i F_i [N m], s_i = +1 for a
  rotor turning clockwise seen from above (its reaction torque turns the body about +z).
  l is the largest distance of a rotor axis from the centre of mass.
- the mixer's inverse: F = U1 / 4 + P (U2, U3) + s_i (b / 4d) U4, exact for every frame
  whose rotors are centred on the centre of mass with two of each spin placed so that equal
  thrusts of one spin make no roll or pitch moment (plus, X and H frames). A vehicle outside
  that family is refused: the mixer's saturation priority (yaw first, then the collective)
  is defined on those three directions.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.params import (
    as_float,
    from_mapping,
    load_yaml,
    param,
    refuse_unknown,
    resolve_config_file,
)

ROTOR_COUNT = 4
SPINS = {'cw': 1.0, 'ccw': -1.0}     # sign of the reaction torque about +z (body FLU)
DEFAULT_VEHICLE = 'os4'
VEHICLE_KEYS = ('name', 'mass', 'inertia', 'rotor_inertia', 'rotors', 'torque_ratio', 'thrust',
                'motor_time_constant', 'drag', 'gravity', 'motor_model', 'integration')
NEWTON_KEYS = ('command', 'max', 'thrust_coeff', 'drag_coeff')
PWM_KEYS = ('command', 'pwm_min', 'pwm_max', 'Cr', 'wb', 'Ct', 'Cm')
TOLERANCE = 1e-9        # of the arm length: what "centred" and "balanced" allow [-]


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Rigid-body, rotor and geometry constants of one quadrotor (defaults: the paper's OS4,
    ``msg_configs/vehicles/os4.yaml``)."""

    name: str = param('os4', 'vehicle name (free text)')
    mass: float = param(0.65, 'mass m [kg]', low=0.0)
    # Derived from the rotors (validate() holds it to them), so it has no range of its own.
    arm_length: float = param(0.23, 'moment arm l of the efforts U2, U3 [m]: the largest '
                              'distance of a rotor axis from the centre of mass')
    inertia_x: float = param(7.5e-3, 'roll inertia Ix [kg m^2]', low=0.0)
    inertia_y: float = param(7.5e-3, 'pitch inertia Iy [kg m^2]', low=0.0)
    inertia_z: float = param(1.3e-2, 'yaw inertia Iz [kg m^2]', low=0.0)
    rotor_inertia: float = param(6.0e-5, 'rotor inertia Jr, gyroscopic term [kg m^2]', low=0.0)
    thrust_coeff: float = param(3.13e-5, 'thrust coefficient b, F = b Omega^2 [N s^2]', low=0.0)
    drag_coeff: float = param(7.5e-7, 'drag coefficient d, torque = d Omega^2 [N m s^2]',
                              low=0.0)
    gravity: float = param(9.81, 'gravity g [m/s^2]', low=0.0)
    max_thrust: float = param(2.54, 'largest thrust of one rotor F_max [N]', low=0.0)
    rotor_x: tuple = param((0.23, 0.0, -0.23, 0.0), 'rotor_1..rotor_4 x in base_link [m]')
    rotor_y: tuple = param((0.0, -0.23, 0.0, 0.23), 'rotor_1..rotor_4 y in base_link [m]')
    rotor_z: tuple = param((0.0, 0.0, 0.0, 0.0), 'rotor_1..rotor_4 z in base_link [m]')
    rotor_spin: tuple = param((-1.0, 1.0, -1.0, 1.0), 'rotor_1..rotor_4 spin: +1 clockwise, '
                              '-1 counter-clockwise seen from above')
    command: str = param('newtons', "what a rotor command is: 'newtons' or 'pwm' [us]")
    pwm_min: float = param(1000.0, 'PWM of zero throttle [us] (command pwm)', low=0.0)
    pwm_max: float = param(2000.0, 'PWM of full throttle [us] (command pwm)', low=0.0)
    curve_cr: float = param(0.0, 'thrust curve: rotor speed per unit throttle Cr [rad/s] '
                            '(command pwm)', low=0.0)
    curve_wb: float = param(0.0, 'thrust curve: rotor speed offset wb [rad/s] (command pwm)')
    motor_time_constant: float = param(0.0, 'first-order lag of each rotor thrust behind its '
                                       'command [s]; 0: at once', low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('mass', 'arm_length', 'inertia_x', 'inertia_y', 'inertia_z',
                     'thrust_coeff', 'drag_coeff', 'gravity', 'max_thrust'):
            value = getattr(self, name)
            if not value > 0.0:
                return name, f'must be > 0, got {value!r}'
        if self.command not in ('newtons', 'pwm'):
            return 'command', f"expected 'newtons' or 'pwm', got {self.command!r}"
        if any(s not in (-1.0, 1.0) for s in self.rotor_spin):
            return 'rotor_spin', f'each must be +1 or -1, got {self.rotor_spin!r}'
        problem = geometry_problem(self.rotor_x, self.rotor_y, self.rotor_spin)
        if problem:
            return 'rotor_x', problem
        arm = arm_length_of(self.rotor_x, self.rotor_y)
        if abs(self.arm_length - arm) > TOLERANCE * arm:
            return 'arm_length', (f'{self.arm_length!r} m is not the largest rotor distance '
                                  f'from the centre, {arm!r} m')
        return None

    @property
    def hover_thrust(self) -> float:
        """Per-rotor thrust that holds the vehicle level [N] (equal on every rotor: the
        frames this module accepts are centred)."""
        return self.mass * self.gravity / 4.0

    @functools.cached_property
    def layout(self) -> Layout:
        """The allocation of this vehicle's rotors (computed once per geometry, kept on the
        instance: the plant and the mixer ask for it every step)."""
        return _layout(self.rotor_x, self.rotor_y, self.rotor_spin, self.arm_length)


@dataclasses.dataclass(frozen=True)
class Layout:
    """Where the rotors act, as the efforts and the mixer use it.

    ``roll``/``pitch``: the coefficients of U2 and U3 in each rotor thrust (sum c_i F_i);
    ``attitude``: per rotor, its thrust per unit U2 and U3 in the mixer's inverse;
    ``spin``: s_i; ``same_spin``: the two rotor index pairs that turn alike (counter-clockwise
    first). The sums below run every control step: their terms are kept as (index,
    coefficient) pairs without the zero ones, so that a plus frame's sums are the paper's
    differences, bit for bit (F4 - F2, F2 + F4 - F1 - F3).
    """

    roll: tuple[float, ...]
    pitch: tuple[float, ...]
    attitude: tuple[tuple[float, float], ...]
    spin: tuple[float, ...]
    same_spin: tuple[tuple[int, int], tuple[int, int]]

    def __post_init__(self) -> None:
        def terms(row):
            return tuple((i, c) for i, c in enumerate(row) if c != 0.0)
        object.__setattr__(self, '_roll', terms(self.roll))
        object.__setattr__(self, '_pitch', terms(self.pitch))
        object.__setattr__(self, '_attitude', tuple(terms(row) for row in self.attitude))

    def roll_effort(self, thrusts: list):
        """U2 = sum (y_i / l) F_i [N]."""
        return _sum(self._roll, thrusts)

    def pitch_effort(self, thrusts: list):
        """U3 = sum (-x_i / l) F_i [N]."""
        return _sum(self._pitch, thrusts)

    def signed_sum(self, values: list):
        """sum s_i v_i: the clockwise rotors added, then the others subtracted, each pair in
        rotor order (the paper's F2 + F4 - F1 - F3 on the plus frame)."""
        (m0, m1), (p0, p1) = self.same_spin
        return values[p0] + values[p1] - values[m0] - values[m1]

    def attitude_part(self, u2, u3) -> list:
        """Each rotor's thrust for the roll and pitch efforts alone (the mixer's P (U2, U3))."""
        efforts = (u2, u3)
        return [_sum(terms, efforts) if terms else 0.0 * u2 for terms in self._attitude]


def _sum(terms: tuple[tuple[int, float], ...], values):
    """sum c values[i] over ``terms``, left to right (c = +-1 is exact)."""
    index, coefficient = terms[0]
    total = coefficient * values[index]
    for index, coefficient in terms[1:]:
        total = total + coefficient * values[index]
    return total


def lag_shares(tau, dt: float):
    """A first-order thrust lag of time constant ``tau`` [s] over ``dt`` [s] under a held
    command: (decay, mean_share), so that the thrust ends at command + (start - command) decay
    and averages command + (start - command) mean_share. ``tau`` > 0, a float or an array."""
    decay = np.exp(-dt / tau) if isinstance(tau, np.ndarray) else math.exp(-dt / tau)
    return decay, tau / dt * (1.0 - decay)


def rotor_positions(vehicle: VehicleParams) -> list[tuple[float, float, float]]:
    """rotor_1..rotor_4 centres in base_link [m]."""
    return list(zip(vehicle.rotor_x, vehicle.rotor_y, vehicle.rotor_z))


def arm_length_of(rotor_x, rotor_y) -> float:
    """The largest distance of a rotor axis from the centre of mass [m]."""
    return max(math.hypot(x, y) for x, y in zip(rotor_x, rotor_y))


def geometry_problem(rotor_x, rotor_y, spin) -> str | None:
    """Why these rotors cannot be mixed (one line), or None."""
    if not len(rotor_x) == len(rotor_y) == len(spin) == ROTOR_COUNT:
        return f'a quadrotor has {ROTOR_COUNT} rotors, got {len(rotor_x)}'
    arm = arm_length_of(rotor_x, rotor_y)
    if not arm > 0.0:
        return 'every rotor sits on the centre of mass: no moment can be made'
    tol = TOLERANCE * arm
    if sorted(spin) != [-1.0, -1.0, 1.0, 1.0]:
        return ('two rotors must turn clockwise and two counter-clockwise (else no yaw '
                'moment without a net one), got spins ' + ', '.join(f'{s:+g}' for s in spin))
    cx, cy = sum(rotor_x) / ROTOR_COUNT, sum(rotor_y) / ROTOR_COUNT
    if abs(cx) > tol or abs(cy) > tol:
        return (f'the rotors\' centroid ({cx:.6g}, {cy:.6g}) m is not the centre of mass: '
                'equal thrusts would make a moment')
    sx = sum(s * x for s, x in zip(spin, rotor_x))
    sy = sum(s * y for s, y in zip(spin, rotor_y))
    if abs(sx) > tol or abs(sy) > tol:
        return ('the clockwise rotors\' thrust makes a roll or pitch moment '
                f'(sum s_i x_i = {sx:.6g}, sum s_i y_i = {sy:.6g} m): yaw cannot be separated')
    rows = _attitude_rows(rotor_x, rotor_y, arm)
    gram = _gram(rows)
    det = gram[0][0] * gram[1][1] - gram[0][1] * gram[1][0]
    if not det > TOLERANCE:
        return ('the rotors lie on one line through the centre: roll and pitch moments '
                'cannot both be made (a singular allocation)')
    return None


def _attitude_rows(rotor_x, rotor_y, arm: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    return (tuple(y / arm for y in rotor_y), tuple(-x / arm for x in rotor_x))


def _gram(rows) -> list[list[float]]:
    return [[sum(a * b for a, b in zip(r, s)) for s in rows] for r in rows]


@functools.lru_cache(maxsize=64)
def _layout(rotor_x: tuple, rotor_y: tuple, spin: tuple, arm: float) -> Layout:
    roll, pitch = _attitude_rows(rotor_x, rotor_y, arm)
    (a, b), (c, d) = _gram((roll, pitch))
    det = a * d - b * c
    inverse = ((d / det, -b / det), (-c / det, a / det))
    # P = G^T (G G^T)^-1: the least-norm thrusts for (U2, U3), which make no U1 and no U4 on
    # the frames this module accepts.
    attitude = tuple(
        (roll[i] * inverse[0][0] + pitch[i] * inverse[1][0],
         roll[i] * inverse[0][1] + pitch[i] * inverse[1][1]) for i in range(ROTOR_COUNT))
    minus = tuple(i for i, s in enumerate(spin) if s < 0.0)
    plus = tuple(i for i, s in enumerate(spin) if s > 0.0)
    return Layout(roll, pitch, attitude, tuple(spin), (minus, plus))


@dataclasses.dataclass(frozen=True)
class RotorParams:
    """First-order DC-motor model of each rotor (eq. 4); ``enabled`` false means ideal rotors."""

    enabled: bool = param(False, 'DC-motor model of each rotor (eq. 4); false: ideal rotors')
    motor_inertia: float = param(6.0e-5, 'rotor and motor inertia J [kg m^2]', low=0.0)
    torque_constant: float = param(4.3e-3, 'motor torque constant k_m [N m/A]', low=0.0)
    resistance: float = param(0.67, 'motor resistance R [Ohm]', low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('motor_inertia', 'torque_constant', 'resistance'):
            value = getattr(self, name)
            if not value > 0.0:
                return name, f'must be > 0, got {value!r}'
        return None


@dataclasses.dataclass(frozen=True)
class ModelConfig:
    """Everything physical: what a run needs besides its scenario (which picks the law)."""

    vehicle: VehicleParams
    rotor: RotorParams
    substeps: int = 5   # RK4 steps per control period


def thrust_from_command(vehicle: VehicleParams, command):
    """Thrust [N] of a rotor command: newtons as they are; PWM [us] through the curve
    sigma = (pwm - pwm_min) / (pwm_max - pwm_min) in [0, 1], omega = Cr sigma + wb (>= 0),
    T = Ct omega^2 (Ct is ``thrust_coeff``). Floats or arrays alike."""
    if vehicle.command == 'newtons':
        return command
    sigma = (command - vehicle.pwm_min) / (vehicle.pwm_max - vehicle.pwm_min)
    sigma = min(max(sigma, 0.0), 1.0) if isinstance(sigma, float) else sigma.clip(0.0, 1.0)
    omega = vehicle.curve_cr * sigma + vehicle.curve_wb
    omega = max(omega, 0.0) if isinstance(omega, float) else omega.clip(0.0, None)
    return vehicle.thrust_coeff * omega * omega


def command_from_thrust(vehicle: VehicleParams, thrust: float) -> float:
    """The rotor command that gives ``thrust`` [N] (the inverse of ``thrust_from_command``
    on [thrust at pwm_min, F_max])."""
    if vehicle.command == 'newtons':
        return thrust
    omega = math.sqrt(max(thrust, 0.0) / vehicle.thrust_coeff)
    sigma = min(max((omega - vehicle.curve_wb) / vehicle.curve_cr, 0.0), 1.0)
    return vehicle.pwm_min + sigma * (vehicle.pwm_max - vehicle.pwm_min)


def load_model_config(vehicle: str = DEFAULT_VEHICLE) -> ModelConfig:
    """The vehicle file a scenario names (a bundled name or a path) as a ModelConfig."""
    path = resolve_config_file(vehicle, 'vehicles', 'vehicle')
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        stamp = 0               # load_yaml says what is wrong with it
    return _load(str(path), stamp)


@functools.lru_cache(maxsize=16)
def _load(path: str, stamp: int) -> ModelConfig:
    """One read per file and version (campaigns parse thousands of scenarios)."""
    del stamp
    return parse_vehicle(load_yaml(Path(path)), path)


def parse_vehicle(data: Mapping[str, Any], source: str) -> ModelConfig:
    """A vehicle file's mapping (DESIGN's schema) as a ModelConfig; a ConfigError naming
    ``source`` and the key for the first thing wrong."""
    refuse_unknown(data, VEHICLE_KEYS, source)
    for key in ('mass', 'inertia', 'rotors', 'thrust'):
        if key not in data:
            raise ConfigError(source, key, 'missing (a vehicle needs mass, inertia, rotors '
                              'and thrust)')
    fields: dict[str, Any] = {'mass': data['mass']}
    if 'name' in data:
        fields['name'] = data['name']
    inertia = _numbers(data['inertia'], 3, source, 'inertia')
    fields.update(inertia_x=inertia[0], inertia_y=inertia[1], inertia_z=inertia[2])
    fields['rotor_inertia'] = data.get('rotor_inertia', 0.0)
    fields['gravity'] = data.get('gravity', 9.81)
    fields['motor_time_constant'] = data.get('motor_time_constant', 0.0)
    fields.update(_rotors(data['rotors'], source))
    fields.update(_thrust(data['thrust'], data.get('torque_ratio'), source,
                          as_float(fields['rotor_inertia'], source, 'rotor_inertia')))
    drag = _numbers(data.get('drag', [0.0, 0.0, 0.0]), 3, source, 'drag')
    if any(drag):
        raise ConfigError(source, 'drag', 'linear body drag is not modelled by the plant '
                          'yet: give [0, 0, 0] or leave it out')
    problem = geometry_problem(fields['rotor_x'], fields['rotor_y'], fields['rotor_spin'])
    if problem:
        raise ConfigError(source, 'rotors', problem)
    fields['arm_length'] = arm_length_of(fields['rotor_x'], fields['rotor_y'])
    vehicle = from_mapping(VehicleParams, fields, source, '')
    rotor = from_mapping(RotorParams, data.get('motor_model'), source, 'motor_model')
    if rotor.enabled and vehicle.motor_time_constant > 0.0:
        raise ConfigError(source, 'motor_time_constant', 'give either the DC-motor model '
                          '(motor_model.enabled) or a thrust time constant, not both')
    integration = data.get('integration') or {}
    refuse_unknown(integration, ('substeps',), source, 'integration')
    substeps = integration.get('substeps', 5)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ConfigError(source, 'integration.substeps', f'expected an integer >= 1, '
                          f'got {substeps!r}')
    return ModelConfig(vehicle, rotor, substeps)


def _numbers(value: Any, count: int, source: str, key: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != count:
        raise ConfigError(source, key, f'expected a list of {count} numbers, got {value!r}')
    return tuple(as_float(item, source, f'{key}[{i}]') for i, item in enumerate(value))


def _rotors(value: Any, source: str) -> dict[str, tuple]:
    if not isinstance(value, list):
        raise ConfigError(source, 'rotors', f'expected a list of rotors, got '
                          f'{type(value).__name__}')
    if len(value) != ROTOR_COUNT:
        raise ConfigError(source, 'rotors', f'a quadrotor has {ROTOR_COUNT} rotors, got '
                          f'{len(value)}')
    positions, spins = [], []
    for i, rotor in enumerate(value):
        key = f'rotors[{i}]'
        if not isinstance(rotor, Mapping):
            raise ConfigError(source, key, f'expected {{position: [x, y, z], spin: cw|ccw}}, '
                              f'got {rotor!r}')
        refuse_unknown(rotor, ('position', 'spin'), source, key)
        for needed in ('position', 'spin'):
            if needed not in rotor:
                raise ConfigError(source, f'{key}.{needed}', 'missing')
        positions.append(_numbers(rotor['position'], 3, source, f'{key}.position'))
        if rotor['spin'] not in SPINS:
            raise ConfigError(source, f'{key}.spin', f"expected 'cw' or 'ccw' (seen from "
                              f"above), got {rotor['spin']!r}")
        spins.append(SPINS[rotor['spin']])
    return {'rotor_x': tuple(p[0] for p in positions), 'rotor_y': tuple(p[1] for p in positions),
            'rotor_z': tuple(p[2] for p in positions), 'rotor_spin': tuple(spins)}


def _thrust(value: Any, torque_ratio: Any, source: str, rotor_inertia: float) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(source, 'thrust', f'expected a mapping, got {type(value).__name__}')
    command = value.get('command', 'newtons')
    if command == 'pwm':
        refuse_unknown(value, PWM_KEYS, source, 'thrust')
        numbers = {}
        for key in PWM_KEYS[1:]:
            if key not in value:
                raise ConfigError(source, f'thrust.{key}', 'missing (a PWM thrust curve needs '
                                  'pwm_min, pwm_max, Cr, wb, Ct, Cm)')
            numbers[key] = as_float(value[key], source, f'thrust.{key}')
        if torque_ratio is not None:
            raise ConfigError(source, 'torque_ratio', 'follows from the curve (Cm / Ct): '
                              'leave it out')
        if not numbers['pwm_max'] > numbers['pwm_min']:
            raise ConfigError(source, 'thrust.pwm_max', f'must be above pwm_min '
                              f'({numbers["pwm_min"]:g}), got {numbers["pwm_max"]:g}')
        top = numbers['Cr'] + numbers['wb']
        if not (numbers['Cr'] > 0.0 and top > 0.0):
            raise ConfigError(source, 'thrust.Cr', 'the curve gives no thrust at full '
                              f'throttle (Cr + wb = {top:g} rad/s)')
        return {'command': 'pwm', 'pwm_min': numbers['pwm_min'], 'pwm_max': numbers['pwm_max'],
                'curve_cr': numbers['Cr'], 'curve_wb': numbers['wb'],
                'thrust_coeff': numbers['Ct'], 'drag_coeff': numbers['Cm'],
                'max_thrust': numbers['Ct'] * top * top}
    if command != 'newtons':
        raise ConfigError(source, 'thrust.command', f"expected 'newtons' or 'pwm', got "
                          f'{command!r}')
    refuse_unknown(value, NEWTON_KEYS, source, 'thrust')
    if 'max' not in value:
        raise ConfigError(source, 'thrust.max', 'missing (the largest thrust of one rotor [N])')
    out: dict[str, Any] = {'max_thrust': value['max']}
    if 'thrust_coeff' in value:
        out['thrust_coeff'] = as_float(value['thrust_coeff'], source, 'thrust.thrust_coeff')
    elif rotor_inertia > 0.0:
        raise ConfigError(source, 'thrust.thrust_coeff', 'missing: rotor_inertia > 0 needs the '
                          'rotor speeds, Omega = sqrt(F / thrust_coeff)')
    else:
        out['thrust_coeff'] = 1.0      # unused: no rotor speed enters the model
    if ('drag_coeff' in value) == (torque_ratio is not None):
        raise ConfigError(source, 'torque_ratio', 'give the yaw moment of a rotor once: '
                          'torque_ratio [m], or thrust.drag_coeff with thrust.thrust_coeff')
    if 'drag_coeff' in value:
        if 'thrust_coeff' not in value:
            raise ConfigError(source, 'thrust.drag_coeff', 'needs thrust.thrust_coeff (the '
                              'ratio d / b is the yaw moment per newton)')
        out['drag_coeff'] = value['drag_coeff']
    else:
        ratio = as_float(torque_ratio, source, 'torque_ratio')
        if not ratio > 0.0:
            raise ConfigError(source, 'torque_ratio', f'must be > 0 m, got {ratio!r}')
        out['drag_coeff'] = ratio * out['thrust_coeff']
    return out
