"""The graph, declared once: its topic roles, its nodes, and which roles each reads and writes.

The entry script, the composed runner, replay, the recorder, the readiness gates' subscriber
counts, packaging (console scripts and ``lib/quad_ftc_ros/<exe>``) and the tests read this
module; adding a node or a topic role is one entry here. It imports nothing but the standard
library, so that ``setup.py`` can read it before anything is installed.
"""

from __future__ import annotations

import dataclasses
from typing import Iterable

PACKAGE = 'quad_ftc_ros'

# Topic role -> the message type its publisher and subscribers are written for. Names and QoS
# of each role's topic come from a topic map (msg_configs/topics/).
ROLE_TYPES = {
    'clock': 'rosgraph_msgs/msg/Clock',
    'state_in': 'nav_msgs/msg/Odometry',
    'state_delayed': 'nav_msgs/msg/Odometry',
    'effort': 'geometry_msgs/msg/WrenchStamped',
    'thrust_cmd': 'sensor_msgs/msg/JointState',
    'thrust_applied': 'sensor_msgs/msg/JointState',
    'fault_state': 'sensor_msgs/msg/JointState',
    'reference': 'geometry_msgs/msg/PoseStamped',
    'markers': 'visualization_msgs/msg/MarkerArray',
    'disturbance': 'geometry_msgs/msg/WrenchStamped',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    'fault_estimate': 'sensor_msgs/msg/JointState',
    # (v4) beside an estimate that declares a rotor stuck: its thrust
    'fault_stuck_thrust': 'sensor_msgs/msg/JointState',
    # (v3) the sensor suite and the state estimator
    'imu': 'sensor_msgs/msg/Imu',
    'mocap': 'geometry_msgs/msg/PoseStamped',
    'sensors_sent': 'sensor_msgs/msg/JointState',
    'state_estimate': 'nav_msgs/msg/Odometry',
}
# Roles with any number of messages per step (the samples of the sensor suite).
SAMPLE_ROLES = ('imu', 'mocap')


@dataclasses.dataclass(frozen=True)
class NodeSpec:
    """One node: its executable (= node name), its module and class, its topic roles."""

    name: str
    module: str                     # ``python -m <module>``; its ``main()`` is the executable
    node_class: str                 # class in ``module`` (composed mode builds it)
    inputs: tuple[str, ...]         # roles it subscribes to in every run
    outputs: tuple[str, ...]        # roles it publishes, one message per control step each
    active_inputs: tuple[str, ...] = ()   # roles it also reads when the law is active
    # ... instead of those, when the active law flies on a fault estimator
    estimated_inputs: tuple[str, ...] = ()
    # instead of ``inputs``, when a state estimator runs (None: the same inputs)
    state_estimated_inputs: tuple[str, ...] | None = None
    finishes: bool = False          # the run ends when this node has finished
    realtime_outputs: tuple[str, ...] | None = None   # outputs on the wall clock, if fewer
    decimated_outputs: tuple[str, ...] = ()   # published every N-th step (N in the bag)
    optional_outputs: tuple[str, ...] = ()    # per step, in the runs that enable them
    event_outputs: tuple[str, ...] = ()       # published when something happens, not per step
    # any number per step, in the runs that enable them (the sensor suite's samples)
    sample_outputs: tuple[str, ...] = ()
    # runs only when the scenario names one: 'estimator' (a fault estimator) or
    # 'state_estimator'; '' for a node of every run
    runs_with: str = ''

    @property
    def optional_node(self) -> bool:
        """Whether it runs only when the scenario names its estimator."""
        return bool(self.runs_with)

    def reads(self, *, active: bool = False, estimated: bool = False,
              state_estimated: bool = False) -> tuple[str, ...]:
        """The roles it subscribes to; ``active``: the law is active, ``estimated``: a fault
        estimator runs, ``state_estimated``: a state estimator runs."""
        inputs = (self.state_estimated_inputs if state_estimated
                  and self.state_estimated_inputs is not None else self.inputs)
        if not active:
            return inputs
        return inputs + (self.estimated_inputs if estimated else self.active_inputs)

    def writes(self, *, realtime: bool = False, optional: Iterable[str] = ()) -> tuple[str, ...]:
        """The roles it publishes every step; ``optional``: the optional roles the run enables."""
        written = (self.realtime_outputs if realtime and self.realtime_outputs is not None
                   else self.outputs)
        return written + tuple(role for role in self.optional_outputs if role in optional)


