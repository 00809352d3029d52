"""Plug-ins by name, one mechanism for every kind (control laws, fault estimators): the built-ins
and what other packages install under an entry-point group.

A kind's plug-in is a factory (usually a class) carrying ``Params``, a frozen dataclass of its
parameters. Its parameters are the ``Params`` field defaults, then ``msg_configs/<folder>/
<name>.yaml`` where that file exists (after those of the names in the factory's
``defaults_from``), then what the scenario gives, as ``name`` or ``{name, params}``.
"""

from __future__ import annotations

import dataclasses
import importlib
from importlib.metadata import entry_points
from typing import Any, Mapping

from quad_ftc_ros.core.errors import ConfigError, PluginError
from quad_ftc_ros.core.params import config_dir, from_mapping, load_yaml, merged

SPEC_KEYS = ('name', 'params')
HOSTED_METHODS = ('update', 'reset')      # what every host calls on its plug-in


def hosted(plugin, kind: str, name: str):
    """A built plug-in as its host takes it (the laws', the fault and the state estimators'
    alike): refused in one line unless it has every method of HOSTED_METHODS."""
    for method in HOSTED_METHODS:
        if not callable(getattr(plugin, method, None)):
            raise ConfigError(kind, name, f'it has no {method}() method')
    return plugin


def updated(error: type[PluginError], name: str, stamp_ns: int, update, *args,
            own=lambda: True):
    """``update(stamp_ns, *args)``; whatever it raises becomes ``error``, naming the plug-in
    and the stamp, unless ``own()`` says the failure is not the plug-in's (then it goes on
    as it was raised)."""
    try:
        return update(stamp_ns, *args)
    except Exception as exc:  # a plug-in may raise anything
        if not own():
            raise
        raise error(name, stamp_ns, f'update raised {type(exc).__name__}: {exc}') from None


@dataclasses.dataclass(frozen=True)
class PluginSpec:
    """Which plug-in runs, with which (validated) parameters."""

    name: str
    params: Any          # an instance of the factory's Params dataclass

    def record(self) -> dict[str, Any]:
        """As plain data, the scenario syntax ``{name, params}``."""
        return {'name': self.name, 'params': dataclasses.asdict(self.params)}


class PluginKind:
    """The plug-ins of one kind: ``builtin`` name -> ``module:attribute``, the entry points of
    ``group``, defaults under ``msg_configs/<folder>/``; ``kind`` names the key in errors,
    ``noun`` (default ``kind``) the one plug-in whose parameters are refused."""

    def __init__(self, kind: str, group: str, builtin: Mapping[str, str], folder: str,
                 default: str, spec: type = PluginSpec, noun: str | None = None) -> None:
        self.kind, self.group, self.builtin = kind, group, dict(builtin)
        self.noun = noun or kind
        self.folder, self.default, self.spec = folder, default, spec
        self._plugins: dict[str, str] | None = None
        self._factories: dict[str, Any] = {}

    def cache_clear(self) -> None:
        """Look the installed plug-ins up again (after a package was installed)."""
        self._plugins = None
        self._factories.clear()

    def plugins(self) -> dict[str, str]:
        """Installed plug-ins: name -> ``module:attribute`` (built-in names are reserved)."""
        if self._plugins is None:
            self._plugins = {ep.name: ep.value for ep in entry_points(group=self.group)
                             if ep.name not in self.builtin}
        return self._plugins

    def known(self) -> list[str]:
        """Every name that can be given: built-ins first, then plug-ins."""
        return [*self.builtin, *sorted(self.plugins())]

    def factory(self, name: str) -> Any:
        """The factory of ``name``; a ConfigError when unknown or it cannot be imported."""
        if name in self._factories:
            return self._factories[name]
        target = self.builtin.get(name) or self.plugins().get(name)
        if target is None:
            raise ConfigError(self.kind, name, f'unknown {self.kind} (known: '
                              f'{", ".join(self.known())})')
        module, _, attribute = target.partition(':')
        try:
            factory = importlib.import_module(module)
            for part in attribute.split('.'):
                factory = getattr(factory, part)
        except Exception as exc:  # a plug-in may fail to import in any way
            raise ConfigError(self.kind, name, f'cannot load {target} '
                              f'({type(exc).__name__}: {exc})') from None
        params = getattr(factory, 'Params', None)
        if not (isinstance(params, type) and dataclasses.is_dataclass(params)):
            raise ConfigError(self.kind, name, f'{target} has no Params dataclass')
        self._factories[name] = factory
        return factory

    def default_params(self, name: str) -> dict[str, Any]:
        """The YAML defaults of ``name``: those of its ``defaults_from``, then its own file,
        each checked against its Params (a ConfigError names the file and key)."""
        factory = self.factory(name)
        data: dict[str, Any] = {}
        for source in (*getattr(factory, 'defaults_from', ()), name):
            path = config_dir() / self.folder / f'{source}.yaml'
            if path.is_file():
                data = merged(data, load_yaml(path))
                from_mapping(factory.Params, data, str(path), '')
        return data

    def parse(self, value: Any, source: str, key: str) -> Any:
        """A scenario's value (a name, or ``{name, params}``; None: the default) as a spec."""
        if value is None:
            value = self.default
        if isinstance(value, str):
            name, overrides = value, {}
        elif isinstance(value, Mapping):
            for item in value:
                if item not in SPEC_KEYS:
                    raise ConfigError(source, f'{key}.{item}',
                                      'unknown key (expected name, params)')
            name, overrides = value.get('name', self.default), value.get('params') or {}
            if not isinstance(overrides, Mapping):
                raise ConfigError(source, f'{key}.params', 'expected a mapping, got '
                                  f'{type(overrides).__name__}')
        else:
            raise ConfigError(source, key, f'expected a {self.kind} name or {{name, params}}, '
                              f'got {value!r}')
        if not isinstance(name, str):
            raise ConfigError(source, f'{key}.name', f'expected a {self.kind} name, got '
                              f'{name!r}')
        try:
            factory = self.factory(name)
        except ConfigError as exc:
            raise ConfigError(source, key if isinstance(value, str) else f'{key}.name',
                              f'{name!r}: {exc.reason}') from None
        defaults = self.default_params(name)
        try:
            params = from_mapping(factory.Params, merged(defaults, overrides), source,
                                  f'{key}.params')
        except ConfigError as exc:
            raise ConfigError(exc.source, exc.key,
                              f'{exc.reason} ({self.noun} {name})') from None
        return self.spec(name, params)

    def build(self, spec: PluginSpec, *args: Any, **kwargs: Any) -> Any:
        """The plug-in of ``spec``, its factory called with ``args`` and ``kwargs`` after the
        parameters' place; a ConfigError naming it when the factory raises."""
        factory = self.factory(spec.name)
        first, rest = (args[0], args[1:]) if args else (None, ())
        try:
            return factory(first, spec.params, *rest, **kwargs)
        except Exception as exc:  # a plug-in's factory may raise anything
            raise ConfigError(self.kind, spec.name, f'its factory raised '
                              f'{type(exc).__name__}: {exc}') from None
