"""Scenario files (docs/SCENARIOS.md): loading and validation with one-line errors."""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, Mapping

import numpy as np

from quad_ftc_ros.core.controllers.registry import ControllerSpec, parse_controller
from quad_ftc_ros.core.delays import delay_vector, NAMED_DELAYS
from quad_ftc_ros.core.disturbance import Disturbance
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators.registry import EstimatorSpec, parse_estimator
from quad_ftc_ros.core.faults import Fault, FaultSchedule, KIND_KEYS, KINDS
from quad_ftc_ros.core.model import STATE_NAMES, STATE_SIZE
from quad_ftc_ros.core.params import (
    as_float,
    bundled_names,
    config_dir,
    load_yaml,
    resolve_config_file,
)
from quad_ftc_ros.core.randomness import MAX_SEED
from quad_ftc_ros.core.recoverability import Recoverability, recoverability
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.sensor_suite import parse_suite, SUITE_KEYS, SuiteModel
from quad_ftc_ros.core.sensors import SensorModel
from quad_ftc_ros.core.state_estimators.registry import (
    parse_state_estimator,
    StateEstimatorSpec,
)
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns, windows_overlap
from quad_ftc_ros.core.vehicle import (
    DEFAULT_VEHICLE,
    load_model_config,
    ModelConfig,
    VehicleParams,
)

KEYS = ('name', 'description', 'duration', 'control_rate', 'seed', 'initial_state',
        'reference', 'controller', 'faults', 'delays', 'sensors', 'disturbance', 'plant',
        'estimator', 'state_estimator', 'vehicle')
REQUIRED = ('name', 'duration')
# The paper's four scenarios: the step healthy, under the Fig. 4 fault without and with the
# Table I delays, and with twice those delays.
PAPER_SCENARIOS = ('nominal', 'paper_fig4_ftsmc', 'delayed_inferior', 'paper_fig4_dsf')
REFERENCE_KEYS = ('x', 'y', 'z', 'yaw')
# The vehicle constants a scenario's ``plant`` may change for the plant alone (the geometry
# and the thrust curve are the vehicle file's).
PLANT_KEYS = ('mass', 'inertia_x', 'inertia_y', 'inertia_z', 'rotor_inertia', 'thrust_coeff',
              'drag_coeff', 'gravity', 'max_thrust', 'motor_time_constant')
