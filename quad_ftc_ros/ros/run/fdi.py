"""``quad-ftc fdi --bag OUT``: an in-process estimator's estimates written as the fault-estimator
node publishes them (/quad/fault_estimate per step, /quad/fault_stuck_thrust with each estimate
that declares a stuck rotor, /diagnostics at each change of a decision and every second),
serialized by rclpy as they would go over DDS."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.core.estimators.base import STUCK
from quad_ftc_ros.evaluation.flight_fdi import Estimates
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.fault_estimator import DIAGNOSTICS_PERIOD_NS
from quad_ftc_ros.ros.topics import DEFAULT_TOPICS

ROLES = ('fault_estimate', 'fault_stuck_thrust', 'diagnostics')
NODE = 'fault_estimator'


def write_estimates(bag: Path, estimates: Estimates, record: dict) -> dict[str, int]:
    """Write ``estimates`` into a new bag at ``bag`` with ``record`` as its
    ``quad_ftc_ros.fdi`` custom data; the messages per topic."""
    specs = {role: DEFAULT_TOPICS[role] for role in ROLES}
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    typestore = get_typestore(Stores.ROS2_JAZZY)
    connections = {role: writer.add_connection(spec.name, spec.type, typestore=typestore)
                   for role, spec in specs.items()}
    counts = dict.fromkeys(ROLES, 0)

    def write(role: str, stamp: int, msg) -> None:
        writer.write(connections[role], stamp, serialize_message(msg))
        counts[role] += 1

    said, said_at = None, 0
    for i, stamp in enumerate(int(s) for s in estimates.stamps):
        estimate = estimates.at(i)
        if np.any(estimate.decision == STUCK):
            write('fault_stuck_thrust', stamp,
                  conversions.stuck_thrust_message(estimate.stuck_thrust, stamp))
        write('fault_estimate', stamp, conversions.fault_estimate_message(estimate, stamp))
        if said is None or np.any(said != estimate.decision) \
                or stamp - said_at >= DIAGNOSTICS_PERIOD_NS:
            write('diagnostics', stamp, conversions.decision_diagnostics(NODE, estimate, stamp))
            said, said_at = np.array(estimate.decision), stamp
    writer.set_custom_data('quad_ftc_ros.fdi', json.dumps(record, sort_keys=True))
    writer.close()
    return {specs[role].name: count for role, count in counts.items()}
