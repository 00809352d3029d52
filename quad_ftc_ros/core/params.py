"""Vehicle, rotor and controller parameters: frozen dataclasses loaded from YAML."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
import sys
from typing import Any, Mapping, TypeVar

import yaml

from quad_ftc_ros.core.errors import ConfigError

T = TypeVar('T')

PACKAGE = 'quad_ftc_ros'


def config_dir() -> Path:
    """Return the folder that holds the bundled YAML files (``msg_configs``).

    Looked up, in order: ``$QUAD_FTC_CONFIG_DIR``; the package's ament share folder (a colcon or
    ``pip install .`` layout); the source checkout (``pip install -e .``).
    """
    override = os.environ.get('QUAD_FTC_CONFIG_DIR')
    if override:
        return Path(override)
    candidates = [Path(sys.prefix) / 'share' / PACKAGE / 'msg_configs']
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.insert(0, Path(prefix) / 'share' / PACKAGE / 'msg_configs')
    candidates.append(Path(__file__).resolve().parents[2] / 'msg_configs')
    for candidate in candidates:
        if (candidate / 'vehicle.yaml').is_file():
            return candidate
    raise ConfigError('msg_configs', '', 'bundled configuration folder not found; '
                      'set QUAD_FTC_CONFIG_DIR')


def load_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping, with one-line errors for a missing, empty or malformed file."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding='utf-8')
    except OSError as exc:
        raise ConfigError(source, '', f'cannot read file ({exc.strerror})') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        line = f' at line {mark.line + 1}' if mark is not None else ''
        raise ConfigError(source, '', f'not valid YAML{line}') from None
    if data is None:
        raise ConfigError(source, '', 'file is empty')
    if not isinstance(data, dict):
        raise ConfigError(source, '', 'expected a mapping at top level, got '
                          f'{type(data).__name__}')
    return data


def as_float(value: Any, source: str, key: str) -> float:
    """Return ``value`` as a finite float, or raise a ConfigError naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(source, key, f'expected a number, got {value!r}')
    number = float(value)
    if not math.isfinite(number):
        raise ConfigError(source, key, f'must be finite, got {value!r}')
    return number


def from_mapping(cls: type[T], data: Any, source: str, prefix: str) -> T:
    """Build the frozen dataclass ``cls`` from a mapping, refusing unknown keys and bad types.

    Keys missing from ``data`` keep the dataclass defaults; ``validate()`` is called at the end.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(source, prefix, f'expected a mapping, got {type(data).__name__}')
    fields = {field.name: field for field in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    for key, value in data.items():
        dotted = f'{prefix}.{key}' if prefix else str(key)
        if key not in fields:
            raise ConfigError(source, dotted, f'unknown key (expected one of {", ".join(fields)})')
        default = fields[key].default
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ConfigError(source, dotted, f'expected true or false, got {value!r}')
            values[key] = value
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(source, dotted, f'expected an integer, got {value!r}')
            values[key] = value
        else:
            values[key] = as_float(value, source, dotted)
    instance = cls(**values)
    problem = instance.validate()
    if problem:
        key, reason = problem
        raise ConfigError(source, f'{prefix}.{key}' if prefix else key, reason)
    return instance


def _positive(instance: Any, names: tuple[str, ...]) -> tuple[str, str] | None:
    for name in names:
        value = getattr(instance, name)
        if not value > 0.0:
            return name, f'must be > 0, got {value!r}'
    return None


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Rigid-body and rotor constants of the quadrotor (PAPER_NOTES, OS4 defaults)."""

    mass: float = 0.65            # m [kg]
    arm_length: float = 0.23      # l [m]
    inertia_x: float = 7.5e-3     # Ix [kg m^2]
    inertia_y: float = 7.5e-3     # Iy [kg m^2]
    inertia_z: float = 1.3e-2     # Iz [kg m^2]
    rotor_inertia: float = 6.0e-5  # Jr [kg m^2]
    thrust_coeff: float = 3.13e-5  # b [N s^2]
    drag_coeff: float = 7.5e-7    # d [N m s^2]
    gravity: float = 9.81         # g [m/s^2]
    max_thrust: float = 2.54      # F_max [N] per rotor

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        return _positive(self, tuple(f.name for f in dataclasses.fields(self)))

    @property
    def hover_thrust(self) -> float:
        """Per-rotor thrust that holds the vehicle level [N]."""
        return self.mass * self.gravity / 4.0


@dataclasses.dataclass(frozen=True)
class RotorParams:
    """First-order DC-motor model of each rotor (eq. 4); ``enabled`` false means ideal rotors."""

    enabled: bool = False
    motor_inertia: float = 6.0e-5    # J [kg m^2]
    torque_constant: float = 4.3e-3  # k_m [N m/A]
    resistance: float = 0.67         # R [Ohm]

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        return _positive(self, ('motor_inertia', 'torque_constant', 'resistance'))


