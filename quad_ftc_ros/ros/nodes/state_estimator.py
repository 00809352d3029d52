"""state_estimator: the rig's sensors to the controller's feedback. Hosts any state estimator
(``state_estimator`` parameter, the built-in ``ekf`` or a plug-in; core.state_estimators) on
/imu and /mocap/pose, nothing else, and publishes /quad/odom_est (nav_msgs/Odometry as
/quad/odom, its covariance the estimate's) for the delay node.

Lockstep (``announced``): the plant says after each step's samples how many it published
(/quad/sensors_sent, stamped t_k); the node answers t_k once it has received that many since
the step before (DDS orders messages within a topic, not across topics; a dropped sample is
never published, so it is never counted), with every sample of the step in stamp order: the
estimate is the in-process loop's to the last bit. On the wall clock without announcements
(a rig) a steady timer at the control rate feeds what has come and stamps the estimate with the
newest IMU sample's time, the time it describes; when no IMU sample has come for
``wall_imu_timeout`` seconds of the wall clock (the estimator's own ``imu_timeout`` counts
stamp time) it publishes nothing (the controller's stale-input fallback takes over) and says
``imu_lost``. A sample that cannot be used (a NaN, a non-unit quaternion, a pose in another
frame) is counted, refused (a throttled log line naming the topic and field, and the warning
``imu_invalid`` or ``mocap_invalid`` for the step), and not given to the estimator.

Sensor warnings (``mocap_lost``, ``mocap_frozen``, ...) are logged when they begin and end and
said on /diagnostics (one status, WARN while any is raised) on every change and every 1 s of
stamp time. An estimator that raises has failed: its last good estimate holds to the end of
the run, said once (log and an ERROR status), and the run ends with exit 1.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import Imu, JointState

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.state_estimators.host import StateEstimatorError, StateEstimatorHost
from quad_ftc_ros.core.state_estimators.registry import STATE_ESTIMATORS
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

SOURCE = 'node state_estimator parameters'


class StateEstimatorNode(HostedEstimatorNode):
    """A state estimator between the rig's sensors and the delay node."""

    failure_error = StateEstimatorError
    failure_names = ('state estimator', 'state_estimator')

    def __init__(self) -> None:
        super().__init__('state_estimator')
        vehicle = declare_dataclass(self, 'vehicle', VehicleParams(), read_only=True)
        name = declare(self, 'state_estimator', 'ekf', 'the state estimator: ekf or an '
                       'installed plug-in; its parameters are <state_estimator>.*',
                       read_only=True)
        spec = declare_plugin(self, STATE_ESTIMATORS, name, SOURCE, 'state_estimator')
        rate = float(declare(self, 'control_rate', 200.0, 'control rate: one estimate per '
                             'period [Hz]', low=0.0, read_only=True))
        initial = declare(self, 'initial_state', [0.0] * 12, 'prior: the paper\'s 12 states in '
                          'order (SI units)', read_only=True)
        self.announced = bool(declare(
            self, 'announced', True, 'the plant announces each step\'s samples on '
            '/quad/sensors_sent (lockstep); false: a timer at the control rate (a rig)',
            read_only=True))
        if len(initial) != len(STATE_NAMES):
            raise ConfigError(SOURCE, 'initial_state', f'expected {len(STATE_NAMES)} values, '
                              f'got {len(initial)}')
        try:
            self.host = StateEstimatorHost(spec, vehicle, control_rate=rate,
                                           initial_state=np.array(initial, dtype=float))
        except ConfigError as exc:
            raise ConfigError(SOURCE, exc.key, exc.reason) from None
        self.period_ns = period_ns(rate)
        # What came and was not given to the estimator yet, in arrival order (DDS keeps it
        # within a topic): a sample, or None for one refused (it still counts).
        self.imu: list = []
        self.mocap: list = []
        self.steps: list[tuple[int, int, int]] = []   # announcements not answered yet
        self.warnings: tuple[str, ...] = ()
        self.wall_imu_timeout = float(declare(
            self, 'wall_imu_timeout', 0.05, 'without announcements: no IMU sample for this '
            'long on the wall clock says imu_lost and publishes nothing [s]', low=0.0,
            read_only=True))
        self.last_imu_at: float | None = None      # [s] monotonic
        self.cadence = Cadence()                          # of /diagnostics
        self.pub = self.publisher('state_estimate', Odometry)
        self.diagnostics_pub = self.publisher('diagnostics', DiagnosticArray)
        self.estimate_msg = Odometry(child_frame_id=conversions.BODY_FRAME)
        self.estimate_msg.header.frame_id = conversions.WORLD_FRAME
        self.gate = OutputGate(self, {'state_estimate': self.pub,
                                      'diagnostics': self.diagnostics_pub})
        self.imu_sub = self.subscription('imu', Imu,
                                         lambda msg: self.gate.submit(self.on_imu, msg))
        self.mocap_sub = self.subscription('mocap', PoseStamped,
                                           lambda msg: self.gate.submit(self.on_mocap, msg))
        self.sent_sub = self.subscription('sensors_sent', JointState,
                                          lambda msg: self.gate.submit(self.on_sent, msg))
        self.health = InputHealth(self, self.imu_sub.topic_name)
        self.pace = StepPace(self, f'state estimator {name!r}', self.period_ns,
                             wall_clock=self.health.period > 0.0)
        if not self.announced:
            self.timer = self.create_timer(self.period_ns / NS_PER_S, self.on_tick,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'state estimator: {name} '
                               f'({"announced steps" if self.announced else "timer"})')
        on_parameter_change(self, refuse_all('state estimator'))

    def on_imu(self, msg: Imu) -> None:
        sample = self.convert(conversions.imu_sample_from_message, msg,
                              self.imu_sub.topic_name)
        self.last_imu_at = time.monotonic()
        if sample is not None:
            self.health.received(sample.stamp_ns)
        self.imu.append(sample)
        self.answer_steps()

    def on_mocap(self, msg: PoseStamped) -> None:
        self.mocap.append(self.convert(conversions.mocap_sample_from_message, msg,
                                       self.mocap_sub.topic_name))
        self.answer_steps()

    def on_sent(self, msg: JointState) -> None:
        sent = self.convert(conversions.sensors_sent_from_message, msg,
                            self.sent_sub.topic_name)
        if sent is not None and self.announced:
            self.steps.append(sent)
            self.answer_steps()

    def answer_steps(self) -> None:
        """Answer each announced step whose samples have all come, oldest first, with its own
        samples: the first that many of each topic (on the wall clock the next step's may
        have come already)."""
        while self.steps:
            stamp, imu, mocap = self.steps[0]
            if len(self.imu) < imu or len(self.mocap) < mocap:
                return
            self.steps.pop(0)
            self.estimate(stamp, imu, mocap)

    def on_tick(self) -> None:
        """Wall clock: one estimate from what has come, stamped with the newest IMU time."""
        samples = [s for s in self.imu if s is not None]
        if not samples:
            if (self.last_imu_at is not None and 'imu_lost' not in self.warnings
                    and time.monotonic() - self.last_imu_at > self.wall_imu_timeout):
                self.say_warnings(self.get_clock().now().nanoseconds,
                                  tuple(sorted({*self.warnings, 'imu_lost'})))
            return
        self.estimate(max(s.stamp_ns for s in samples), len(self.imu), len(self.mocap))

    def estimate(self, stamp: int, imu_count: int, mocap_count: int) -> None:
        """Give the estimator the first ``imu_count`` and ``mocap_count`` messages held (the
        usable ones, in stamp order), publish its estimate of ``stamp``."""
        taken = {'imu': self.imu[:imu_count], 'mocap': self.mocap[:mocap_count]}
        del self.imu[:imu_count], self.mocap[:mocap_count]
        imu, mocap = (sorted((s for s in taken[name] if s is not None),
                             key=lambda s: s.stamp_ns) for name in ('imu', 'mocap'))
        refused = {f'{name}_invalid' for name, entries in taken.items() if None in entries}
        estimate = self.step_host(stamp, imu, mocap)
        self.pub.publish(conversions.odometry_from_estimate(estimate.state, estimate.std, stamp,
                                                            out=self.estimate_msg))
        self.say_warnings(stamp, tuple(sorted({*estimate.warnings, *refused})))

    def say_warnings(self, stamp: int, warnings: tuple[str, ...]) -> None:
        """Log the warnings that begin and end; /diagnostics on a change and every 1 s."""
        changed = warnings != self.warnings
        if changed:
            began = [w for w in warnings if w not in self.warnings]
            ended = [w for w in self.warnings if w not in warnings]
            if began:
                self.get_logger().warn(f'at {stamp / NS_PER_S:.3f} s: sensor warning: '
                                       f'{", ".join(began)}')
            if ended:
                self.get_logger().info(f'at {stamp / NS_PER_S:.3f} s: sensor warning over: '
                                       f'{", ".join(ended)}')
            self.warnings = warnings
        if self.cadence.due(warnings, stamp)[0]:
            self.diagnostics_pub.publish(self.warnings_message(stamp))
            self.cadence.said(warnings, stamp)

    def warnings_message(self, stamp: int) -> DiagnosticArray:
        array = DiagnosticArray()
        array.header.stamp = conversions.time_from_ns(stamp)
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.warnings else DiagnosticStatus.OK,
            name=f'{self.get_name()}: sensors', hardware_id='quad',
            message=', '.join(self.warnings) or 'OK',
            values=[KeyValue(key=w, value='raised') for w in self.warnings])
        array.status = [status]
        return array


def main(args=None) -> int:
    """Run the state estimator node."""
    return run_node(StateEstimatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
