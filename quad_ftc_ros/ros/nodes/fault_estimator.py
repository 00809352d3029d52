"""fault_estimator: fault detection and isolation in the graph. Hosts any fault estimator
(``estimator`` parameter, the built-in ``ekf`` or a plug-in; core.estimators) on what the
controller is given and what it commands, nothing else.

Reads /quad/odom_delayed and /quad/thrust_cmd; publishes /quad/fault_estimate (JointState:
position = k_hat, effort = its 1-sigma, velocity = the decision code: 0 healthy, 1 loss, 2
stuck) every step with the stamp of the odometry it answers, before it, on a step that declares
a rotor stuck, /quad/fault_stuck_thrust (effort = each stuck rotor's estimated thrust [N], nan
elsewhere; what an active law allocates around), and /diagnostics (one status per rotor, OK or
ERROR when declared faulty) on every change of a decision and every 1 s of stamp time. The
estimate of t_k uses the odometry of t_k and the command of t_(k-1), the one held over the step
before: in lockstep (``wait_for_command``) the node holds the odometry of t_k until that
command has come (the first odometry has none before it and uses hover thrust, as the
in-process loop does). On the wall clock it takes the command stamped ``command_lag`` periods
before the odometry (2 on the real-time simulated plant, which applies a command at its next
tick, so that the command of t_(k-2) is the one that acted over [t_(k-1), t_k]), waiting for it
until a later command shows it will not come (DDS delivers one topic's messages in order) or
``command_wait`` has passed, and then takes the newest it has before it. A starved machine
delivers late, not out of order: the wait is for the event, the timeout only for a command
that never comes. Only a command that answers odometry (stamped at or before the newest one
here) is such a later command: the controller's stale-input fallback is stamped with the wall
clock, which may be far from the odometry's stamps (a played bag's) and says nothing of order.

An estimator that raises or returns something unusable has failed: the node keeps its last good
estimate to the end of the run, says so once (its log and an ERROR status on /diagnostics,
which the recorder keeps in the bag's metadata), and the run ends with exit 1.
"""

from __future__ import annotations

from collections import deque
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators.base import KIND_NAMES, STUCK
from quad_ftc_ros.core.estimators.host import EstimatorError, EstimatorHost
from quad_ftc_ros.core.estimators.registry import ESTIMATORS, EstimatorSpec
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.gate import OutputGate
from quad_ftc_ros.ros.nodes.health import InputHealth, StepPace
from quad_ftc_ros.ros.nodes.hosted import Cadence, HostedEstimatorNode
from quad_ftc_ros.ros.nodes.main import run_node
from quad_ftc_ros.ros.nodes.parameters import (
    declare,
    declare_dataclass,
    declare_plugin,
    on_parameter_change,
    refuse_all,
)

