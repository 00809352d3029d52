"""Fault estimators by name: ``oracle`` (no estimator: an active law reads the injector's fault
state after its detection delay), the built-ins ``ekf`` and ``mm``, and the plug-ins other
packages install under the entry-point group ``quad_ftc_ros.estimators``, exactly as control
laws (core.plugins).
Defaults: ``msg_configs/estimators/<name>.yaml``."""

from __future__ import annotations

import dataclasses
from typing import Any

from quad_ftc_ros.core.plugins import PluginKind, PluginSpec

ORACLE = 'oracle'
BUILTIN = {
    ORACLE: 'quad_ftc_ros.core.estimators.registry:Oracle',
    'ekf': 'quad_ftc_ros.core.estimators.ekf:EffectivenessEkf',
    'mm': 'quad_ftc_ros.core.estimators.mm:MultipleModel',
}
ENTRY_POINT_GROUP = 'quad_ftc_ros.estimators'


@dataclasses.dataclass(frozen=True)
class EstimatorSpec(PluginSpec):
    """Which fault estimator runs, with which (validated) parameters."""

    @property
    def runs(self) -> bool:
        """True for an estimator that runs (every one but the oracle)."""
        return self.name != ORACLE


@dataclasses.dataclass(frozen=True)
class OracleParams:
    """The oracle has no parameters: the active law's ``detection_delay`` is its latency."""

    def validate(self) -> None:
        return None


class Oracle:
    """No estimator: the name of today's behaviour, never built."""

    Params = OracleParams


ESTIMATORS = PluginKind('estimator', ENTRY_POINT_GROUP, BUILTIN, 'estimators', ORACLE,
                        spec=EstimatorSpec)


def parse_estimator(value: Any, source: str, key: str = 'estimator') -> EstimatorSpec:
    """A scenario's ``estimator`` value (a name, or ``{name, params}``) as an EstimatorSpec."""
    return ESTIMATORS.parse(value, source, key)


def build_estimator(spec: EstimatorSpec, vehicle, *, control_rate: float, delays) -> Any:
    """The estimator of ``spec``; a ConfigError naming it when its factory raises."""
    return ESTIMATORS.build(spec, vehicle, control_rate=control_rate, delays=delays)
