"""smc_controller: FT-SMC on /quad/odom_delayed, publishing U1..U4 and the rotor thrusts.

Publishes /quad/control_effort (WrenchStamped) and /quad/thrust_cmd (JointState) with the stamp
of the odometry they answer. The setpoint is the ``reference.*`` parameters until a
/quad/reference message arrives. The controller is passive: it is never told of a fault.
"""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

import numpy as np

from quad_ftc_ros import conversions
from quad_ftc_ros.core.params import (controller_from_mapping, ControllerParams, from_mapping,
                                      VehicleParams)
from quad_ftc_ros.core.smc import Reference, SlidingModeController
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns
from quad_ftc_ros.nodes.common import (CONTRACT_QOS, declare_controller, declare_dataclass,
                                       nested, on_parameter_change, OutputGate, QuadNode,
                                       run_node)


class SmcControllerNode(QuadNode):
    """The sliding mode controller and mixer (eq. 13) as a node."""

    def __init__(self) -> None:
        super().__init__('smc_controller')
        self.vehicle = declare_dataclass(self, 'vehicle', VehicleParams())
        gains = declare_controller(self, 'controller', ControllerParams())
        reference = declare_dataclass(self, 'reference', Reference())
        rate = float(self.declare_parameter('control_rate', 200.0).value)
        self.period_ns = period_ns(rate)
        self.controller = SlidingModeController(self.vehicle, gains)
        self.reference = reference
        self.last_stamp: int | None = None
        self.rejected = 0
        self.effort_pub = self.create_publisher(WrenchStamped, '/quad/control_effort',
                                                CONTRACT_QOS)
        self.thrust_pub = self.create_publisher(JointState, '/quad/thrust_cmd', CONTRACT_QOS)
        self.gate = OutputGate(self, {'effort': self.effort_pub, 'thrust_cmd': self.thrust_pub})
        self.odom_sub = self.create_subscription(
            Odometry, '/quad/odom_delayed', lambda msg: self.gate.submit(self.on_odom, msg),
            CONTRACT_QOS)
        self.reference_sub = self.create_subscription(PoseStamped, '/quad/reference',
                                                      self.on_reference, CONTRACT_QOS)
        on_parameter_change(self, self.change_parameters)   # after the last declaration

    def change_parameters(self, changes: dict) -> str | None:
        """Run-time ``reference.*`` and ``controller.*`` changes; the vehicle is fixed."""
        fixed = [name for name in changes if not name.startswith(('reference.', 'controller.'))]
        if fixed:
            return f'{", ".join(fixed)}: fixed while the node runs (reference.* and ' \
                   'controller.* can change)'
        source = 'node smc_controller parameters'
        current = {name: p.value for name, p in self._parameters.items()}
        current.update(changes)
        reference = from_mapping(Reference, nested(current, 'reference'), source, 'reference')
        gains = controller_from_mapping(nested(current, 'controller'), source)
        self.reference = reference
        self.controller.retune(gains)
        return None

    def on_reference(self, msg: PoseStamped) -> None:
        """A new setpoint from the topic replaces the parameters'."""
        try:
            self.reference = conversions.reference_from_pose(msg)
        except conversions.MessageError as exc:
            self.get_logger().warn(f'/quad/reference rejected: {exc}', throttle_duration_sec=1.0)

    def on_odom(self, msg: Odometry) -> None:
        """One control step for the measured state of this stamp."""
        try:
            state = conversions.state_from_odometry(msg)
        except conversions.MessageError as exc:
            self.rejected += 1
            self.get_logger().warn(f'/quad/odom_delayed rejected: {exc}',
                                   throttle_duration_sec=1.0)
            return
        stamp = conversions.ns_from_time(msg.header.stamp)
        elapsed = self.period_ns if self.last_stamp is None else stamp - self.last_stamp
        if elapsed <= 0:
            self.get_logger().warn(f'/quad/odom_delayed stamped {stamp} ns ignored: not after '
                                   f'{self.last_stamp} ns', throttle_duration_sec=1.0)
            return
        self.last_stamp = stamp
        output = self.controller.update(elapsed / NS_PER_S, state, self.reference)
        if not (np.all(np.isfinite(output.efforts)) and np.all(np.isfinite(output.thrusts))):
            self.get_logger().error(f'no command for {stamp} ns: the control law gave a '
                                    'non-finite value', throttle_duration_sec=1.0)
            return
        self.effort_pub.publish(conversions.wrench_from_efforts(
            output.efforts, self.vehicle.arm_length, stamp))
        self.thrust_pub.publish(conversions.joint_state_from_thrusts(output.thrusts, stamp))


def main(args=None) -> int:
    """Run the controller node."""
    return run_node(SmcControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
