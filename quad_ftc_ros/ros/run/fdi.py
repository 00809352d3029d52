"""``quad-ftc fdi --bag OUT``: an in-process estimator's estimates written as the fault-estimator
node publishes them (/quad/fault_estimate per step, /quad/fault_stuck_thrust with each estimate
that declares a stuck rotor, /diagnostics at each change of a decision and every second),
serialized as a bag stores them."""

from __future__ import annotations

import json
from pathlib import Path
import shutil

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.core.estimators.base import STUCK
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.evaluation.flight_fdi import Estimates, GridInputs
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.hosted import Cadence
from quad_ftc_ros.ros.topics import DEFAULT_TOPICS

ROLES = ('state_delayed', 'thrust_cmd', 'fault_estimate', 'fault_stuck_thrust', 'diagnostics')
NODE = 'fault_estimator'


def fdi_scenario(name: str, vehicle: str, estimator: str, inputs: GridInputs) -> dict:
    """The scenario record under which the fault-estimator node, replayed on the bag's grid
    inputs (``quad-ftc replay --node fault_estimator``), runs the estimator as fdi did: the
    grid's rate and steps, no delay, the estimator and vehicle named."""
    zeros = dict.fromkeys(STATE_NAMES, 0.0)
    return {'name': name, 'control_rate': inputs.rate, 'vehicle': vehicle,
            'duration': len(inputs.stamps) / inputs.rate, 'estimator': estimator,
            'delays': zeros, 'initial_state': zeros, 'faults': []}


def write_estimates(bag: Path, estimates: Estimates, inputs: GridInputs, record: dict,
                    scenario: dict) -> dict[str, int]:
    """Write the grid's inputs and ``estimates`` into a new bag at ``bag``: the feedback on
    /quad/odom_delayed at each grid stamp and, stamped at each, the command of the period
    after it on /quad/thrust_cmd (as a controller publishes it), so that the fault-estimator
    node replayed on it is given what fdi's estimator was; ``record`` as the bag's
    ``quad_ftc_ros.fdi`` and ``scenario`` as its ``quad_ftc_ros.scenario``. The messages per
    topic."""
    specs = {role: DEFAULT_TOPICS[role] for role in ROLES}
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        return _write(writer, specs, estimates, inputs, record, scenario)
    except BaseException:
        shutil.rmtree(bag, ignore_errors=True)          # no half-written bag left behind
        raise


def _write(writer, specs, estimates: Estimates, inputs: GridInputs, record: dict,
           scenario: dict) -> dict[str, int]:
    typestore = get_typestore(Stores.ROS2_JAZZY)
    connections = {role: writer.add_connection(spec.name, spec.type, typestore=typestore)
                   for role, spec in specs.items()}
    counts = dict.fromkeys(ROLES, 0)

    def write(role: str, stamp: int, msg) -> None:
        writer.write(connections[role], stamp, conversions.cdr_bytes(msg, specs[role].type))
        counts[role] += 1

    cadence = Cadence()
    after = np.vstack([inputs.commands[1:], inputs.commands[-1:]])
    for i, stamp in enumerate(int(s) for s in estimates.stamps):
        write('state_delayed', stamp, conversions.odometry_from_state(inputs.state[i], stamp))
        write('thrust_cmd', stamp, conversions.joint_state_from_thrusts(after[i], stamp))
        estimate = estimates.at(i)
        if np.any(estimate.decision == STUCK):
            write('fault_stuck_thrust', stamp,
                  conversions.stuck_thrust_message(estimate.stuck_thrust, stamp))
        write('fault_estimate', stamp, conversions.fault_estimate_message(estimate, stamp))
        if cadence.due(estimate.decision, stamp)[0]:
            write('diagnostics', stamp, conversions.decision_diagnostics(NODE, estimate, stamp))
            cadence.said(estimate.decision, stamp)
    writer.set_custom_data('quad_ftc_ros.fdi', json.dumps(record, sort_keys=True))
    writer.set_custom_data('quad_ftc_ros.scenario', json.dumps(scenario, sort_keys=True))
    writer.close()
    return {specs[role].name: count for role, count in counts.items()}
