"""smc_controller: the controller node. Hosts any control law (``controller`` parameter, default
``ftsmc``, the paper's FT-SMC) on /quad/odom_delayed, publishing U1..U4 and the rotor thrusts.

Publishes /quad/control_effort (WrenchStamped) and /quad/thrust_cmd (JointState) with the stamp
of the odometry they answer. The law's parameters are ``<law>.*`` (defaults from
``msg_configs/controllers/<law>.yaml``); the setpoint is the ``reference.*`` parameters until a
/quad/reference message arrives. A passive law is never told of a fault. An active law
(``aftsmc``) reads /quad/fault_state too: at stamp t it is given the fault state of the newest
stamp <= t - detection_delay, and in lockstep (``wait_for_fault_state``) the node holds the
odometry of t until that fault state has arrived, so the loop stays deterministic.

Fallback (core.controllers.fallback): on the wall clock, when the newest odometry is older than
``fallback.stale_after`` seconds (from the second odometry on), the node publishes equal thrust
``fallback.thrust`` x m g / 4 on every rotor and says why. When the law raises or gives a
non-finite value for a finite state, it has failed: from that step on the node publishes the
fallback to the end of the run, as the in-process loop does, and says so once, in its log and
as an ERROR status on /diagnostics (which the recorder keeps in the bag's metadata).
"""

from __future__ import annotations

from collections import deque
import functools
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState

from quad_ftc_ros.core.controllers.fallback import (
    estimate_is_stale,
    FallbackParams,
    StaleInput,
)
from quad_ftc_ros.core.controllers.host import ControllerHost, LawError
from quad_ftc_ros.core.controllers.registry import (
    ControllerSpec,
    DEFAULT_LAW,
    default_params,
    law_factory,
)
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators.base import FaultEstimate, STUCK
from quad_ftc_ros.core.estimators.host import reported_fault
from quad_ftc_ros.core.estimators.registry import ORACLE
from quad_ftc_ros.core.params import from_mapping
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.base import QuadNode
from quad_ftc_ros.ros.nodes.gate import OutputGate
from quad_ftc_ros.ros.nodes.health import InputHealth
from quad_ftc_ros.ros.nodes.main import run_node
from quad_ftc_ros.ros.nodes.parameters import (
    declare,
    declare_dataclass,
    declared_values,
    nested,
    on_parameter_change,
)

SOURCE = 'node smc_controller parameters'


