"""Control laws by name: the built-ins and the plug-ins other packages install.

A plug-in is an entry point of the group ``quad_ftc_ros.controllers`` (name -> factory), e.g. in
its ``setup.py``: ``entry_points={'quad_ftc_ros.controllers': ['hover = my_pkg.law:HoverLaw']}``.
A law's parameters are its factory's ``Params`` dataclass: its field defaults, then
``msg_configs/controllers/<name>.yaml`` where that file exists (after those of the laws named in
the factory's ``defaults_from``), then what the scenario gives.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
from importlib.metadata import entry_points
from typing import Any, Mapping

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.params import config_dir, from_mapping, load_yaml, merged

# name -> module:attribute of the factory. Adding a built-in law is one line here.
BUILTIN = {
    'ftsmc': 'quad_ftc_ros.core.controllers.ftsmc:FtSmc',
    'lqr': 'quad_ftc_ros.core.controllers.lqr:Lqr',
    'aftsmc': 'quad_ftc_ros.core.controllers.aftsmc:ActiveFtSmc',
}
ENTRY_POINT_GROUP = 'quad_ftc_ros.controllers'
DEFAULT_LAW = 'ftsmc'
SPEC_KEYS = ('name', 'params')


@dataclasses.dataclass(frozen=True)
class ControllerSpec:
    """Which law runs, with which (validated) parameters."""

    name: str
    params: Any          # an instance of the factory's Params dataclass

    def record(self) -> dict[str, Any]:
        """As plain data, the scenario syntax ``{name, params}``."""
        return {'name': self.name, 'params': dataclasses.asdict(self.params)}


@functools.cache
def plugins() -> dict[str, str]:
    """Installed plug-in laws: name -> ``module:attribute`` (built-in names are reserved)."""
    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)
            if ep.name not in BUILTIN}


def known_laws() -> list[str]:
    """Every law that can be named: built-ins first, then plug-ins."""
    return [*BUILTIN, *sorted(plugins())]


@functools.cache
def law_factory(name: str) -> Any:
    """The factory of law ``name``; a ConfigError when unknown or it cannot be imported."""
    target = BUILTIN.get(name) or plugins().get(name)
    if target is None:
        raise ConfigError('controller', name, f'unknown controller (known: '
                          f'{", ".join(known_laws())})')
    module, _, attribute = target.partition(':')
    try:
        factory = importlib.import_module(module)
        for part in attribute.split('.'):
            factory = getattr(factory, part)
    except Exception as exc:  # a plug-in may fail to import in any way
        raise ConfigError('controller', name, f'cannot load {target} '
                          f'({type(exc).__name__}: {exc})') from None
    params = getattr(factory, 'Params', None)
    if not (isinstance(params, type) and dataclasses.is_dataclass(params)):
        raise ConfigError('controller', name, f'{target} has no Params dataclass')
    return factory


def default_params(name: str) -> dict[str, Any]:
    """The YAML defaults of a law: those of its ``defaults_from`` laws, then its own file,
    each checked against the law's Params (a ConfigError names the file and key)."""
    factory = law_factory(name)
    data: dict[str, Any] = {}
    for source in (*getattr(factory, 'defaults_from', ()), name):
        path = config_dir() / 'controllers' / f'{source}.yaml'
        if path.is_file():
            data = merged(data, load_yaml(path))
            from_mapping(factory.Params, data, str(path), '')
    return data


def parse_controller(value: Any, source: str, key: str = 'controller') -> ControllerSpec:
    """A scenario's ``controller`` value (a name, or ``{name, params}``) as a ControllerSpec."""
    if value is None:
        value = DEFAULT_LAW
    if isinstance(value, str):
        name, overrides = value, {}
    elif isinstance(value, Mapping):
        for item in value:
            if item not in SPEC_KEYS:
                raise ConfigError(source, f'{key}.{item}', 'unknown key (expected name, params)')
        name, overrides = value.get('name', DEFAULT_LAW), value.get('params') or {}
        if not isinstance(overrides, Mapping):
            raise ConfigError(source, f'{key}.params', 'expected a mapping, got '
                              f'{type(overrides).__name__}')
    else:
        raise ConfigError(source, key, f'expected a law name or {{name, params}}, got {value!r}')
    if not isinstance(name, str):
        raise ConfigError(source, f'{key}.name', f'expected a law name, got {name!r}')
    try:
        factory = law_factory(name)
    except ConfigError as exc:
        raise ConfigError(source, key if isinstance(value, str) else f'{key}.name',
                          f'{name!r}: {exc.reason}') from None
    defaults = default_params(name)
    try:
        params = from_mapping(factory.Params, merged(defaults, overrides), source, f'{key}.params')
    except ConfigError as exc:
        raise ConfigError(exc.source, exc.key, f'{exc.reason} (law {name})') from None
    return ControllerSpec(name, params)


def build_law(spec: ControllerSpec, vehicle, *, control_rate: float, xp) -> Any:
    """The law of ``spec``; a ConfigError naming the law when its factory raises."""
    factory = law_factory(spec.name)
    try:
        return factory(vehicle, spec.params, control_rate=control_rate, xp=xp)
    except Exception as exc:  # a plug-in's factory may raise anything
        raise ConfigError('controller', spec.name, f'its factory raised '
                          f'{type(exc).__name__}: {exc}') from None