# Start order: the recorder first (it must hear everything), the plant last (it starts the loop).
NODES = (
    NodeSpec('recorder', 'quad_ftc_ros.ros.nodes.recorder', 'RecorderNode',
             inputs=tuple(ROLE_TYPES), outputs=(), finishes=True),
    NodeSpec('state_estimator', 'quad_ftc_ros.ros.nodes.state_estimator', 'StateEstimatorNode',
             inputs=('imu', 'mocap', 'sensors_sent'), outputs=(),
             optional_outputs=('state_estimate',), event_outputs=('diagnostics',),
             runs_with='state_estimator'),
    NodeSpec('delay', 'quad_ftc_ros.ros.nodes.delay', 'DelayNode',
             inputs=('state_in',), outputs=('state_delayed',),
             state_estimated_inputs=('state_estimate',)),
    NodeSpec('fault_estimator', 'quad_ftc_ros.ros.nodes.fault_estimator', 'FaultEstimatorNode',
             inputs=('state_delayed', 'thrust_cmd'), outputs=(),
             optional_outputs=('fault_estimate',),
             event_outputs=('diagnostics', 'fault_stuck_thrust'), runs_with='estimator'),
    NodeSpec('fault_injector', 'quad_ftc_ros.ros.nodes.fault_injector', 'FaultInjectorNode',
             inputs=('thrust_cmd',), outputs=('thrust_applied', 'fault_state')),
    NodeSpec('smc_controller', 'quad_ftc_ros.ros.nodes.smc_controller', 'ControllerNode',
             inputs=('state_delayed', 'reference'), outputs=('effort', 'thrust_cmd'),
             active_inputs=('fault_state',),
             estimated_inputs=('fault_estimate', 'fault_stuck_thrust'),
             event_outputs=('diagnostics',)),
    NodeSpec('plant', 'quad_ftc_ros.ros.nodes.plant', 'PlantNode',
             inputs=('thrust_applied', 'reference'), outputs=('clock', 'state_in'),
             finishes=True, realtime_outputs=('state_in',), decimated_outputs=('markers',),
             optional_outputs=('disturbance', 'sensors_sent'), sample_outputs=SAMPLE_ROLES),
)
BY_NAME = {node.name: node for node in NODES}
RECORDER = 'recorder'
PLANT = 'plant'
CONTROLLER = 'smc_controller'
# Roles published when something happens, not every step (a replay sends them by stamp).
EVENT_ROLES = tuple(dict.fromkeys(role for spec in NODES for role in spec.event_outputs))
# The nodes a replay can drive: every one with per-step outputs.
REPLAYABLE = tuple(node.name for node in NODES if node.outputs or node.optional_outputs)


def node(name: str) -> NodeSpec:
    """The node of that name; KeyError names the known ones."""
    if name not in BY_NAME:
        raise KeyError(f'no node {name!r} in the graph (nodes: {", ".join(BY_NAME)})')
    return BY_NAME[name]


# On the wall clock the controller's stale-input fallback adds commands stamped between the
# steps; the fault injector forwards each: these roles may hold more than one per step.
FALLBACK_ROLES = ('effort', 'thrust_cmd', 'thrust_applied', 'fault_state')


def per_step_roles(*, realtime: bool = False, optional: Iterable[str] = ()) -> list[str]:
    """Roles with one message per control step, in the loop's order: the plant's outputs, then
    those of the node that reads them, and so on round the loop; ``optional`` names the
    optional outputs the run enables (the disturbance)."""
    order: list[str] = []
    visited: set[str] = set()
    frontier = [BY_NAME[PLANT]]
    while frontier:
        spec = frontier.pop(0)
        visited.add(spec.name)
        written = spec.writes(realtime=realtime, optional=optional)
        order += [role for role in written if role not in order]
        frontier += [other for other in NODES if other.name not in visited
                     and other.name != RECORDER and other not in frontier
                     and set(other.reads()) & set(spec.outputs + spec.optional_outputs)]
    return order


def subscriber_counts(nodes: Iterable[str], *, active: bool = False, estimated: bool = False,
                      state_estimated: bool = False) -> dict[str, int]:
    """How many subscribers each role's topic has when ``nodes`` run together."""
    counts = {role: 0 for role in ROLE_TYPES}
    for name in nodes:
        for role in node(name).reads(active=active, estimated=estimated,
                                     state_estimated=state_estimated):
            counts[role] += 1
    return counts


def min_subscribers(name: str, nodes: Iterable[str], *, active: bool = False,
                    estimated: bool = False, state_estimated: bool = False,
                    optional: Iterable[str] = ()) -> dict[str, int]:
    """The ``min_subscribers.<role>`` parameters of node ``name`` in a run of ``nodes``: each
    of its outputs (the ``optional`` ones the run enables included) waits until every reader
    of that run is matched."""
    counts = subscriber_counts(nodes, active=active, estimated=estimated,
                               state_estimated=state_estimated)
    spec = node(name)
    enabled = tuple(role for role in spec.optional_outputs + spec.sample_outputs
                    if role in optional)
    return {role: counts[role] for role in spec.outputs + spec.decimated_outputs + enabled
            + spec.event_outputs}


def console_scripts() -> list[str]:
    """``setup.py`` console scripts of the nodes: ``<exe> = <module>:main``."""
    return [f'{spec.name} = {spec.module}:main' for spec in NODES]