class ControllerNode(QuadNode):
    """A control law, the mixer (eq. 13) and the fallback policy as a node."""

    def __init__(self) -> None:
        super().__init__('smc_controller')
        self.vehicle = declare_dataclass(self, 'vehicle', VehicleParams(), read_only=True)
        self.law_name = declare(self, 'controller', DEFAULT_LAW, 'the control law: ftsmc, lqr, '
                                'aftsmc or an installed plug-in; its parameters are <law>.*',
                                read_only=True)
        spec = self.declare_law(self.law_name)
        self.reference = declare_dataclass(self, 'reference', Reference())
        rate = float(declare(self, 'control_rate', 200.0, 'control rate [Hz]', low=0.0,
                             read_only=True))
        fallback = declare_dataclass(self, 'fallback', FallbackParams(), read_only=True)
        self.wait_for_fault = bool(declare(
            self, 'wait_for_fault_state', True, 'lockstep: an active law answers the odometry '
            'of t only once the fault state of t - detection_delay (or, flown on a fault '
            'estimator, the estimate of t) has come', read_only=True))
        self.estimator = declare(self, 'estimator', ORACLE, 'where an active law learns of '
                                 'faults: oracle (/quad/fault_state, after its detection '
                                 'delay) or the name of the fault estimator on '
                                 '/quad/fault_estimate', read_only=True)
        self.stale_input = StaleInput(fallback)
        try:
            self.host = ControllerHost(spec, self.vehicle, control_rate=rate, fallback=fallback)
        except ConfigError as exc:
            raise ConfigError(SOURCE, exc.key, exc.reason) from None
        self.last_stamp: int | None = None
        self.law_failure: LawError | None = None      # once set, the fallback flies
        self.effort_pub = self.publisher('effort', WrenchStamped)
        self.diagnostics_pub = self.publisher('diagnostics', DiagnosticArray)
        self.thrust_pub = self.publisher('thrust_cmd', JointState)
        # One message per publisher, filled again every step.
        self.effort_msg = conversions.wrench_from_efforts([0.0] * 4, 0.0, 0)
        self.thrust_msg = conversions.joint_state_from_thrusts([0.0] * 4, 0)
        self.gate = OutputGate(self, {'effort': self.effort_pub, 'thrust_cmd': self.thrust_pub,
                                      'diagnostics': self.diagnostics_pub})
        self.odom_sub = self.subscription('state_delayed', Odometry,
                                          lambda data: self.gate.submit(self.on_odom, data),
                                          raw=True)
        self.reference_sub = self.subscription('reference', PoseStamped, self.on_reference)
        # An active law's fault reports: (stamp, k) in arrival order, and odometry held back
        # until the report it needs has come.
        self.faults: deque[tuple[int, np.ndarray]] = deque()
        self.held: deque[tuple[np.ndarray, int, bool]] = deque()   # state, stamp, stale
        self.estimate_stale = False        # the newest odometry's covariance said so
        self.estimated = self.estimator != ORACLE
        self.estimates: deque[tuple[int, np.ndarray, np.ndarray]] = deque()  # k_hat, codes
        self.stuck_thrusts: dict[int, np.ndarray] = {}      # stamp -> estimated stuck thrusts
        if self.host.active and self.estimated:
            self.fault_sub = self.subscription('fault_estimate', JointState, functools.partial(
                self.on_report, conversions.fault_estimate_from_message, self.estimates))
            self.stuck_sub = self.subscription('fault_stuck_thrust', JointState,
                                               self.on_stuck_thrust)
        elif self.host.active:
            self.fault_sub = self.subscription('fault_state', JointState, functools.partial(
                self.on_report, conversions.fault_state_from_message, self.faults))
        self.health = InputHealth(self, self.odom_sub.topic_name)
        if fallback.stale_after > 0.0:
            self.stale_timer = self.create_timer(self.host.period_ns / NS_PER_S,
                                                 self.check_stale,
                                                 clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'control law: {self.law_name}'
                               + (f' (active, fault state {self.host.detection_delay_ns / 1e6:g}'
                                  ' ms late)' if self.host.active else ''))
        on_parameter_change(self, self.change_parameters)   # after the last declaration

    def declare_law(self, name: str):
        """Declare ``<name>.*`` from the law's defaults; the validated ControllerSpec."""
        try:
            factory = law_factory(name)
        except ConfigError as exc:
            raise ConfigError(SOURCE, 'controller', f'{name!r}: {exc.reason}') from None
        defaults = from_mapping(factory.Params, default_params(name), SOURCE, name)
        params = from_mapping(factory.Params, declared_values(self, name, defaults), SOURCE, name)
        return ControllerSpec(name, params)

    def change_parameters(self, changes: dict) -> str | None:
        """Run-time ``reference.*`` and ``<law>.*`` changes; the rest is fixed."""
        law = self.law_name
        fixed = [name for name in changes if not name.startswith(('reference.', f'{law}.'))]
        if fixed:
            return f'{", ".join(fixed)}: fixed while the node runs (reference.* and ' \
                   f'{law}.* can change)'
        current = {name: p.value for name, p in self._parameters.items()}
        current.update(changes)
        reference = from_mapping(Reference, nested(current, 'reference'), SOURCE, 'reference')
        if any(name.startswith(f'{law}.') for name in changes):
            params = from_mapping(law_factory(law).Params, nested(current, law), SOURCE, law)
            retune = getattr(self.host.law, 'retune', None)
            if retune is None:
                return f'{law}.*: the {law} law takes no new parameters while it runs'
            try:
                retune(params)
            except Exception as exc:  # a plug-in's retune may raise anything
                return f'{law}: retune refused ({type(exc).__name__}: {exc})'
        self.reference = reference
        return None

    def check_stale(self) -> None:
        """Wall clock: publish the fallback while the newest odometry is too old."""
        if not self.stale_input.check(time.monotonic()):
            return
        if self.stale_input.started:
            self.get_logger().warn(
                f'stale input: no {self.odom_sub.topic_name} for more than '
                f'{self.stale_input.params.stale_after * 1e3:g} ms; publishing the fallback '
                f'thrust {self.host.fallback_thrusts[0]:.3f} N per rotor until it comes back')
        self.publish_fallback(self.get_clock().now().nanoseconds)

    def publish_fallback(self, stamp: int) -> None:
        """Equal thrust on every rotor, stamped ``stamp``."""
        output = self.host.fallback()
        self.publish_command(output.efforts, output.thrusts, stamp)

    def on_reference(self, msg: PoseStamped) -> None:
        """A new setpoint from the topic replaces the parameters'."""
        reference = self.convert(conversions.reference_from_pose, msg,
                                 self.reference_sub.topic_name)
        if reference is not None:
            self.reference = reference

    def on_report(self, parse, reports: deque, msg: JointState) -> None:
        """A fault report (/quad/fault_state: Delta's diagonal in ``position``, stuck thrusts in
        ``effort``) or estimate (/quad/fault_estimate: k_hat in ``position``, decisions in
        ``velocity``), ``parse``d into ``reports``; held odometry may now go."""
        report = self.convert(parse, msg, self.fault_sub.topic_name)
        if report is None:
            return
        reports.append(report)
        self.release_held()

    def release_held(self) -> None:
        """Answer the held odometry, oldest first, as far as its fault reports allow."""
        while self.held and self.control(*self.held[0]):
            self.held.popleft()

    def on_stuck_thrust(self, msg: JointState) -> None:
        """The estimated thrusts of the rotors declared stuck at a stamp; held odometry may
        now go."""
        report = self.convert(conversions.stuck_thrust_from_message, msg,
                              self.stuck_sub.topic_name)
        if report is None:
            return
        self.stuck_thrusts[report[0]] = report[1]
        self.release_held()

    def on_odom(self, data: bytes) -> None:
        """One control step for the measured state of this stamp."""
        decoded = self.odometry(data, self.odom_sub.topic_name)
        if decoded is None:
            return
        msg, state, stamp = decoded
        self.health.received(stamp)
        sigma = conversions.position_std_of_odometry(msg)
        stale = estimate_is_stale(self.host.fallback_params, sigma)
        if stale != self.estimate_stale:
            say = self.get_logger().warn if stale else self.get_logger().info
            say(f'at {stamp / NS_PER_S:.3f} s: {self.odom_sub.topic_name} position 1-sigma '
                f'{sigma:.3g} m '
                + (f'> {self.host.fallback_params.max_position_std:g} m: stale estimate, '
                   'publishing the fallback thrust' if stale else 'is usable again: control '
                   'resumes'))
            self.estimate_stale = stale
        if self.stale_input.arrived(time.monotonic()):
            self.get_logger().info(f'{self.odom_sub.topic_name} is back: control resumes')
        if self.last_stamp is not None and stamp <= self.last_stamp:
            self.get_logger().warn(f'{self.odom_sub.topic_name} stamped {stamp} ns ignored: '
                                   f'not after {self.last_stamp} ns', throttle_duration_sec=1.0)
            return
        self.last_stamp = stamp
        if self.held or not self.control(state, stamp, stale):
            self.held.append((state, stamp, stale))

    def fault_report(self, stamp: int) -> tuple[bool, tuple]:
        """(ready, (k, stuck)): the fault state an active law is given at ``stamp`` (an empty
        tuple for a passive law)."""
        if not self.host.active:
            return True, ()
        if self.estimated:
            return self.estimate_of(stamp)
        wanted = stamp - self.host.detection_delay_ns
        while len(self.faults) > 1 and self.faults[1][0] <= wanted:
            self.faults.popleft()
        known = self.faults and self.faults[0][0] <= wanted
        newest = self.faults[-1][0] if self.faults else None
        if self.wait_for_fault and wanted >= 0 and (newest is None or newest < wanted):
            return False, ()        # lockstep: the report of that stamp is still coming
        return True, self.faults[0][1:] if known else (np.ones(4), None)

    def estimate_of(self, stamp: int) -> tuple[bool, tuple]:
        """(ready, (k, stuck, decided)): an estimator's estimate of ``stamp`` as the active law
        is given it (core.estimators.host.reported_fault), with the stuck thrusts of its stamp
        where it declares a rotor stuck; in lockstep it waits for that stamp's, on the wall
        clock it takes the newest (and the newest stuck thrusts before it)."""
        while len(self.estimates) > 1 and self.estimates[1][0] <= stamp:
            self.estimates.popleft()
        known = self.estimates and (self.estimates[0][0] == stamp or not self.wait_for_fault)
        if not known:
            if self.wait_for_fault:
                return False, ()
            return True, (np.ones(4), None, np.zeros(4, dtype=bool))
        at, k_hat, decision = self.estimates[0]
        if np.any(decision == STUCK) and at not in self.stuck_thrusts and self.wait_for_fault:
            return False, ()
        known = sorted(s for s in self.stuck_thrusts if s <= at)
        for old in known[:-1] if known else ():     # the newest at or before it stays
            del self.stuck_thrusts[old]
        stuck = self.stuck_thrusts[known[-1]] if known else None
        return True, reported_fault(FaultEstimate(k_hat, None, decision, stuck))

    def control(self, state: np.ndarray, stamp: int, stale: bool = False) -> bool:
        """Answer the odometry of ``stamp``; False when its fault report has not come yet.
        A ``stale`` estimate steps the law (as the in-process loop does) but flies the
        fallback."""
        if self.law_failure is not None:
            self.publish_fallback(stamp)
            return True
        ready, fault = self.fault_report(stamp)
        if not ready:
            return False
        try:
            output = self.host.step(stamp, state, self.reference, *fault)
        except LawError as exc:
            self.fail(exc)
            self.publish_fallback(stamp)
            return True
        self.health.answered(stamp)
        if stale:
            self.publish_fallback(stamp)
            return True
        self.publish_command(output.efforts, output.thrusts, stamp)
        return True

    def fail(self, exc: LawError) -> None:
        """The law failed: say so once; the fallback flies from this step on."""
        self.law_failure = exc
        self.say_failure(exc, 'controller', 'law', 'the fallback thrust flies from now on')

    def publish_command(self, efforts, thrusts, stamp: int) -> None:
        """U1..U4 on the effort topic and F1..F4 on the thrust command topic."""
        self.effort_pub.publish(conversions.wrench_from_efforts(
            efforts, self.vehicle.arm_length, stamp, out=self.effort_msg))
        self.thrust_pub.publish(conversions.joint_state_from_thrusts(thrusts, stamp,
                                                                     out=self.thrust_msg))


def main(args=None) -> int:
    """Run the controller node."""
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