@dataclasses.dataclass(frozen=True)
class ChannelGains:
    """Gains of one integral sliding surface S = de + lam*e + ki*int(e) (eq. 7).

    ``switch_gain`` is K of K*sat(S/rho); ``boundary`` is rho, in the units of S. The integral
    only runs while |S| < rho and is clamped to +-``integral_limit`` (anti-windup).
    """

    lam: float = 1.0             # lambda [1/s]
    ki: float = 0.0              # integral gain [1/s^2]
    switch_gain: float = 1.0     # K [unit/s^2]
    boundary: float = 1.0        # rho [unit/s]
    integral_limit: float = 1.0  # [unit s]

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        for name in ('lam', 'ki', 'switch_gain', 'integral_limit'):
            if getattr(self, name) < 0.0:
                return name, f'must be >= 0, got {getattr(self, name)!r}'
        return _positive(self, ('boundary',))


CHANNELS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')


@dataclasses.dataclass(frozen=True)
class ControllerParams:
    """FT-SMC configuration: one ChannelGains per channel plus the attitude-setpoint limits."""

    x: ChannelGains = ChannelGains()
    y: ChannelGains = ChannelGains()
    z: ChannelGains = ChannelGains()
    roll: ChannelGains = ChannelGains()
    pitch: ChannelGains = ChannelGains()
    yaw: ChannelGains = ChannelGains()
    max_tilt: float = 0.4363     # [rad] limit on the commanded tilt (25 deg)
    switching: str = 'sat'       # 'sat' (boundary layer, eq. 11) or 'sign' (eq. 10)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        if not 0.0 < self.max_tilt < math.pi / 2:
            return 'max_tilt', f'must be in (0, pi/2) rad, got {self.max_tilt!r}'
        if self.switching not in ('sat', 'sign'):
            return 'switching', f"must be 'sat' or 'sign', got {self.switching!r}"
        return None

    def channel(self, name: str) -> ChannelGains:
        """Return the gains of channel ``name`` (one of CHANNELS)."""
        return getattr(self, name)


def controller_from_mapping(data: Any, source: str,
                            prefix: str = 'controller') -> ControllerParams:
    """Build ControllerParams from ``{x: {...}, ..., max_tilt: .., switching: ..}``."""
    if not isinstance(data, Mapping):
        raise ConfigError(source, prefix, f'expected a mapping, got {type(data).__name__}')
    values: dict[str, Any] = {}
    for key, value in data.items():
        dotted = f'{prefix}.{key}'
        if key in CHANNELS:
            values[key] = from_mapping(ChannelGains, value, source, dotted)
        elif key == 'max_tilt':
            values[key] = as_float(value, source, dotted)
        elif key == 'switching':
            values[key] = value
        else:
            raise ConfigError(source, dotted, 'unknown key (expected a channel '
                              f'{", ".join(CHANNELS)}, max_tilt or switching)')
    missing = [name for name in CHANNELS if name not in values]
    if missing:
        raise ConfigError(source, f'{prefix}.{missing[0]}', 'missing channel gains')
    params = ControllerParams(**values)
    problem = params.validate()
    if problem:
        raise ConfigError(source, f'{prefix}.{problem[0]}', problem[1])
    return params


@dataclasses.dataclass(frozen=True)
class ModelConfig:
    """Everything physical and every gain: what a run needs besides its scenario."""

    vehicle: VehicleParams
    rotor: RotorParams
    controller: ControllerParams
    substeps: int = 5   # RK4 steps per control period


def load_model_config(directory: Path | None = None) -> ModelConfig:
    """Load ``vehicle.yaml`` and ``controller.yaml`` from ``directory`` (default: bundled)."""
    directory = config_dir() if directory is None else Path(directory)
    vehicle_file = directory / 'vehicle.yaml'
    vehicle_data = load_yaml(vehicle_file)
    source = str(vehicle_file)
    _refuse_unknown(vehicle_data, ('vehicle', 'rotor'), source)
    vehicle = from_mapping(VehicleParams, vehicle_data.get('vehicle'), source, 'vehicle')
    rotor = from_mapping(RotorParams, vehicle_data.get('rotor'), source, 'rotor')
    controller_file = directory / 'controller.yaml'
    controller_data = load_yaml(controller_file)
    source = str(controller_file)
    _refuse_unknown(controller_data, ('controller', 'integration'), source)
    controller = controller_from_mapping(controller_data.get('controller'), source)
    integration = controller_data.get('integration') or {}
    _refuse_unknown(integration, ('substeps',), source, 'integration')
    substeps = integration.get('substeps', 5)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ConfigError(source, 'integration.substeps', f'expected an integer >= 1, '
                          f'got {substeps!r}')
    return ModelConfig(vehicle, rotor, controller, substeps)


def _refuse_unknown(data: Mapping[str, Any], allowed: tuple[str, ...], source: str,
                    prefix: str = '') -> None:
    if not isinstance(data, Mapping):
        raise ConfigError(source, prefix, f'expected a mapping, got {type(data).__name__}')
    for key in data:
        if key not in allowed:
            dotted = f'{prefix}.{key}' if prefix else str(key)
            raise ConfigError(source, dotted, f'unknown key (expected {", ".join(allowed)})')
