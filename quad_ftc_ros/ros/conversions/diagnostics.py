"""diagnostic_msgs/DiagnosticArray of a plug-in's failure and of fault decisions."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np

from quad_ftc_ros.bags.messages import FAILURE_KEY
from quad_ftc_ros.core.estimators.base import KIND_NAMES, STUCK
from quad_ftc_ros.ros.conversions.common import ROTOR_NAMES, time_from_ns


def failure_diagnostics(node: str, what: str, failure: str, stamp_ns: int,
                        values: dict[str, str]) -> DiagnosticArray:
    """/diagnostics of a plug-in's failure: one ERROR status named ``<node>: <what>``, the
    failure's line as its message, ``values`` as key/value pairs after FAILURE_KEY (which
    tells it from an ERROR that is a finding, a rotor declared faulty)."""
    msg = DiagnosticArray()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.status = [DiagnosticStatus(
        level=DiagnosticStatus.ERROR, name=f'{node}: {what}', message=failure, hardware_id='',
        values=[KeyValue(key=FAILURE_KEY, value=what)]
        + [KeyValue(key=key, value=value) for key, value in values.items()])]
    return msg


def decision_diagnostics(node: str, estimate, stamp_ns: int) -> DiagnosticArray:
    """/diagnostics of an estimator's decisions: one status per rotor, OK or ERROR when
    declared faulty, the kind in its message ('declared faulty: stuck'), k_hat and its 1-sigma
    as values, and a stuck rotor's estimated thrust [N]."""
    msg = DiagnosticArray()
    msg.header.stamp = time_from_ns(stamp_ns)
    stuck = (np.full(4, np.nan) if estimate.stuck_thrust is None
             else np.asarray(estimate.stuck_thrust, dtype=float))
    msg.status = []
    for name, k, s, code, thrust in zip(ROTOR_NAMES, estimate.k_hat, estimate.std,
                                        estimate.decision, stuck):
        values = [KeyValue(key='k_hat', value=f'{k:.4f}'), KeyValue(key='std', value=f'{s:.4f}')]
        if code == STUCK:
            values.append(KeyValue(key='stuck_thrust', value=f'{thrust:.4f}'))
        msg.status.append(DiagnosticStatus(
            level=DiagnosticStatus.ERROR if code else DiagnosticStatus.OK,
            name=f'{node}: {name}', hardware_id=name,
            message=f'declared faulty: {KIND_NAMES[int(code)]}' if code else 'healthy',
            values=values))
    return msg
