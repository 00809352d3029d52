"""smc_controller: FT-SMC on /quad/odom_delayed, publishing U1..U4 and the rotor thrusts.

Publishes /quad/control_effort (WrenchStamped) and /quad/thrust_cmd (JointState) with the stamp
of the odometry they answer. The setpoint is the ``reference.*`` parameters until a
/quad/reference message arrives. The controller is passive: it is never told of a fault.

Stale input (wall clock, ``stale_after`` > 0): when the newest odometry arrived longer ago than
``stale_after`` seconds, the controller does not extrapolate. At the control rate it publishes
the fallback, equal thrust ``fallback_thrust`` x m g / 4 on every rotor (no torque, a slow
descent; a vehicle's own failsafe takes over from there), stamped with the wall clock, and
warns; normal control resumes with the next odometry.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState

from quad_ftc_ros import conversions
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.model import allocation
from quad_ftc_ros.core.params import (controller_from_mapping, ControllerParams, from_mapping,
                                      VehicleParams)
from quad_ftc_ros.core.smc import Reference, SlidingModeController
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns
from quad_ftc_ros.nodes.common import (declare_controller, declare_dataclass, InputHealth,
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
        self.stale_after = float(self.declare_parameter('stale_after', 0.0).value)
        fallback = float(self.declare_parameter('fallback_thrust', 0.9).value)
        source = 'node smc_controller parameters'
        if not (self.stale_after >= 0.0 and np.isfinite(self.stale_after)):
            raise ConfigError(source, 'stale_after', f'must be >= 0 s, got {self.stale_after!r}')
        if not 0.0 <= fallback <= self.vehicle.max_thrust / self.vehicle.hover_thrust:
            raise ConfigError(source, 'fallback_thrust', 'must be within [0, F_max / hover '
                              f'thrust], got {fallback!r}')
        self.fallback = np.full(4, fallback * self.vehicle.hover_thrust)
        self.stale = False
        self.period_ns = period_ns(rate)
        self.controller = SlidingModeController(self.vehicle, gains)
        self.reference = reference
        self.last_stamp: int | None = None
        self.effort_pub = self.publisher('effort', WrenchStamped)
        self.thrust_pub = self.publisher('thrust_cmd', JointState)
        # One message per publisher, filled again every step.
        self.effort_msg = conversions.wrench_from_efforts([0.0] * 4, 0.0, 0)
        self.thrust_msg = conversions.joint_state_from_thrusts([0.0] * 4, 0)
        self.gate = OutputGate(self, {'effort': self.effort_pub, 'thrust_cmd': self.thrust_pub})
        self.odom_sub = self.subscription('state_delayed', Odometry,
                                          lambda data: self.gate.submit(self.on_odom, data),
                                          raw=True)
        self.reference_sub = self.subscription('reference', PoseStamped, self.on_reference)
        self.health = InputHealth(self, self.odom_sub.topic_name)
        if self.stale_after > 0.0:
            self.stale_timer = self.create_timer(self.period_ns / NS_PER_S, self.check_stale,
                                                 clock=Clock(clock_type=ClockType.STEADY_TIME))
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

    def check_stale(self) -> None:
        """Wall clock: publish the fallback while the newest odometry is too old."""
        arrival = self.health.last_arrival
        if arrival is None or time.monotonic() - arrival <= self.stale_after:
            return
        if not self.stale:
            self.stale = True
            self.get_logger().warn(
                f'stale input: no {self.odom_sub.topic_name} for more than '
                f'{self.stale_after * 1e3:g} ms; publishing the fallback thrust '
                f'{self.fallback[0]:.3f} N per rotor until it comes back')
        stamp = self.get_clock().now().nanoseconds
        efforts = allocation(self.fallback, self.vehicle)
        self.publish_command(efforts, self.fallback, stamp)

    def on_reference(self, msg: PoseStamped) -> None:
        """A new setpoint from the topic replaces the parameters'."""
        reference = self.convert(conversions.reference_from_pose, msg,
                                 self.reference_sub.topic_name)
        if reference is not None:
            self.reference = reference

    def on_odom(self, data: bytes) -> None:
        """One control step for the measured state of this stamp."""
        decoded = self.convert(conversions.odometry_and_state_from_cdr, data,
                               self.odom_sub.topic_name)
        if decoded is None:
            return
        msg, state = decoded
        stamp = conversions.ns_from_time(msg.header.stamp)
        self.health.received(stamp)
        if self.stale:
            self.stale = False
            self.get_logger().info(f'{self.odom_sub.topic_name} is back: control resumes')
        elapsed = self.period_ns if self.last_stamp is None else stamp - self.last_stamp
        if elapsed <= 0:
            self.get_logger().warn(f'{self.odom_sub.topic_name} stamped {stamp} ns ignored: '
                                   f'not after '
                                   f'{self.last_stamp} ns', throttle_duration_sec=1.0)
            return
        self.last_stamp = stamp
        output = self.controller.update(elapsed / NS_PER_S, state, self.reference)
        if not (np.all(np.isfinite(output.efforts)) and np.all(np.isfinite(output.thrusts))):
            self.get_logger().error(f'no command for {stamp} ns: the control law gave a '
                                    'non-finite value', throttle_duration_sec=1.0)
            return
        self.health.answered(stamp)
        self.publish_command(output.efforts, output.thrusts, stamp)

    def publish_command(self, efforts, thrusts, stamp: int) -> None:
        """U1..U4 on the effort topic and F1..F4 on the thrust command topic."""
        self.effort_pub.publish(conversions.wrench_from_efforts(
            efforts, self.vehicle.arm_length, stamp, out=self.effort_msg))
        self.thrust_pub.publish(conversions.joint_state_from_thrusts(thrusts, stamp,
                                                                     out=self.thrust_msg))


def main(args=None) -> int:
    """Run the controller node."""
    return run_node(SmcControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
