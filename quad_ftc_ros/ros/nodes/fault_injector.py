"""fault_injector: rotor faults, /quad/thrust_applied = what the rotors make of /quad/thrust_cmd.

The schedule is the ``faults`` parameter, a YAML list in the scenario syntax (every fault kind:
loe, stuck, ramp, intermittent), e.g. ``"[{rotor: 1, k: 0.75, start: 2.0, end: null}]"``; the
fault state is also published on /quad/fault_state (JointState, same stamp, ``position`` =
k_1..k_4, ``effort`` = stuck thrusts when a rotor is stuck) for active laws, plots and
monitoring.
"""

from __future__ import annotations

from sensor_msgs.msg import JointState

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.scenario import parse_faults
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.base import QuadNode
from quad_ftc_ros.ros.nodes.gate import OutputGate
from quad_ftc_ros.ros.nodes.health import InputHealth
from quad_ftc_ros.ros.nodes.main import run_node
from quad_ftc_ros.ros.nodes.parameters import declare, on_parameter_change, yaml_parameter


class FaultInjectorNode(QuadNode):
    """Scales each rotor's commanded thrust by its effectiveness k_i(t)."""

    def __init__(self) -> None:
        super().__init__('fault_injector')
        text = declare(self, 'faults', '[]', 'fault schedule: a YAML list in the scenario '
                       'syntax, e.g. [{rotor: 1, k: 0.75, start: 2.0, end: null}] (s, 1)')
        self.schedule = yaml_parameter(self, 'faults', text, parse_faults)
        origin = declare(self, 'time_origin', 'zero', "what fault times count from: 'zero' "
                         "(sim time, stamp 0) or 'first' (the first command, wall clock)",
                         read_only=True)
        if origin not in ('zero', 'first'):
            raise ConfigError('node fault_injector parameters', 'time_origin',
                              f"must be 'zero' or 'first', got {origin!r}")
        # Fault windows are in seconds from stamp 0 (sim time) or from the first command
        # (the wall clock, whose stamps are since the epoch).
        self.origin_ns: int | None = 0 if origin == 'zero' else None
        self.pub = self.publisher('thrust_applied', JointState)
        self.fault_pub = self.publisher('fault_state', JointState)
        # One message per publisher, filled again every step.
        self.applied_msg = conversions.joint_state_from_thrusts([0.0] * 4, 0)
        self.fault_msg = conversions.fault_state_message([1.0] * 4, 0)
        self.gate = OutputGate(self, {'thrust_applied': self.pub, 'fault_state': self.fault_pub})
        self.sub = self.subscription('thrust_cmd', JointState,
                                     lambda msg: self.gate.submit(self.on_command, msg))
        self.health = InputHealth(self, self.sub.topic_name)
        self.get_logger().info(f'fault schedule: {text}')
        on_parameter_change(self, self.change_faults)   # after the last declaration

    def change_faults(self, changes: dict) -> str | None:
        """A new ``faults`` schedule at run time, checked like a scenario's."""
        if set(changes) != {'faults'}:
            return f'{", ".join(changes)}: only faults can change while the node runs'
        self.schedule = yaml_parameter(self, 'faults', changes['faults'], parse_faults)
        self.get_logger().info(f'fault schedule: {changes["faults"]}')
        return None

    def on_command(self, msg: JointState) -> None:
        """Apply the fault state of the command's stamp."""
        commanded = self.convert(conversions.thrusts_from_joint_state, msg, self.sub.topic_name)
        if commanded is None:
            return
        stamp = conversions.ns_from_time(msg.header.stamp)
        self.health.received(stamp)
        if self.origin_ns is None:
            self.origin_ns = stamp
        fault = self.schedule.state(stamp - self.origin_ns)
        self.health.answered(stamp)
        self.pub.publish(conversions.joint_state_from_thrusts(
            fault.apply(commanded), stamp, out=self.applied_msg))
        self.fault_pub.publish(conversions.fault_state_message(
            fault.k, stamp, out=self.fault_msg, stuck=fault.stuck))


def main(args=None) -> int:
    """Run the fault injector node."""
    return run_node(FaultInjectorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
