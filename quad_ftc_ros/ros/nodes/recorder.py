"""recorder: writes topics, as their serialized bytes went over DDS, into a rosbag2 MCAP bag.

Like ``ros2 bag record``: raw subscriptions (with each topic's QoS from the topic map), one
connection per topic with its full message definition. ``roles`` picks the topics of the map to
record. Log time is the message's header stamp (``log_time: stamp``, the lockstep default: sim
time) or the receive time (``log_time: receive``). With ``expected_messages`` > 0 the recorder
closes the bag and exits by itself once every topic of ``expected_roles`` has that many
messages stamped at the state's stamps (bags.tally: not the wall-clock fallback's); with
``stop_after`` > 0, that many seconds after the first state (no plant); SIGINT or SIGTERM
close it at any time. A chunk is flushed to disk every FLUSH_PERIOD seconds, so a killed
recorder leaves a file that ``bags.recover`` can rebuild.
``metadata_json`` (an object) is stored in the bag's custom_data as ``quad_ftc_ros.<key>``, so
a bag says what produced it. With ``live_port`` > 0 every recorded message is also served, as
it is written, on a Foxglove WebSocket server at 127.0.0.1 (nodes.live).
"""

from __future__ import annotations

import errno
import json
from pathlib import Path
import time

from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.bags.messages import (
    DIAGNOSTICS_TYPE,
    failure_messages,
    header_stamp_ns,
    STAMPED_TYPES,
)
from quad_ftc_ros.bags.recover import SIDECAR
from quad_ftc_ros.bags.tally import StepTally
from quad_ftc_ros.core.errors import ConfigError, EXIT_FAILED, EXIT_OK
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.conversions import message_class
from quad_ftc_ros.ros.graph import ROLE_TYPES
from quad_ftc_ros.ros.nodes.base import QuadNode
from quad_ftc_ros.ros.nodes.live import LiveView
from quad_ftc_ros.ros.nodes.main import run_node
from quad_ftc_ros.ros.nodes.parameters import declare, on_parameter_change, refuse_all
from quad_ftc_ros.ros.qos import qos_profile

FLUSH_PERIOD = 0.5   # [s] wall time between chunk flushes: the most a SIGKILL can lose


def bag_qos(profile: QoSProfile) -> Qos:
    """rosbags' description of an rclpy QoS profile, for the bag's offered_qos_profiles."""
    return Qos(history=QosHistory(profile.history.value), depth=profile.depth,
               reliability=QosReliability(profile.reliability.value),
               durability=QosDurability(profile.durability.value), deadline=QosTime(0, 0),
               lifespan=QosTime(0, 0), liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=QosTime(0, 0), avoid_ros_namespace_conventions=False)