SOURCE = 'node fault_estimator parameters'
class FaultEstimatorNode(HostedEstimatorNode):
    """A fault estimator between the feedback, the commands and an active law."""

    failure_error = EstimatorError
    failure_names = ('estimator', 'estimator')

    def __init__(self) -> None:
        super().__init__('fault_estimator')
        vehicle = declare_dataclass(self, 'vehicle', VehicleParams(), read_only=True)
        name = declare(self, 'estimator', 'ekf', 'the fault estimator: ekf or an installed '
                       'plug-in; its parameters are <estimator>.*', read_only=True)
        spec = self.declare_estimator(name)
        rate = float(declare(self, 'control_rate', 200.0, 'control rate [Hz]', low=0.0,
                             read_only=True))
        delays = [float(declare(self, f'delay.{state}', 0.0, f'delay of {state} in the '
                                'feedback this node is given [s]', low=0.0, read_only=True))
                  for state in STATE_NAMES]
        self.wait_for_command = bool(declare(
            self, 'wait_for_command', True, 'lockstep: the odometry of t is answered only once '
            'the command of the step before has come', read_only=True))
        self.command_wait = float(declare(
            self, 'command_wait', 2.0, 'on the wall clock: the longest an odometry waits for '
            'the command it pairs with (a later command ends the wait at once: that one will '
            'not come) before the newest before it is used [s]', low=0.0, read_only=True))
        self.command_lag = int(declare(
            self, 'command_lag', 1, "control periods from a command's stamp to the step it "
            'acts over: 1 when it acts at once (lockstep, a vehicle), 2 on the real-time '
            'simulated plant, which takes it at its next tick', low=1, read_only=True))
        try:
            self.host = EstimatorHost(spec, vehicle, control_rate=rate, delays=delays)
        except ConfigError as exc:
            raise ConfigError(SOURCE, exc.key, exc.reason) from None
        self.period_ns = period_ns(rate)
        self.hover = np.full(4, vehicle.hover_thrust)
        self.commands: dict[int, np.ndarray] = {}       # stamp -> commanded F1..F4
        self.held: deque[tuple[np.ndarray, int, float]] = deque()   # state, stamp, arrival
        self.first_stamp: int | None = None
        self.newest_stamp: int | None = None                # of the odometry come so far
        self.unpaired = 0          # wall clock: estimates made without their own command
        self.cadence = Cadence()                          # of /diagnostics
        self.pub = self.publisher('fault_estimate', JointState)
        self.stuck_pub = self.publisher('fault_stuck_thrust', JointState)
        self.diagnostics_pub = self.publisher('diagnostics', DiagnosticArray)
        self.estimate_msg = JointState()     # named rotor_1..4 by its first message
        self.stuck_msg = JointState()
        self.gate = OutputGate(self, {'fault_estimate': self.pub,
                                      'fault_stuck_thrust': self.stuck_pub,
                                      'diagnostics': self.diagnostics_pub})
        self.odom_sub = self.subscription('state_delayed', Odometry,
                                          lambda data: self.gate.submit(self.on_odom, data),
                                          raw=True)
        self.cmd_sub = self.subscription('thrust_cmd', JointState,
                                         lambda msg: self.gate.submit(self.on_command, msg))
        self.health = InputHealth(self, self.odom_sub.topic_name)
        self.pace = StepPace(self, f'estimator {name!r}', self.period_ns,
                             wall_clock=self.health.period > 0.0)
        if not self.wait_for_command:     # what waits past command_wait goes without it
            self.release_timer = self.create_timer(
                self.period_ns / NS_PER_S / 2, self.release_held,
                clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'fault estimator: {name}')
        on_parameter_change(self, refuse_all('fault estimator'))

    def declare_estimator(self, name: str) -> EstimatorSpec:
        """Declare ``<name>.*`` from the estimator's defaults; the validated spec."""
        spec = declare_plugin(self, ESTIMATORS, name, SOURCE, 'estimator')
        if not spec.runs:
            raise ConfigError(SOURCE, 'estimator', f'{name!r} runs no node (the oracle is the '
                              'fault injector\'s own fault state)')
        return spec

    def on_command(self, msg: JointState) -> None:
        """A command: kept by its stamp; held odometry may now go."""
        thrusts = self.convert(conversions.thrusts_from_joint_state, msg,
                               self.cmd_sub.topic_name)
        if thrusts is None:
            return
        self.commands[conversions.ns_from_time(msg.header.stamp)] = thrusts
        self.release_held()

    def release_held(self) -> None:
        """Answer the held odometry, oldest first, as far as their commands allow."""
        while self.held and self.estimate(*self.held[0]):
            self.held.popleft()

    def on_odom(self, data: bytes) -> None:
        """One estimate for the feedback of this stamp (held until its command has come)."""
        decoded = self.odometry(data, self.odom_sub.topic_name)
        if decoded is None:
            return
        _, state, stamp = decoded
        self.health.received(stamp)
        self.newest_stamp = stamp if self.newest_stamp is None else max(self.newest_stamp,
                                                                          stamp)
        arrival = time.monotonic()
        if self.held or not self.estimate(state, stamp, arrival):
            self.held.append((state, stamp, arrival))

    def command_before(self, stamp: int, arrival: float) -> tuple[bool, np.ndarray]:
        """(ready, the thrusts commanded over the step before ``stamp``): the command stamped
        ``command_lag`` periods before it. On the wall clock (stamps within half a period)
        it is waited for until a later command has come or ``command_wait`` after the
        odometry came, then the newest command stamped before it is taken."""
        if self.first_stamp is None or stamp == self.first_stamp:
            return True, self.hover
        wanted = stamp - self.command_lag * self.period_ns
        if wanted < self.first_stamp:
            return True, self.hover
        if self.wait_for_command:
            if wanted not in self.commands:
                return False, self.hover
            thrusts = self.commands[wanted]
        else:
            half = self.period_ns // 2
            near = [s for s in self.commands if abs(s - wanted) <= half]
            passed = any(wanted + half < s <= self.newest_stamp + half   # it will not come
                         for s in self.commands)
            if not near and not passed and time.monotonic() - arrival < self.command_wait:
                return False, self.hover
            known = near or [s for s in self.commands if s <= wanted + half]
            if not near:
                self.unpaired += 1
                self.get_logger().warn(
                    f'odometry stamped {stamp / NS_PER_S:.3f} s: no command stamped '
                    f'{wanted / NS_PER_S:.3f} s ' + ('came before a later one' if passed else
                                                     f'within {self.command_wait:g} s')
                    + f'; the newest before it is used ({self.unpaired} so far)',
                    throttle_duration_sec=1.0)
            thrusts = self.commands[max(known)] if known else self.hover
            wanted = max(known, default=wanted)
        for old in [s for s in self.commands if s < wanted]:
            del self.commands[old]
        return True, thrusts

    def estimate(self, state: np.ndarray, stamp: int, arrival: float = 0.0) -> bool:
        """Publish the estimate of ``stamp``; False when its command has not come yet."""
        if self.first_stamp is None:
            self.first_stamp = stamp
        ready, thrusts = self.command_before(stamp, arrival)
        if not ready:
            return False
        estimate = self.step_host(stamp, state, thrusts)
        if np.any(np.asarray(estimate.decision) == STUCK):
            self.stuck_pub.publish(conversions.stuck_thrust_message(
                estimate.stuck_thrust, stamp, out=self.stuck_msg))
        self.pub.publish(conversions.fault_estimate_message(estimate, stamp,
                                                            out=self.estimate_msg))
        due, changed = self.cadence.due(estimate.decision, stamp)
        if due:
            self.diagnostics_pub.publish(conversions.decision_diagnostics(
                self.get_name(), estimate, stamp))
            if changed:
                rotors = [f'rotor_{i + 1} ({KIND_NAMES[int(estimate.decision[i])]})'
                          for i in np.nonzero(estimate.faulty)[0]]
                self.get_logger().warn(f'at {stamp / NS_PER_S:.3f} s: declared faulty: '
                                       f'{", ".join(rotors) or "none"}')
            self.cadence.said(estimate.decision, stamp)
        return True


def main(args=None) -> int:
    """Run the fault estimator node."""
    return run_node(FaultEstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
