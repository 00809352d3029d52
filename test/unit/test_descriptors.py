"""Every parameter's declared range says what its ``validate()`` accepts: a value just inside a
bound is valid, so ``ros2 param describe`` never shows a range wider than the truth."""

from __future__ import annotations

import dataclasses

import pytest

from quad_ftc_ros.core.controllers.aftsmc import ActiveFtSmcParams
from quad_ftc_ros.core.controllers.fallback import FallbackParams
from quad_ftc_ros.core.controllers.lqr import LqrParams
from quad_ftc_ros.core.controllers.registry import known_laws, parse_controller
from quad_ftc_ros.core.estimators.registry import ESTIMATORS, parse_estimator
from quad_ftc_ros.core.params import describe_field
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.state_estimators.registry import parse_state_estimator, STATE_ESTIMATORS
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()
# Each parameter dataclass with the defaults its nodes declare.
DEFAULTS = {
    'vehicle': CONFIG.vehicle,
    'rotor': CONFIG.rotor,
    'fallback': FallbackParams(),
    'reference': Reference(),
    'ftsmc': parse_controller('ftsmc', 'test').params,
    'aftsmc': parse_controller('aftsmc', 'test').params,
    'lqr': parse_controller('lqr', 'test').params,
    'estimator.ekf': parse_estimator('ekf', 'test').params,
    'estimator.mm': parse_estimator('mm', 'test').params,
    'state_estimator.ekf': parse_state_estimator('ekf', 'test').params,
}


def numeric_fields(prefix: str, params):
    """(dotted name, the params, the field) of every numeric leaf field, nested ones too."""
    for field in dataclasses.fields(params):
        value = getattr(params, field.name)
        if dataclasses.is_dataclass(value):
            yield from ((name, inner, f) for name, inner, f in
                        numeric_fields(f'{prefix}.{field.name}', value))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            yield f'{prefix}.{field.name}', params, field


def _valid(params, field, value) -> bool:
    changes = {field.name: type(getattr(params, field.name))(value)}
    fields = {f.name: f for f in dataclasses.fields(params)}
    below = field.metadata.get('below')
    if below is not None:     # a bound under another field: that one at its own highest
        _, _, high = describe_field(fields[below])
        changes[below] = high - 1e-9 if high is not None else max(value * 2.0, 1.0)
    for other in fields.values():   # a field others must stay under: those at their lowest
        if other.metadata.get('below') == field.name:
            _, low, _ = describe_field(other)
            changes[other.name] = low if low is not None else min(value / 2.0, 0.0)
    return dataclasses.replace(params, **changes).validate() is None


CASES = [case for prefix, params in DEFAULTS.items() for case in numeric_fields(prefix, params)]


def test_the_cases_cover_every_built_in_plugin_and_vehicle_parameter():
    names = {name for name, _, _ in CASES}
    assert {'aftsmc.detection_delay', 'aftsmc.min_effectiveness', 'vehicle.mass',
            'ftsmc.z.boundary', 'lqr.max_tilt', 'fallback.thrust', 'estimator.ekf.release',
            'estimator.ekf.dwell', 'state_estimator.ekf.mocap_timeout'} <= names
    assert isinstance(DEFAULTS['aftsmc'], ActiveFtSmcParams)
    assert isinstance(DEFAULTS['lqr'], LqrParams)
    built_in = {*known_laws()[:3], *(f'estimator.{n}' for n in ESTIMATORS.builtin
                                     if parse_estimator(n, 'test').runs),
                *(f'state_estimator.{n}' for n in STATE_ESTIMATORS.builtin)}
    assert built_in <= set(DEFAULTS), built_in - set(DEFAULTS)


@pytest.mark.parametrize('name, params, field', CASES, ids=[case[0] for case in CASES])
def test_a_value_just_inside_each_declared_bound_is_valid(name, params, field):
    description, low, high = describe_field(field)
    assert description != field.name, f'{name} has no description'
    default = getattr(params, field.name)
    assert (low is None or default >= low) and (high is None or default <= high), name
    assert _valid(params, field, default), name
    integer = isinstance(default, int)
    for bound, inward in ((low, 1), (high, -1)):
        if bound is None:
            continue
        step = 1 if integer else 1e-6 * max(1.0, abs(bound))
        assert _valid(params, field, bound + inward * step), (
            f'{name}: the declared range says {bound + inward * step!r} is allowed, '
            'validate() refuses it')
