"""plant: integrates the quadrotor and publishes /clock and /quad/odom.

Lockstep (default): publish the state of t_k, wait for /quad/thrust_applied stamped t_k,
integrate [t_k, t_k+1], repeat; a missing command ends the run after ``step_timeout``.
Real time (``realtime: true``): integrate on a wall-clock timer with the latest applied thrust,
from the first command that answers the first state (then every node of the loop is heard);
the states are stamped on the period grid from the first state's wall-clock stamp.
Every ``markers_every``-th step it also publishes /quad/markers (visualization_msgs/MarkerArray
in ``world``, stamped t_k): the vehicle at t_k with its rotors coloured by the thrust they
produce over [t_k, t_k+1], and the reference (the ``reference.*`` parameters, or the newest
/quad/reference), for Foxglove's 3D panel.

With a ``disturbance`` (YAML text in the scenario syntax: constant force and gusts in world) the
force of each step, drawn from step k of ``seed`` as in the in-process loop, acts over
[t_k, t_k+1] and is published on /quad/disturbance stamped t_k.

With a ``sensor_suite`` (YAML text: the scenario's ``sensors.imu``, ``sensors.mocap`` and
``sensors.faults``; core.sensor_suite) each step also publishes, after /quad/odom, the IMU
samples of the period just integrated on /imu, the mocap poses due at t_k on /mocap/pose, and
last the announcement /quad/sensors_sent (how many of each it published in the step), by which
a state estimator knows that the step's input is complete.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from visualization_msgs.msg import MarkerArray

from quad_ftc_ros.core.disturbance import Wind
from quad_ftc_ros.core.errors import EXIT_FAILED, EXIT_OK
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.randomness import MAX_SEED, StepDraws
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import parse_disturbance
from quad_ftc_ros.core.sensor_suite import parse_suite, SensorSuite
from quad_ftc_ros.core.timebase import ns_to_seconds, period_ns
from quad_ftc_ros.core.vehicle import rotor_positions, RotorParams, VehicleParams
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.base import QuadNode
from quad_ftc_ros.ros.nodes.gate import OutputGate
from quad_ftc_ros.ros.nodes.main import run_node
from quad_ftc_ros.ros.nodes.parameters import (
    declare,
    declare_dataclass,
    declare_state_vector,
    on_parameter_change,
    refuse_all,
    yaml_parameter,
)


class PlantNode(QuadNode):
    """The simulated vehicle as a node."""

    def __init__(self) -> None:
        super().__init__('plant')
        # The simulated vehicle is fixed once the node runs: read-only for ros2 param set.
        vehicle = declare_dataclass(self, 'vehicle', VehicleParams(), read_only=True)
        rotor = declare_dataclass(self, 'rotor', RotorParams(), read_only=True)
        substeps = declare(self, 'substeps', 5, 'RK4 steps per control period', low=1,
                           read_only=True)
        self.duration = float(declare(self, 'duration', 20.0, 'simulated time of the run [s]',
                                      low=0.0, read_only=True))
        rate = float(declare(self, 'control_rate', 200.0, 'control rate: one state per period '
                             '[Hz]', low=0.0, read_only=True))
        self.realtime = bool(declare(self, 'realtime', False, 'integrate on a wall-clock timer '
                                     'instead of lockstep', read_only=True))
        self.step_timeout = float(declare(
            self, 'step_timeout', 5.0, 'lockstep watchdog: longest wait for one step\'s '
            'applied thrust [s]', low=0.0, read_only=True))
        self.startup_timeout = float(declare(
            self, 'startup_timeout', 30.0, 'longest wait for the loop to close at start [s]',
            low=0.0, read_only=True))
        initial = declare_state_vector(self, 'initial_state', np.zeros(12), 'initial state, the '
                                       'paper\'s 12 states in order (SI units)', read_only=True)
        self.markers_every = int(declare(
            self, 'markers_every', 10, 'publish the vehicle markers every N-th step (0: never)',
            low=0, read_only=True))
        self.reference = declare_dataclass(self, 'reference', Reference(), read_only=True)
        disturbance = yaml_parameter(self, 'disturbance', declare(
            self, 'disturbance', '{}', 'external force in world, YAML in the scenario syntax: '
            '{force: [fx, fy, fz], gust: {std: [sx, sy, sz], tau: T}} (N, s)', read_only=True),
            parse_disturbance)
        seed = declare(self, 'seed', 0, 'seed of the gusts and the sensor suite', low=0,
                       high=MAX_SEED, read_only=True)
        suite = yaml_parameter(self, 'sensor_suite', declare(
            self, 'sensor_suite', '{}', 'simulated rig sensors, YAML in the scenario syntax of '
            'sensors.imu, sensors.mocap, sensors.faults (Hz, s, SI units)', read_only=True),
            lambda value, source: parse_suite(value or {}, source, control_rate=rate,
                                              substeps=substeps))
        self.plant = Plant(vehicle, rotor, substeps=substeps, initial_state=np.array(initial))
        self.period_ns = period_ns(rate)
        self.wind = (Wind.of(disturbance, ns_to_seconds(self.period_ns))
                     if disturbance.enabled else None)
        self.draws = StepDraws(seed)
        self.suite = (SensorSuite(suite, seed=seed, control_rate=rate, gravity=vehicle.gravity)
                      if suite.enabled else None)
        self.force = None                         # of the current step; None: no disturbance
        self.steps = int(round(self.duration * rate))
        self.step = 0
        self.thrusts = np.full(4, vehicle.hover_thrust)
        self.max_thrust = vehicle.max_thrust
        self.clipped = 0

        self.odom_pub = self.publisher('state_in', Odometry)
        self.clock_pub = self.publisher('clock', Clock)
        self.markers_pub = self.publisher('markers', MarkerArray)
        outputs = {'state_in': self.odom_pub, 'clock': self.clock_pub, 'markers': self.markers_pub}
        if self.wind is not None:
            outputs['disturbance'] = self.disturbance_pub = self.publisher('disturbance',
                                                                           WrenchStamped)
        if self.suite is not None:
            outputs['imu'] = self.imu_pub = self.publisher('imu', Imu)
            outputs['mocap'] = self.mocap_pub = self.publisher('mocap', PoseStamped)
            outputs['sensors_sent'] = self.sent_pub = self.publisher('sensors_sent', JointState)
        # One message per publisher, filled again every step.
        self.odom_msg, self.clock_msg = conversions.odometry_from_state(initial, 0), Clock()
        self.disturbance_msg = conversions.wrench_from_force((0.0, 0.0, 0.0), 0)
        self.markers_cdr = conversions.MarkersCdr(rotor_positions(vehicle))
        self.thrust_sub = self.subscription('thrust_applied', JointState, self.on_thrust)
        self.reference_sub = self.subscription('reference', PoseStamped, self.on_reference)
        self.gate = OutputGate(self, outputs)
        on_parameter_change(self, refuse_all('plant'))   # after the last declaration
        self.waiting_since = time.monotonic()
        self.started = False
        self.wall_start = 0.0
        self.first_stamp: int | None = None     # real time: the first state's, once sent
        self.answered = False                   # real time: a command came since then
        if self.realtime:
            self.timer = self.create_timer(ns_to_seconds(self.period_ns), self.on_tick)
        else:
            self.timer = self.create_timer(0.01, self.on_watchdog)
        self.get_logger().info(
            f'{"real-time" if self.realtime else "lockstep"} plant: {self.steps} steps of '
            f'{self.period_ns / 1e6:g} ms')

    @property
    def stamp_ns(self) -> int:
        """Stamp of the current step, t_k = k * period [ns]."""
        return self.step * self.period_ns

    def publish_state(self, stamp_ns: int) -> None:
        """Publish /clock, then /quad/odom for the current state, then the disturbance that
        will act over this step (it is known ahead: a held force)."""
        if not self.realtime:
            self.clock_pub.publish(conversions.clock_message(stamp_ns, out=self.clock_msg))
        self.odom_pub.publish(conversions.odometry_from_state(self.plant.state, stamp_ns,
                                                              out=self.odom_msg))
        if self.wind is not None:
            self.force = self.wind.force(self.draws(self.step))
            self.disturbance_pub.publish(conversions.wrench_from_force(
                self.force, stamp_ns, out=self.disturbance_msg))
        if self.suite is not None:
            self.publish_sensors(stamp_ns)
        self.waiting_since = time.monotonic()

    def publish_sensors(self, stamp_ns: int) -> None:
        """The suite's samples of this step, then their announcement (lockstep: stamped on
        the grid; on the wall clock, shifted by the first state's stamp)."""
        delivered = self.suite.deliver(self.step, self.plant.state, self.plant.sampled)
        shift = stamp_ns - self.stamp_ns
        for sample in delivered.imu:
            self.imu_pub.publish(conversions.imu_message(
                sample._replace(stamp_ns=sample.stamp_ns + shift)))
        for sample in delivered.mocap:
            self.mocap_pub.publish(conversions.pose_message(
                sample._replace(stamp_ns=sample.stamp_ns + shift)))
        self.sent_pub.publish(conversions.sensors_sent_message(
            stamp_ns, len(delivered.imu), len(delivered.mocap)))

    def loop_is_closed(self) -> bool:
        """Whether the readers listen and a command publisher is there; a loop never closed
        ends the run after ``startup_timeout``."""
        if self.gate.is_open() and self.thrust_sub.get_publisher_count() > 0:
            return True
        if time.monotonic() - self.waiting_since > self.startup_timeout:
            self.finish(EXIT_FAILED, f'startup: {self.missing_peers()} after '
                        f'{self.startup_timeout:g} s')
        return False

    def on_watchdog(self) -> None:
        """Lockstep: start once the loop is closed; end the run if a command never comes."""
        if not self.started:
            if self.loop_is_closed():
                self.started = True
                self.wall_start = time.monotonic()
                self.publish_state(self.stamp_ns)
            return
        # The first step's answer may wait for the other nodes' readers to be discovered
        # (each node holds its output until then): it has the startup's time.
        limit = self.startup_timeout if self.step == 0 else self.step_timeout
        if time.monotonic() - self.waiting_since > limit:
            self.finish(EXIT_FAILED, f'watchdog: no {self.thrust_sub.topic_name} stamped '
                        f'{ns_to_seconds(self.stamp_ns):.3f} s within {limit:g} s')

    def missing_peers(self) -> str:
        """What the lockstep start still waits for, in words."""
        missing = [f'{self.odom_pub.topic_name} has {self.odom_pub.get_subscription_count()} '
                   f'of {self.gate.required["state_in"][1]} subscribers'
                   if not self.gate.is_open() else '']
        if self.thrust_sub.get_publisher_count() == 0:
            missing.append(f'{self.thrust_sub.topic_name} has no publisher')
        return '; '.join(m for m in missing if m)

    def publish_markers(self, stamp_ns: int, thrusts: np.ndarray) -> None:
        """The vehicle markers, every ``markers_every``-th step."""
        if self.markers_every and self.step % self.markers_every == 0:
            self.markers_pub.publish(self.markers_cdr.fill(
                self.plant.state, thrusts, self.max_thrust, self.reference, stamp_ns))

    def on_reference(self, msg: PoseStamped) -> None:
        """A new setpoint for the reference marker."""
        reference = self.convert(conversions.reference_from_pose, msg,
                                 self.reference_sub.topic_name)
        if reference is not None:
            self.reference = reference

    def on_thrust(self, msg: JointState) -> None:
        """Take the applied thrusts; in lockstep, step when they are for the current t_k."""
        thrusts = self.convert(conversions.thrusts_from_joint_state, msg,
                               self.thrust_sub.topic_name)
        if thrusts is None:
            return
        if np.any(thrusts < 0.0) or np.any(thrusts > self.max_thrust):
            self.clipped += 1
            self.get_logger().warn(f'{self.thrust_sub.topic_name} effort outside '
                                   f'[0, {self.max_thrust:g}] N clipped ({self.clipped} so far)',
                                   throttle_duration_sec=1.0)
        if self.realtime:
            self.thrusts = thrusts
            self.answered = True
            return
        stamp = conversions.ns_from_time(msg.header.stamp)
        if not self.started or stamp != self.stamp_ns or self.exit_status is not None:
            self.get_logger().warn(f'{self.thrust_sub.topic_name} stamped {stamp} ns ignored: '
                                   f'waiting for {self.stamp_ns} ns', throttle_duration_sec=1.0)
            return
        self.publish_markers(stamp, thrusts)
        self.integrate(thrusts)
        if self.step >= self.steps:
            self.report_done()
            return
        self.publish_state(self.stamp_ns)

    def on_tick(self) -> None:
        """Real time: one period with the latest applied thrust. The first state waits for a
        command (each node holds its output until its own readers are discovered, which can
        take seconds: a clock started before would run the loop open, and end it before the
        last node has heard it)."""
        if not self.started:
            if self.first_stamp is None:
                if self.loop_is_closed():
                    self.first_stamp = self.get_clock().now().nanoseconds
                    self.answered = False
                    self.publish_state(self.first_stamp)
            elif not self.answered:
                if time.monotonic() - self.waiting_since > self.startup_timeout:
                    self.finish(EXIT_FAILED, f'startup: no {self.thrust_sub.topic_name} '
                                f'within {self.startup_timeout:g} s of the first state')
            else:
                self.started = True
                self.wall_start = time.monotonic()
                self.publish_markers(self.first_stamp, self.thrusts)
                self.integrate(self.thrusts)
            return
        if self.step >= self.steps:
            self.report_done()
            return
        # on the grid of the first stamp: a slow first answer shifts the run, not one step
        stamp = self.first_stamp + self.step * self.period_ns
        self.publish_state(stamp)
        self.publish_markers(stamp, self.thrusts)
        self.integrate(self.thrusts)

    def integrate(self, thrusts: np.ndarray) -> None:
        """One period under the thrusts and this step's disturbance force."""
        self.plant.step(thrusts, ns_to_seconds(self.period_ns), self.force,
                        samples=0 if self.suite is None else self.suite.imu_samples_per_step)
        self.step += 1

    def report_done(self) -> None:
        wall = time.monotonic() - self.wall_start
        self.finish(EXIT_OK, f'done: {self.steps} steps, {self.duration:g} s simulated in '
                    f'{wall:.2f} s wall (real-time factor {self.duration / max(wall, 1e-9):.1f}); '
                    f'{self.rejected} commands rejected, {self.clipped} clipped')


def main(args=None) -> int:
    """Run the plant node."""
    return run_node(PlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
