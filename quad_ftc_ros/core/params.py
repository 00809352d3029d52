"""Parameters as frozen dataclasses read from YAML: the loader, the fields and their ranges."""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
import re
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
        if (candidate / 'vehicles' / 'os4.yaml').is_file():
            return candidate
    raise ConfigError('msg_configs', '', 'bundled configuration folder not found; '
                      'set QUAD_FTC_CONFIG_DIR')


def bundled_names(kind: str) -> list[str]:
    """Names of the bundled files of one kind (``msg_configs/<kind>/<name>.yaml``)."""
    return sorted(p.stem for p in (config_dir() / kind).glob('*.yaml'))


def resolve_config_file(name_or_path: str, kind: str, what: str) -> Path:
    """The file a user names: a path as given when it exists or looks like one (a .yaml or
    .yml suffix, or a folder in it); else the bundled ``msg_configs/<kind>/<name>.yaml``. A
    name with no bundled file is refused with the bundled names (``what``: 'scenario', ...)."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.exists() or len(path.parts) > 1:
        return path
    bundled = config_dir() / kind / f'{name_or_path}.yaml'
    if not bundled.is_file():
        raise ConfigError(name_or_path, '', f'no such {what} file or bundled name '
                          f'(bundled: {", ".join(bundled_names(kind))})')
    return bundled


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, stricter where a typo would pass unseen: a key given twice in
    one mapping is refused (PyYAML keeps the last), and numbers in every YAML 1.2 form are
    numbers (PyYAML, YAML 1.1, reads 1e12 as a string)."""

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise ConfigError(self.source, str(key), f'given twice (lines {seen[key]} and '
                                  f'{line}); one of them would be lost')
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats that YAML 1.1 leaves as strings: an exponent without a dot or without its
# sign (1e12, -2E-3, 1.5e3, .5e1).
_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(\.[0-9]+|[0-9][0-9_]*(\.[0-9_]*)?)[eE][-+]?[0-9]+$'),
    list('-+.0123456789'))


def parse_yaml(text: str, source: str) -> Any:
    """The YAML document in ``text`` with the loader above; a ConfigError naming ``source``
    (and the line) when it is not YAML."""
    loader = _Loader(text)
    loader.source = source
    try:
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        if mark is None:
            raise ConfigError(source, '', 'not valid YAML') from None
        lines = text.splitlines()
        where = lines[mark.line] if mark.line < len(lines) else ''
        if '\t' in where[:len(where) - len(where.lstrip())] or "'\\t'" in str(exc):
            raise ConfigError(source, '', f'a tab at line {mark.line + 1} (YAML indents with '
                              'spaces only)') from None
        problem = getattr(exc, 'problem', None)
        raise ConfigError(source, '', f'not valid YAML at line {mark.line + 1}'
                          + (f' ({problem})' if problem else '')) from None
    finally:
        loader.dispose()


def load_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping, with one-line errors for a missing, empty, binary or malformed
    file."""
    source = str(path)
    if Path(path).is_dir():
        raise ConfigError(source, '', 'is a folder, not a file')
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError(source, '', f'cannot read file ({exc.strerror})') from None
    if b'\x00' in raw:
        raise ConfigError(source, '', 'a binary file, not YAML text')
    try:
        text = raw.decode('utf-8-sig')        # a byte order mark is no error
    except UnicodeDecodeError as exc:
        raise ConfigError(source, '', f'not UTF-8 text (byte {raw[exc.start]:#04x} at offset '
                          f'{exc.start})') from None
    data = parse_yaml(text, source)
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


def param(default: Any, doc: str, *, low: float | None = None,
          high: float | None = None, below: str | None = None) -> Any:
    """A dataclass field with its description (unit included) and the range of its values
    [low, high]: checked wherever the dataclass is read from a mapping (``from_mapping``) and
    read by ``describe_field`` for ROS parameter descriptors (``ros2 param describe``).
    ``below`` names a field of the same dataclass this one must stay under (its
    ``validate()`` says so; the description carries it, since a range cannot)."""
    if below is not None:
        doc = f'{doc}; must be below {below}'
    return dataclasses.field(default=default, metadata={'doc': doc, 'low': low, 'high': high,
                                                        'below': below})


def describe_field(field: dataclasses.Field) -> tuple[str, float | None, float | None]:
    """(description, low, high) of a field made with ``param`` (the field name otherwise)."""
    meta = field.metadata
    return meta.get('doc', field.name), meta.get('low'), meta.get('high')


def check_range(field: dataclasses.Field, value: Any, source: str, key: str) -> None:
    """Refuse (ConfigError) a number outside the field's declared [low, high]."""
    _, low, high = describe_field(field)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    if low is not None and high is not None and not low <= value <= high:
        raise ConfigError(source, key, f'must be within [{low:g}, {high:g}], got {value!r}')
    if low is not None and not value >= low:
        raise ConfigError(source, key, f'must be >= {low:g}, got {value!r}')
    if high is not None and not value <= high:
        raise ConfigError(source, key, f'must be <= {high:g}, got {value!r}')


def from_mapping(cls: type[T], data: Any, source: str, prefix: str) -> T:
    """Build the frozen dataclass ``cls`` from a mapping, refusing unknown keys and bad types.

    Keys missing from ``data`` keep the dataclass defaults; a field whose default is itself a
    dataclass takes a nested mapping; ``validate()`` is called at the end (nested ones first),
    then every value given is checked against its field's declared range (``param``), so a
    bound that ``ros2 param describe`` shows holds in ``sim`` and campaigns as in the graph.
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
        values[key] = _field_value(field_default(fields[key]), value, source, dotted)
    instance = cls(**values)
    problem = instance.validate()
    if problem:
        key, reason = problem
        raise ConfigError(source, f'{prefix}.{key}' if prefix else key, reason)
    for key, value in values.items():     # what validate() leaves to the declared range
        check_range(fields[key], value, source, f'{prefix}.{key}' if prefix else key)
    return instance


def field_default(field: dataclasses.Field) -> Any:
    """The default of a dataclass field (from its default or its default factory)."""
    if field.default is not dataclasses.MISSING:
        return field.default
    return field.default_factory()      # type: ignore[misc]


def _field_value(default: Any, value: Any, source: str, dotted: str) -> Any:
    if dataclasses.is_dataclass(default):
        return from_mapping(type(default), value, source, dotted)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(source, dotted, f'expected true or false, got {value!r}')
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(source, dotted, f'expected an integer, got {value!r}')
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(source, dotted, f'expected a string, got {value!r}')
        return value
    if isinstance(default, tuple):       # a fixed number of numbers (a ROS double array)
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, '__len__'):
            raise ConfigError(source, dotted, f'expected {len(default)} numbers, got {value!r}')
        if len(value) != len(default):
            raise ConfigError(source, dotted, f'expected {len(default)} numbers, got '
                              f'{len(value)}')
        return tuple(as_float(item, source, f'{dotted}[{i}]') for i, item in enumerate(value))
    return as_float(value, source, dotted)


def merged(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``override`` laid over it, nested mappings merged key by key."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


def refuse_unknown(data: Mapping[str, Any], allowed: tuple[str, ...], source: str,
                   prefix: str = '') -> None:
    """Refuse (ConfigError) a key of ``data`` outside ``allowed``, or ``data`` not a mapping."""
    if not isinstance(data, Mapping):
        raise ConfigError(source, prefix, f'expected a mapping, got {type(data).__name__}')
    for key in data:
        if key not in allowed:
            dotted = f'{prefix}.{key}' if prefix else str(key)
            raise ConfigError(source, dotted, f'unknown key (expected {", ".join(allowed)})')
