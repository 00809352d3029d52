"""ROS parameters of the nodes: declared from the core's dataclasses, checked when changed."""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from quad_ftc_ros.core.errors import ConfigError, QuadFtcError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import describe_field, from_mapping, parse_yaml


def declare(node: Node, name: str, default: Any, description: str, *,
            low: float | None = None, high: float | None = None,
            read_only: bool = False) -> Any:
    """Declare one parameter with the descriptor ``ros2 param describe`` shows: description
    (unit included), range (``low``/``high``, inclusive; rclpy then refuses values outside it)
    and read-only flag. Returns its value; a value outside the range raises ConfigError."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if low is not None or high is not None:
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f'{name}: a range needs a numeric default')
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(low) if low is not None else -2**63,
                to_value=int(high) if high is not None else 2**63 - 1, step=1)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=-math.inf if low is None else float(low),
                to_value=math.inf if high is None else float(high), step=0.0)]
    try:
        return node.declare_parameter(name, default, descriptor).value
    except InvalidParameterValueException as exc:
        # rclpy names the value only in its message: "Invalid parameter value (V) for ..."
        given = re.search(r'value \((.*?)\) for parameter', str(exc))
        raise ConfigError(f'node {node.get_name()} parameters', name,
                          f'must be within [{"-inf" if low is None else f"{low:g}"}, '
                          f'{"inf" if high is None else f"{high:g}"}]'
                          + (f', got {given.group(1)}' if given else '')) from None


def declare_dataclass(node: Node, prefix: str, defaults: Any, *,
                      read_only: bool = False) -> Any:
    """Declare one ROS parameter per field of the frozen dataclass ``defaults`` (nested
    dataclasses as ``prefix.field.subfield``), described from the fields' metadata.

    Returns the dataclass built from the parameter values, validated like a YAML file; a bad
    value raises ConfigError naming the node and ``prefix.field``.
    """
    return from_mapping(type(defaults), declared_values(node, prefix, defaults,
                                                        read_only=read_only),
                        f'node {node.get_name()} parameters', prefix)


def declared_values(node: Node, prefix: str, defaults: Any, *,
                    read_only: bool = False) -> dict[str, Any]:
    """Declare the parameters of a (nested) dataclass; their values as a nested mapping."""
    values = {}
    for field in dataclasses.fields(defaults):
        default = getattr(defaults, field.name)
        name = f'{prefix}.{field.name}'
        if dataclasses.is_dataclass(default):
            values[field.name] = declared_values(node, name, default, read_only=read_only)
            continue
        description, low, high = describe_field(field)
        numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
        values[field.name] = declare(node, name, default, description,
                                     low=low if numeric else None,
                                     high=high if numeric else None, read_only=read_only)
    return values


def declare_plugin(node: Node, kind, name: str, source: str, key: str):
    """Declare ``<name>.*`` from the defaults of plug-in ``name`` of ``kind`` (a
    core.plugins.PluginKind); its spec, with the values set validated. An unknown name is a
    ConfigError on ``key``."""
    try:
        factory = kind.factory(name)
    except ConfigError as exc:
        raise ConfigError(source, key, f'{name!r}: {exc.reason}') from None
    defaults = from_mapping(factory.Params, kind.default_params(name), source, name)
    params = from_mapping(factory.Params, declared_values(node, name, defaults, read_only=True),
                          source, name)
    return kind.spec(name, params)


def declare_state_vector(node: Node, name: str, defaults: Sequence[float], description: str,
                         *, read_only: bool = False) -> list[float]:
    """A 12-entry double array parameter in the paper's state order."""
    value = list(declare(node, name, [float(v) for v in defaults], description,
                         read_only=read_only))
    if len(value) != len(STATE_NAMES):
        raise ConfigError(f'node {node.get_name()} parameters', name,
                          f'expected {len(STATE_NAMES)} values ({", ".join(STATE_NAMES)}), '
                          f'got {len(value)}')
    return [float(v) for v in value]


def on_parameter_change(node: Node, handler: Callable[[dict[str, Any]], str | None]) -> None:
    """Check (and apply) run-time parameter changes: ``handler`` returns a refusal or None.

    A refused change is not applied; ``ros2 param set`` shows the reason.
    """
    def callback(params: list[Parameter]) -> SetParametersResult:
        try:
            reason = handler({p.name: p.value for p in params})
        except QuadFtcError as exc:
            reason = str(exc)
        if reason:
            node.get_logger().warn(f'parameter change refused: {reason}')
        return SetParametersResult(successful=not reason, reason=reason or '')

    node.add_on_set_parameters_callback(callback)


def nested(flat: dict[str, Any], prefix: str) -> dict[str, Any]:
    """``{'prefix.a.b': v}`` -> ``{'a': {'b': v}}`` for the names under ``prefix``."""
    out: dict[str, Any] = {}
    for name, value in flat.items():
        if not name.startswith(prefix + '.'):
            continue
        *parents, leaf = name[len(prefix) + 1:].split('.')
        level = out
        for parent in parents:
            level = level.setdefault(parent, {})
        level[leaf] = value
    return out


def refuse_all(name: str) -> Callable[[dict[str, Any]], str]:
    """A handler for nodes whose parameters are fixed once they run."""
    return lambda changes: f'{", ".join(changes)}: the {name} parameters are fixed while it runs'


def yaml_parameter(node: Node, name: str, text, parse):
    """A parameter holding YAML text in the scenario syntax, parsed by ``parse``; ConfigError
    naming the node and parameter when it is not valid."""
    source = f'node {node.get_name()} parameters'
    if not isinstance(text, str):
        raise ConfigError(source, name, f'expected YAML text, got {text!r}')
    try:
        data = parse_yaml(text, source)
    except ConfigError as exc:
        raise ConfigError(source, name, exc.reason) from None
    return parse(data, source)
