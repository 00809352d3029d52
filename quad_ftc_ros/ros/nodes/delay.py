"""delay: divided state feedback, each state component of /quad/odom delayed by its own tau.
(With a state estimator, ``feedback: state_estimate``: its /quad/odom_est instead.)

Publishes /quad/odom_delayed with the stamp of the odometry it answers; the delays come from
``delay.<state>`` parameters (Table I by default) and act on header stamps: component i of the
answer to a sample stamped t is the newest sample stamped <= t - tau_i. With a real source the
stamps are its own, so the controller sees each component tau_i older than the newest
measurement, plus whatever latency the source and the transport add (the health line says
how much).

Before the delays, the ``sensors`` parameter (YAML text in the scenario syntax: noise, bias,
dropout) turns each sample into a measurement; the draws of the k-th sample received are those
of step k of ``seed`` (core.randomness), as in the in-process loop.
"""

from __future__ import annotations

from nav_msgs.msg import Odometry

from quad_ftc_ros.core.delays import StateDelayLine, TABLE_I
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import as_float
from quad_ftc_ros.core.randomness import MAX_SEED, StepDraws
from quad_ftc_ros.core.scenario import parse_sensors
from quad_ftc_ros.core.sensors import Sensors
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.nodes.base import QuadNode
from quad_ftc_ros.ros.nodes.gate import OutputGate
from quad_ftc_ros.ros.nodes.health import InputHealth
from quad_ftc_ros.ros.nodes.main import run_node
from quad_ftc_ros.ros.nodes.parameters import declare, on_parameter_change, yaml_parameter


def delay_value(name: str, value) -> float:
    """A delay parameter as seconds, or a ConfigError naming it."""
    seconds = as_float(value, 'node delay parameters', name)
    if seconds < 0.0:
        raise ConfigError('node delay parameters', name, f'must be >= 0 s, got {seconds!r}')
    return seconds


class DelayNode(QuadNode):
    """Twelve per-state delays between the plant (or a sensor) and the controller."""

    def __init__(self) -> None:
        super().__init__('delay')
        delays = [delay_value(f'delay.{name}', declare(
            self, f'delay.{name}', TABLE_I[name], f'delay tau of {name} in the feedback [s]',
            low=0.0)) for name in STATE_NAMES]
        self.line = StateDelayLine(delays)
        sensors = yaml_parameter(self, 'sensors', declare(
            self, 'sensors', '{}', 'measurement model before the delays, YAML in the scenario '
            'syntax: {noise: {x: 0.01}, bias: {z: 0.02}, dropout: 0.01} (SI units)',
            read_only=True), parse_sensors)
        seed = declare(self, 'seed', 0, 'seed of the sensor noise and dropout', low=0,
                       high=MAX_SEED, read_only=True)
        self.sensors = Sensors.of(sensors) if sensors.enabled else None
        self.draws = StepDraws(seed)
        self.samples = 0                          # the step k of the next sample
        self.pub = self.publisher('state_delayed', Odometry)
        self.delayed_msg = Odometry()             # filled again every step
        self.gate = OutputGate(self, {'state_delayed': self.pub})
        feedback = declare(self, 'feedback', 'state_in', 'the role it delays: state_in (the '
                           'state, /quad/odom) or state_estimate (a state estimator\'s, '
                           '/quad/odom_est)', read_only=True)
        if feedback not in ('state_in', 'state_estimate'):
            raise ConfigError('node delay parameters', 'feedback', f'expected state_in or '
                              f'state_estimate, got {feedback!r}')
        self.sub = self.subscription(feedback, Odometry,
                                     lambda data: self.gate.submit(self.on_odom, data), raw=True)
        self.health = InputHealth(self, self.sub.topic_name)
        table = ', '.join(f'{n}={d:g}' for n, d in zip(STATE_NAMES, delays) if d)
        self.get_logger().info(f'delays [s]: {table or "none"}; sensors: '
                               f'{"model, seed " + str(seed) if self.sensors else "perfect"}')
        on_parameter_change(self, self.change_delays)   # after the last declaration

    def change_delays(self, changes: dict) -> str | None:
        """Run-time ``delay.<state>`` changes: checked, then applied from the next sample."""
        delays = dict(zip(STATE_NAMES, self.line.delays_s))
        for name, value in changes.items():
            state = name.removeprefix('delay.')
            if state not in delays or name == state:
                return f'{name}: only delay.<state> can change while the node runs'
            delays[state] = delay_value(name, value)
        self.line.set_delays([delays[name] for name in STATE_NAMES])
        return None

    def on_odom(self, data: bytes) -> None:
        """Push the sample, release the delayed state at its stamp."""
        decoded = self.odometry(data, self.sub.topic_name)
        if decoded is None:
            return
        msg, state, stamp = decoded
        self.health.received(stamp)
        if self.line.newest_stamp is not None and stamp < self.line.newest_stamp:
            self.get_logger().warn(f'{self.sub.topic_name} rejected: stamp {stamp} ns is older '
                                   f'than the last sample {self.line.newest_stamp} ns',
                                   throttle_duration_sec=1.0)
            return
        if self.sensors is not None:
            state = self.sensors.measure(self.draws(self.samples), state)
        self.samples += 1
        self.line.push(stamp, state)
        delayed = conversions.odometry_from_state(self.line.release(stamp), stamp,
                                                  out=self.delayed_msg)
        delayed.header.frame_id, delayed.child_frame_id = msg.header.frame_id, msg.child_frame_id
        # an estimate's covariance (the newest's) goes on: the controller falls back on it
        delayed.pose.covariance, delayed.twist.covariance = (msg.pose.covariance,
                                                             msg.twist.covariance)
        self.health.answered(stamp)
        self.pub.publish(delayed)


def main(args=None) -> int:
    """Run the delay node."""
    return run_node(DelayNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