MAY_BE_ZERO = ('rotor_inertia', 'motor_time_constant')
DEFAULT_RATE = 200.0   # [Hz]
RATE_RANGE = (1.0, 1e5)   # [Hz] of the control rate: outside it a run is no control loop


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario: what to fly, for how long, with which faults and delays."""

    name: str
    duration: float                  # [s] simulated
    control_rate: float              # [Hz]
    initial_state: np.ndarray        # paper order, 12 entries
    reference: Reference
    faults: tuple[Fault, ...]
    delays: np.ndarray               # [s] per state, paper order
    controller: ControllerSpec       # the law and its parameters (default: ftsmc)
    description: str = ''
    source: str = ''
    seed: int | None = None          # None: not given (0 when a random process needs one)
    sensors: SensorModel = SensorModel()
    disturbance: Disturbance = Disturbance()
    plant: tuple[tuple[str, float], ...] = ()   # vehicle parameters of the plant only
    estimator: EstimatorSpec | None = None   # (v3) None: the oracle (no estimator runs)
    suite: SuiteModel = SuiteModel()         # (v3) the rig's sensors in simulation
    # (v3) None: the controller path sees the true state (through the v2 sensor model)
    state_estimator: StateEstimatorSpec | None = None
    vehicle: str = DEFAULT_VEHICLE           # (v4) a bundled vehicle name or a file's path

    @property
    def run_seed(self) -> int:
        """The seed of every random process of the run."""
        return 0 if self.seed is None else self.seed

    @property
    def random(self) -> bool:
        """True when some process of the run draws random numbers."""
        return (bool(np.any(self.sensors.noise)) or self.sensors.dropout > 0.0
                or any(self.disturbance.gust_std) or self.suite.enabled)

    def plant_vehicle(self, nominal: VehicleParams) -> VehicleParams:
        """The vehicle the plant simulates: the nominal one with ``plant`` overrides."""
        return dataclasses.replace(nominal, **dict(self.plant)) if self.plant else nominal

    def recoverability(self, nominal: VehicleParams) -> Recoverability:
        """Whether anything could hold the plant under this scenario's faults, from physics
        alone (core.recoverability)."""
        return recoverability(self.plant_vehicle(nominal), self.faults, self.duration)

    @property
    def period_ns(self) -> int:
        """Control period [ns]."""
        return period_ns(self.control_rate)

    @property
    def steps(self) -> int:
        """Number of control steps, one state and one command each."""
        return int(round(self.duration * self.control_rate))

    def stamps_ns(self) -> np.ndarray:
        """Stamp of every control step [ns]: t_k = k * period."""
        return np.arange(self.steps, dtype=np.int64) * self.period_ns

    def fault_schedule(self) -> FaultSchedule:
        """The LOE schedule Delta(t)."""
        return FaultSchedule(self.faults)

    def delay_table(self) -> dict[str, float]:
        """Delays by state name [s]."""
        return {name: float(d) for name, d in zip(STATE_NAMES, self.delays)}

    def with_controller(self, controller: ControllerSpec) -> 'Scenario':
        """The same scenario flown by another law."""
        return dataclasses.replace(self, controller=controller)

    def record(self) -> dict[str, Any]:
        """As plain data in the scenario syntax, stored in bags so that a bag describes itself;
        ``parse_scenario`` reads it back to the same scenario. The v2 keys appear when set,
        the seed whenever it was given or a random process uses it."""
        out = {
            'name': self.name, 'duration': self.duration, 'control_rate': self.control_rate,
            'initial_state': dict(zip(STATE_NAMES, map(float, self.initial_state))),
            'reference': dataclasses.asdict(self.reference),
            'faults': [f.record() for f in self.faults],
            'delays': self.delay_table(), 'controller': self.controller.record(),
            'source': self.source,
        }
        if self.seed is not None or self.random:
            out['seed'] = self.run_seed
        if self.sensors.enabled:
            out['sensors'] = self.state_sensors_record()
        if self.suite.enabled:
            out['sensors'] = {**out.get('sensors', {}), **self.suite.record()}
        if self.disturbance.enabled:
            out['disturbance'] = self.disturbance.record()
        if self.plant:
            out['plant'] = dict(self.plant)
        if self.estimator is not None:
            out['estimator'] = self.estimator.record()
        if self.state_estimator is not None:
            out['state_estimator'] = self.state_estimator.record()
        if self.vehicle != DEFAULT_VEHICLE:
            out['vehicle'] = self.vehicle
        return out

    def model_config(self) -> ModelConfig:
        """The nominal vehicle of this scenario (the controller's; the plant adds ``plant``)."""
        return load_model_config(self.vehicle)

    def state_sensors_record(self) -> dict[str, Any]:
        """The v2 measurement model of the true state (the delay node's ``sensors``)."""
        if not self.sensors.enabled:
            return {}
        return {'noise': {n: float(v) for n, v in zip(STATE_NAMES, self.sensors.noise) if v},
                'bias': {n: float(v) for n, v in zip(STATE_NAMES, self.sensors.bias) if v},
                'dropout': self.sensors.dropout}


def bundled_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``msg_configs/scenarios``."""
    return bundled_names('scenarios')


def load_scenario(name_or_path: str, *, controller: str | None = None,
                  estimator: str | None = None, state_estimator: str | None = None) -> Scenario:
    """Load and validate a scenario given by bundled name or path; ``controller`` names a law
    that replaces the scenario's (with that law's default parameters), ``estimator`` and
    ``state_estimator`` a fault and a state estimator that replace its keys (with their
    default parameters; an error names the option)."""
    path = resolve_config_file(name_or_path, 'scenarios', 'scenario')
    replaced = {key: name for key, name in (('estimator', estimator),
                                            ('state_estimator', state_estimator))
                if name is not None}
    source = str(path) + ''.join(f' with --{key.replace("_", "-")} {name}'
                                 for key, name in replaced.items())
    scenario = parse_scenario({**load_yaml(path), **replaced}, source)
    if controller is not None:
        scenario = scenario.with_controller(parse_controller(controller, '--controller'))
    return scenario


def parse_scenario(data: Mapping[str, Any], source: str) -> Scenario:
    """Validate a scenario mapping; every refusal is a ConfigError naming source and key."""
    for key in data:
        if key not in KEYS:
            raise ConfigError(source, str(key), f'unknown key (expected {", ".join(KEYS)})')
    for key in REQUIRED:
        if key not in data:
            raise ConfigError(source, key, 'missing required key')
    name = data['name']
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(source, 'name', f'expected a non-empty string, got {name!r}')
    description = data.get('description', '')
    if not isinstance(description, str):
        raise ConfigError(source, 'description', f'expected a string, got {description!r}')
    duration = as_float(data['duration'], source, 'duration')
    if duration <= 0.0:
        raise ConfigError(source, 'duration', f'must be > 0 s, got {duration!r}')
    rate = as_float(data.get('control_rate', DEFAULT_RATE), source, 'control_rate')
    if not RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
        raise ConfigError(source, 'control_rate', f'must be within [{RATE_RANGE[0]:g}, '
                          f'{RATE_RANGE[1]:g}] Hz, got {rate!r}')
    if abs(NS_PER_S / rate - round(NS_PER_S / rate)) > 1e-6:
        raise ConfigError(source, 'control_rate', f'{rate!r} Hz does not give a whole number '
                          'of nanoseconds per period')
    if not _whole(duration * rate):
        raise ConfigError(source, 'duration', f'{duration!r} s is not a whole number of '
                          f'control periods at {rate!r} Hz')
    initial = _initial_state(data.get('initial_state', {}), source)
    reference = _reference(data.get('reference', {}), source)
    plant = _plant(data.get('plant'), source)
    vehicle = _vehicle(data.get('vehicle', DEFAULT_VEHICLE), source)
    model = load_model_config(vehicle)
    max_thrust = dataclasses.replace(model.vehicle, **dict(plant)).max_thrust
    faults = _faults(data.get('faults', []), source, max_thrust)
    _within_run(((f'faults[{i}]', f.start) for i, f in enumerate(faults)), duration, source)
    delays = _delays(data.get('delays', 'none'), rate, source)
    controller = parse_controller(data.get('controller'), source)
    estimator = None
    if data.get('estimator') is not None:
        estimator = parse_estimator(data['estimator'], source)
        estimator = estimator if estimator.runs else None
    if estimator is not None:
        _check_detection_delay(controller, estimator.name, source)
    sensors = _sensors(data.get('sensors'), source)
    suite = parse_suite(_mapping(data.get('sensors'), source, 'sensors'), source,
                        control_rate=rate, substeps=model.substeps)
    _within_run(((f'sensors.faults[{i}]', f.start) for i, f in enumerate(suite.faults)),
                duration, source)
    state_estimator = None
    if data.get('state_estimator') is not None:
        state_estimator = parse_state_estimator(data['state_estimator'], source)
        _check_estimation(data.get('sensors') or {}, suite, source)
    return Scenario(name=name, duration=duration, control_rate=rate, initial_state=initial,
                    reference=reference, faults=faults, delays=delays, controller=controller,
                    description=description.strip(), source=source,
                    seed=_seed(data.get('seed'), source),
                    sensors=sensors,
                    disturbance=_disturbance(data.get('disturbance'), source), plant=plant,
                    estimator=estimator, suite=suite, state_estimator=state_estimator,
                    vehicle=vehicle)


def _vehicle(value: Any, source: str) -> str:
    """The vehicle a scenario names: a bundled name as it is, a file as its absolute path
    (so that a bag's record finds it from any folder); its file is read and checked here."""
    if not isinstance(value, str) or not value:
        raise ConfigError(source, 'vehicle', f'expected a vehicle name or a path, got {value!r}')
    try:
        path = resolve_config_file(value, 'vehicles', 'vehicle')
        load_model_config(value)
    except ConfigError as exc:
        raise ConfigError(source, 'vehicle', f'{value!r}: {exc}') from None
    named = path.parent == config_dir() / 'vehicles' and path.stem == value
    return value if named else str(path.resolve())


def _within_run(starts, duration: float, source: str) -> None:
    """Refuse a fault that starts at or after the end of the run: it would never act, and
    the run would be scored as if it had (a missed detection of a fault that never was)."""
    for key, start in starts:
        if start >= duration:
            raise ConfigError(source, f'{key}.start', f'{start:g} s is at or after the end of '
                              f'the run ({duration:g} s): the fault would never act')


def _check_detection_delay(controller: ControllerSpec, estimator: str, source: str) -> None:
    """``detection_delay`` is the oracle's latency: with an estimator, the estimator's own
    latency is the delay, so a detection delay set away from the law's default would be
    ignored (a record carries the default, which says nothing)."""
    given = getattr(controller.params, 'detection_delay', None)
    if given != _default_detection_delay(str(config_dir()), controller.name):
        raise ConfigError(source, 'controller.params.detection_delay', f'{given:g} s applies '
                          f'to the oracle only: with estimator {estimator!r} its own latency '
                          'is the detection delay (remove the key)')


def _check_estimation(sensors: Mapping[str, Any], suite: SuiteModel, source: str) -> None:
    """A state estimator needs the suite's IMU and mocap, and refuses the v2 noise model
    (the suite's own noise is the measurement model)."""
    for key in ('noise', 'bias', 'dropout'):
        if key in sensors:
            raise ConfigError(source, f'sensors.{key}', 'the v2 state-noise keys do not go '
                              'with a state_estimator: the sensor suite (sensors.imu, '
                              'sensors.mocap) is its measurement model')
    for name in ('imu', 'mocap'):
        if getattr(suite, name) is None:
            raise ConfigError(source, f'sensors.{name}', 'missing: a state_estimator reads '
                              'the IMU and the motion capture of the sensor suite')


@functools.lru_cache(maxsize=16)
def _default_detection_delay(directory: str, law: str) -> float | None:
    """The detection delay of ``law``'s defaults in ``directory`` (read once per process:
    campaigns parse thousands of scenarios)."""
    return getattr(parse_controller(law, 'defaults').params, 'detection_delay', None)


def _whole(value: float) -> bool:
    return abs(value - round(value)) < 1e-6


def _mapping(value: Any, source: str, key: str) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ConfigError(source, key, f'expected a mapping, got {type(value).__name__}')
    return value


def _initial_state(value: Any, source: str) -> np.ndarray:
    state = np.zeros(STATE_SIZE)
    for key, item in _mapping(value, source, 'initial_state').items():
        if key not in STATE_NAMES:
            raise ConfigError(source, f'initial_state.{key}', 'unknown state (expected one of '
                              f'{", ".join(STATE_NAMES)})')
        state[STATE_NAMES.index(key)] = as_float(item, source, f'initial_state.{key}')
    if abs(state[STATE_NAMES.index('pitch')]) >= math.pi / 2:
        raise ConfigError(source, 'initial_state.pitch', 'must be within (-pi/2, pi/2) rad')
    return state


def _reference(value: Any, source: str) -> Reference:
    values = {}
    for key, item in _mapping(value, source, 'reference').items():
        if key not in REFERENCE_KEYS:
            raise ConfigError(source, f'reference.{key}', 'unknown key (expected '
                              f'{", ".join(REFERENCE_KEYS)})')
        values[key] = as_float(item, source, f'reference.{key}')
    return Reference(**values)


def parse_faults(value: Any, source: str, max_thrust: float | None = None) -> FaultSchedule:
    """A fault list in scenario syntax as a FaultSchedule (for nodes that take it as text);
    stuck thrusts are checked against ``max_thrust`` (default: the bundled os4's)."""
    if max_thrust is None:
        max_thrust = load_model_config().vehicle.max_thrust
    return FaultSchedule(_faults(value, source, max_thrust))


def _faults(value: Any, source: str, max_thrust: float) -> tuple[Fault, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise ConfigError(source, 'faults', f'expected a list, got {type(value).__name__}')
    faults = []
    for index, item in enumerate(value):
        fault = _fault(item, source, f'faults[{index}]', max_thrust)
        for other_index, other in enumerate(faults):
            if other.rotor == fault.rotor and windows_overlap(other.start, other.end,
                                                              fault.start, fault.end):
                raise ConfigError(source, f'faults[{index}]', f'overlaps faults[{other_index}] '
                                  f'on rotor {fault.rotor}; give one window per time span')
        faults.append(fault)
    return tuple(faults)


def _fault(item: Any, source: str, where: str, max_thrust: float) -> Fault:
    if not isinstance(item, Mapping):
        raise ConfigError(source, where, f'expected a mapping, got {type(item).__name__}')
    kind = item.get('kind', 'loe')
    if kind not in KINDS:
        raise ConfigError(source, f'{where}.kind', f'unknown fault kind {kind!r} (expected '
                          f'{", ".join(KINDS)})')
    own = KIND_KEYS[kind]
    allowed = ('rotor', 'kind', *own, 'start', 'end')
    for key in item:
        if key not in allowed:
            raise ConfigError(source, f'{where}.{key}', f'unknown key for kind {kind} '
                              f'(expected {", ".join(allowed)})')
    for key in ('rotor', *own):
        if key not in item:
            raise ConfigError(source, f'{where}.{key}', f'missing required key (kind {kind} '
                              f'needs rotor, {", ".join(own)})')
    rotor = item['rotor']
    if isinstance(rotor, bool) or not isinstance(rotor, int) or not 1 <= rotor <= 4:
        raise ConfigError(source, f'{where}.rotor', f'must be an integer 1..4, got {rotor!r}')
    values = {key: as_float(item[key], source, f'{where}.{key}') for key in own}
    ranges = {'k': (0.0, 1.0, '[0, 1]'), 'thrust': (0.0, max_thrust, f'[0, {max_thrust:g}] N '
                                                                     '(F_max of the plant)')}
    for key, (low, high, text) in ranges.items():
        if key in values and not low <= values[key] <= high:
            raise ConfigError(source, f'{where}.{key}', f'must be within {text}, '
                              f'got {values[key]!r}')
    for key in ('ramp', 'period'):
        if key in values and not values[key] > 0.0:
            raise ConfigError(source, f'{where}.{key}', f'must be > 0 s, got {values[key]!r}')
    if 'duty' in values and not 0.0 < values['duty'] <= 1.0:
        raise ConfigError(source, f'{where}.duty', f'must be within (0, 1], '
                          f'got {values["duty"]!r}')
    start = as_float(item.get('start', 0.0), source, f'{where}.start')
    if start < 0.0:
        raise ConfigError(source, f'{where}.start', f'must be >= 0 s, got {start!r}')
    end = item.get('end')
    if end is not None:
        end = as_float(end, source, f'{where}.end')
        if end <= start:
            raise ConfigError(source, f'{where}.end', f'must be after start ({start!r} s), '
                              f'got {end!r}')
    return Fault(rotor=rotor, start=start, end=end, kind=kind, **values)


def _seed(value: Any, source: str) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_SEED:
        raise ConfigError(source, 'seed', f'must be an integer in [0, 2^63 - 1], got {value!r}')
    return value


def _per_state(value: Any, source: str, key: str, *, low: float | None) -> np.ndarray:
    values = np.zeros(STATE_SIZE)
    for name, item in _mapping(value, source, key).items():
        if name not in STATE_NAMES:
            raise ConfigError(source, f'{key}.{name}', 'unknown state (expected one of '
                              f'{", ".join(STATE_NAMES)})')
        number = as_float(item, source, f'{key}.{name}')
        if low is not None and number < low:
            raise ConfigError(source, f'{key}.{name}', f'must be >= {low:g}, got {number!r}')
        values[STATE_NAMES.index(name)] = number
    return values


def parse_sensors(value: Any, source: str) -> SensorModel:
    """The ``sensors`` key in scenario syntax (also the delay node's parameter)."""
    return _sensors(value, source)


def parse_disturbance(value: Any, source: str) -> Disturbance:
    """The ``disturbance`` key in scenario syntax (also the plant node's parameter)."""
    return _disturbance(value, source)


def _sensors(value: Any, source: str) -> SensorModel:
    data = _mapping(value, source, 'sensors')
    for key in data:
        if key not in ('noise', 'bias', 'dropout', *SUITE_KEYS):
            raise ConfigError(source, f'sensors.{key}', 'unknown key (expected noise, bias, '
                              f'dropout, {", ".join(SUITE_KEYS)})')
    dropout = as_float(data.get('dropout', 0.0), source, 'sensors.dropout')
    if not 0.0 <= dropout < 1.0:
        raise ConfigError(source, 'sensors.dropout', f'a probability must be within [0, 1), '
                          f'got {dropout!r}')
    return SensorModel(noise=_per_state(data.get('noise'), source, 'sensors.noise', low=0.0),
                       bias=_per_state(data.get('bias'), source, 'sensors.bias', low=None),
                       dropout=dropout)


def _axes(value: Any, source: str, key: str, *, low: float | None) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != 3:
        raise ConfigError(source, key, f'expected [x, y, z] in the world frame, got {value!r}')
    numbers = tuple(as_float(item, source, f'{key}[{i}]') for i, item in enumerate(value))
    for i, number in enumerate(numbers):
        if low is not None and number < low:
            raise ConfigError(source, f'{key}[{i}]', f'must be >= {low:g}, got {number!r}')
    return numbers


def _disturbance(value: Any, source: str) -> Disturbance:
    data = _mapping(value, source, 'disturbance')
    for key in data:
        if key not in ('force', 'gust'):
            raise ConfigError(source, f'disturbance.{key}', 'unknown key (expected force, gust)')
    force = _axes(data.get('force', [0.0, 0.0, 0.0]), source, 'disturbance.force', low=None)
    gust = _mapping(data.get('gust'), source, 'disturbance.gust')
    for key in gust:
        if key not in ('std', 'tau'):
            raise ConfigError(source, f'disturbance.gust.{key}', 'unknown key (expected std, '
                              'tau)')
    std = _axes(gust.get('std', [0.0, 0.0, 0.0]), source, 'disturbance.gust.std', low=0.0)
    tau = as_float(gust.get('tau', 1.0), source, 'disturbance.gust.tau')
    if not tau > 0.0:
        raise ConfigError(source, 'disturbance.gust.tau', f'must be > 0 s, got {tau!r}')
    return Disturbance(force=force, gust_std=std, tau=tau)


def _plant(value: Any, source: str) -> tuple[tuple[str, float], ...]:
    overrides = []
    for key, item in _mapping(value, source, 'plant').items():
        if key not in PLANT_KEYS:
            raise ConfigError(source, f'plant.{key}', f'unknown vehicle parameter (expected '
                              f'{", ".join(PLANT_KEYS)})')
        number = as_float(item, source, f'plant.{key}')
        if key in MAY_BE_ZERO and not number >= 0.0:
            raise ConfigError(source, f'plant.{key}', f'must be >= 0, got {number!r}')
        if key not in MAY_BE_ZERO and not number > 0.0:
            raise ConfigError(source, f'plant.{key}', f'must be > 0, got {number!r}')
        overrides.append((key, number))
    return tuple(overrides)


def _delays(value: Any, rate: float, source: str) -> np.ndarray:
    if isinstance(value, str) and value in NAMED_DELAYS:
        table: Mapping[str, Any] = NAMED_DELAYS[value]
    elif isinstance(value, Mapping):
        table = value
    else:
        raise ConfigError(source, 'delays', f"expected 'none', 'table1' or a mapping of state "
                          f'names to seconds, got {value!r}')
    for key, item in table.items():
        if key not in STATE_NAMES:
            raise ConfigError(source, f'delays.{key}', 'unknown state (expected one of '
                              f'{", ".join(STATE_NAMES)})')
        seconds = as_float(item, source, f'delays.{key}')
        if seconds < 0.0:
            raise ConfigError(source, f'delays.{key}', f'must be >= 0 s, got {seconds!r}')
        if not _whole(seconds * rate):
            raise ConfigError(source, f'delays.{key}', f'{seconds!r} s is not a whole number of '
                              f'control periods at {rate!r} Hz')
    return delay_vector({k: float(v) for k, v in table.items()})
