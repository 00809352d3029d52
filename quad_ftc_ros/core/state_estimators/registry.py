"""State estimators by name: the built-in ``ekf`` and the plug-ins other packages install under
the entry-point group ``quad_ftc_ros.state_estimators``, exactly as control laws and fault
estimators (core.plugins). Defaults: ``msg_configs/state_estimators/<name>.yaml``."""

from __future__ import annotations

import dataclasses
from typing import Any

from quad_ftc_ros.core.plugins import PluginKind, PluginSpec

BUILTIN = {'ekf': 'quad_ftc_ros.core.state_estimators.ekf:InertialEkf'}
ENTRY_POINT_GROUP = 'quad_ftc_ros.state_estimators'


@dataclasses.dataclass(frozen=True)
class StateEstimatorSpec(PluginSpec):
    """Which state estimator runs, with which (validated) parameters."""


STATE_ESTIMATORS = PluginKind('state estimator', ENTRY_POINT_GROUP, BUILTIN,
                              'state_estimators', 'ekf', spec=StateEstimatorSpec)


def parse_state_estimator(value: Any, source: str,
                          key: str = 'state_estimator') -> StateEstimatorSpec:
    """A scenario's ``state_estimator`` value (a name, or ``{name, params}``)."""
    return STATE_ESTIMATORS.parse(value, source, key)