class RecorderNode(QuadNode):
    """Records the topics of some roles of its topic map to one MCAP bag."""

    def __init__(self) -> None:
        super().__init__('recorder')
        # Every recorder parameter is fixed once the bag is open: read-only for ros2 param set.
        self.bag_path = declare(self, 'bag_path', '', 'rosbag2 folder to create (must not '
                                'exist)', read_only=True)
        roles = list(declare(self, 'roles', list(graph.node(graph.RECORDER).inputs),
                             'topic roles of the map to record', read_only=True))
        self.expected = int(declare(self, 'expected_messages', 0, 'close the bag once every '
                                    'expected role has this many messages (0: never)', low=0,
                                    read_only=True))
        expected_roles = list(declare(self, 'expected_roles', [''], 'roles counted for '
                                      'expected_messages (empty: all recorded)',
                                      read_only=True))
        self.stop_after = float(declare(self, 'stop_after', 0.0, 'close the bag this long '
                                        'after the first state (no plant); 0 = off [s]',
                                        low=0.0, read_only=True))
        self.first_role = declare(self, 'first_role', 'state_in', 'without a plant: the role '
                                  'whose first message starts the recording (state_in, or imu '
                                  'for a rig\'s sensors)', read_only=True)
        self.first_state_timeout = float(declare(
            self, 'first_state_timeout', 0.0, 'give up when no state came within this; 0 = '
            'wait [s]', low=0.0, read_only=True))
        self.started_at = time.monotonic()
        log_time = declare(self, 'log_time', 'stamp', "log time of each message: 'stamp' (its "
                           "header stamp) or 'receive' (wall clock)", read_only=True)
        compression = declare(self, 'compression', 'none', "MCAP chunk compression: 'none' or "
                              "'zstd'", read_only=True)
        metadata_json = declare(self, 'metadata_json', '{}', 'a JSON object stored in the bag '
                                'as custom data quad_ftc_ros.<key>', read_only=True)
        live_port = int(declare(self, 'live_port', 0, 'serve every recorded message on a '
                                'Foxglove WebSocket server at 127.0.0.1 on this port (0: '
                                'off)', low=0, high=65535, read_only=True))
        source = 'node recorder parameters'
        try:
            metadata = json.loads(metadata_json)
        except json.JSONDecodeError:
            raise ConfigError(source, 'metadata_json', 'not valid JSON') from None
        if not isinstance(metadata, dict):
            raise ConfigError(source, 'metadata_json', 'expected a JSON object')
        if not self.bag_path:
            raise ConfigError(source, 'bag_path', 'must name the bag folder to create')
        unknown = [r for r in roles + [e for e in expected_roles if e] if r not in ROLE_TYPES]
        if unknown:
            raise ConfigError(source, 'roles', f'unknown role {unknown[0]!r} (expected '
                              f'{", ".join(ROLE_TYPES)})')
        if log_time not in ('stamp', 'receive'):
            raise ConfigError(source, 'log_time',
                              f"must be 'stamp' or 'receive', got {log_time!r}")
        if compression not in ('none', 'zstd'):
            raise ConfigError(source, 'compression', f"must be 'none' or 'zstd', "
                              f'got {compression!r}')
        specs = {role: self.topic_map[role] for role in roles}
        classes = {role: message_class(spec.type) for role, spec in specs.items()}
        self.use_stamp = log_time == 'stamp'
        self.writer = Writer(self.bag_path, version=9, storage_plugin=StoragePlugin.MCAP)
        if compression == 'zstd':
            self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.writer.open()
        self.at_exit.append(self.close)     # before the middleware's teardown, which may stall
        for key, value in metadata.items():
            self.writer.set_custom_data(f'quad_ftc_ros.{key}', json.dumps(value, sort_keys=True))
        # If this process is killed, metadata.yaml is never written: keep what recovery needs.
        (Path(self.bag_path) / SIDECAR).write_text(json.dumps(metadata, sort_keys=True))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.flush_timer = self.create_timer(FLUSH_PERIOD, self.flush_chunk, clock=steady)
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self.received: dict[str, int] = {}
        self.written: dict[str, int] = {}
        self.expected_topics = [specs[r].name if r in specs else self.topic_map.name(r)
                                for r in expected_roles if r] or [s.name for s in specs.values()]
        # by step stamp: the wall clock's fallback messages between the steps do not count
        self.tally = (StepTally(self.topic_map.name(self.first_role), self.expected_topics)
                      if self.expected else None)
        self.first_input_at: float | None = None
        self.write_error: str | None = None       # once set, nothing more is written
        self.flushed = 0        # messages in the chunks on the disk at the last flush
        self.subscriptions_by_topic = {}
        self.typestore = typestore
        self.failures: list[str] = []     # the plug-in failures /diagnostics reported
        self.live = None if live_port == 0 else LiveView(live_port, 'quad_ftc_ros', source)
        for role, spec in specs.items():
            profile = qos_profile(spec.qos)
            connection = self.writer.add_connection(
                spec.name, spec.type, typestore=typestore, offered_qos_profiles=[bag_qos(profile)])
            self.received[spec.name] = self.written[spec.name] = 0
            serve = (None if self.live is None else
                     self.live.channel(spec.name, spec.type, connection.msgdef.data))
            self.subscriptions_by_topic[spec.name] = self.create_subscription(
                classes[role], spec.name,
                self._callback(spec.name, connection, spec.type, role == self.first_role,
                               role == 'diagnostics', serve),
                profile, raw=True)
        if self.stop_after > 0.0:
            self.stop_timer = self.create_timer(0.05, self.check_stop_after, clock=steady)
        on_parameter_change(self, refuse_all('recorder'))
        self.get_logger().info(f'recording {len(specs)} topics to {self.bag_path}')
        if self.live is not None:
            self.live.start()
            self.get_logger().info(f'live view: {self.live.url} (Foxglove: Open connection)')

    def check_stop_after(self) -> None:
        """Without a plant nothing ends the run: stop ``stop_after`` s after the first state."""
        if self.first_input_at is not None and \
                time.monotonic() - self.first_input_at >= self.stop_after:
            self.finish(EXIT_OK, f'{self.stop_after:g} s recorded since the first state')
        elif (self.first_input_at is None and self.first_state_timeout > 0.0
              and time.monotonic() - self.started_at > self.first_state_timeout):
            first = self.topic_map.name(self.first_role)
            self.finish(EXIT_FAILED, f'no message on {first} within '
                        f'{self.first_state_timeout:g} s: is the source publishing there?')

    def _callback(self, topic: str, connection, msgtype: str, is_state: bool,
                  is_diagnostics: bool, serve=None):
        stamped = msgtype in STAMPED_TYPES

        def record(data: bytes) -> None:
            self.received[topic] += 1
            if is_diagnostics:
                self.failures += self.failures_in(data)
            if is_state and self.first_input_at is None:
                self.first_input_at = time.monotonic()
            stamp = header_stamp_ns(data, msgtype) if stamped else None
            log_time = stamp if stamp is not None and self.use_stamp else time.time_ns()
            if serve is not None:
                serve(data, log_time=log_time)
            if self.write_error is not None:
                return
            try:
                self.writer.write(connection, log_time, data)
            except OSError as exc:
                self.write_failed(exc)
                return
            self.written[topic] += 1
            if self.tally is not None:
                self.tally.add(topic, stamp)
                if self.written[topic] >= self.expected and self._complete():
                    self.finish(EXIT_OK, f'all {len(self.expected_topics)} topics have '
                                f'{self.expected} messages, one per step')
        return record

    def flush_chunk(self) -> None:
        """Write the pending MCAP chunk to disk, so that a killed recorder loses little."""
        storage = self.writer.storage
        if storage is not None and storage.chunk.msgs and self.write_error is None:
            try:
                storage.close_chunk()
                storage.bio.flush()
            except OSError as exc:
                self.write_failed(exc)
                return
            self.flushed = sum(self.written.values())

    def write_failed(self, exc: OSError) -> None:
        """The bag's disk refused a write (full, most often): stop recording, say where and
        how much was written; the chunks already flushed stay readable."""
        mcap = next(Path(self.bag_path).glob('*.mcap'), None)
        size = mcap.stat().st_size / 1e6 if mcap is not None else 0.0
        what = ('disk full' if exc.errno in (errno.ENOSPC, errno.EDQUOT)
                else f'cannot write ({exc.strerror})')
        self.write_error = what
        self.finish(EXIT_FAILED, f'{what} in {Path(self.bag_path).parent}: {size:.1f} MB of '
                    f'the bag on it ({self.flushed} messages in the chunks flushed), then no '
                    'more; the bag is incomplete')

    def _complete(self) -> bool:
        return self.tally is not None and self.tally.complete(self.expected)

    def failures_in(self, data: bytes) -> list[str]:
        """The plug-in failures a /diagnostics message reports (none in bytes unreadable)."""
        try:
            msg = self.typestore.deserialize_cdr(data, DIAGNOSTICS_TYPE)
        except Exception:  # rosbags raises several types for bytes it cannot read
            return []
        return failure_messages(msg)

    def close(self) -> None:
        """Close the bag, if still open, recording the per-topic counts in its metadata."""
        if self.writer.storage is None:
            return
        counts = {topic: {'received': self.received[topic], 'written': self.written[topic]}
                  for topic in self.received}
        self.writer.set_custom_data('quad_ftc_ros.counts', json.dumps(counts, sort_keys=True))
        self.writer.set_custom_data('quad_ftc_ros.failures', json.dumps(self.failures))
        self.writer.set_custom_data('quad_ftc_ros.complete', json.dumps(
            bool(self.expected) and self._complete() and self.write_error is None))
        try:
            self.writer.close()
        except OSError as exc:     # no room for the last chunk, the index or metadata.yaml
            self.writer.storage = None
            self.get_logger().warn(f'bag not closed ({exc.strerror}): its flushed chunks are '
                                   f'readable; quad-ftc recover {self.bag_path} rebuilds it')
            return
        self.get_logger().info('bag closed: ' + ', '.join(
            f'{topic} {count["written"]}' for topic, count in counts.items()))

    def destroy_node(self) -> None:
        """Close the bag (and the live view) whatever ended the node."""
        self.close()
        if self.live is not None:
            self.live.close()
            self.live = None
        super().destroy_node()


def main(args=None) -> int:
    """Run the recorder node."""
    return run_node(RecorderNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
