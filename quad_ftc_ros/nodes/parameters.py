"""ROS parameters of the nodes: declared from the core's dataclasses, checked when changed."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from quad_ftc_ros.core.errors import ConfigError, QuadFtcError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import from_mapping


def declare_dataclass(node: Node, prefix: str, defaults: Any) -> Any:
    """Declare one ROS parameter per field of the frozen dataclass ``defaults`` (nested
    dataclasses as ``prefix.field.subfield``).

    Returns the dataclass built from the parameter values, validated like a YAML file; a bad
    value raises ConfigError naming the node and ``prefix.field``.
    """
    return from_mapping(type(defaults), declared_values(node, prefix, defaults),
                        f'node {node.get_name()} parameters', prefix)


def declared_values(node: Node, prefix: str, defaults: Any) -> dict[str, Any]:
    """Declare the parameters of a (nested) dataclass; their values as a nested mapping."""
    values = {}
    for field in dataclasses.fields(defaults):
        default = getattr(defaults, field.name)
        name = f'{prefix}.{field.name}'
        if dataclasses.is_dataclass(default):
            values[field.name] = declared_values(node, name, default)
        else:
            values[field.name] = node.declare_parameter(name, default).value
    return values


def declare_state_vector(node: Node, name: str, defaults: Sequence[float]) -> list[float]:
    """A 12-entry double array parameter in the paper's state order."""
    value = list(node.declare_parameter(name, [float(v) for v in defaults]).value)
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
