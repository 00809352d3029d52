"""Read rosbag2 bags into numpy arrays keyed by topic, with rosbags alone (no rclpy needed)."""

from __future__ import annotations

import contextlib
import dataclasses
import json
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.bags.messages import stamp_of, values_of
from quad_ftc_ros.core.controllers.registry import DEFAULT_LAW
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.timebase import NS_PER_S



class BagError(QuadFtcError):
    """A bag that cannot be read."""


@dataclasses.dataclass
class TopicData:
    """One topic of a bag as arrays, one row per message in log order."""

    msgtype: str
    log_ns: np.ndarray                     # (N,) int64 log time
    stamp_ns: np.ndarray                   # (N,) int64 header stamp (log time if none)
    values: dict[str, np.ndarray]          # e.g. 'state' (N, 12), 'effort' (N, 4)

    def __len__(self) -> int:
        return len(self.log_ns)


@dataclasses.dataclass
class BagData:
    """Every topic of a bag plus what its metadata says."""

    path: Path
    topics: dict[str, TopicData]
    custom_data: dict[str, str]

    def counts(self) -> dict[str, int]:
        """Messages per topic."""
        return {name: len(topic) for name, topic in self.topics.items()}

    def recorded_counts(self) -> dict[str, dict[str, int]] | None:
        """What the recorder said it received and wrote per topic, if it said."""
        text = self.custom_data.get('quad_ftc_ros.counts')
        return json.loads(text) if text else None

    @property
    def failures(self) -> list[str]:
        """The plug-in failures the run's nodes reported (each one line), none for a good run."""
        return _failures(self.custom_data)

    def __getitem__(self, topic: str) -> TopicData:
        if topic not in self.topics:
            raise BagError(f'{self.path}: no topic {topic} (has {", ".join(self.topics)})')
        return self.topics[topic]


def _failures(custom_data: dict) -> list[str]:
    text = custom_data.get('quad_ftc_ros.failures')
    return list(json.loads(text)) if text else []


def bag_failures(path: Path) -> list[str]:
    """The plug-in failures recorded in a bag's metadata (nothing decoded)."""
    return _failures(bag_metadata(bag_folder(path)).get('custom_data') or {})


def bag_folder(path: Path) -> Path:
    """The rosbag2 folder of a path given as the folder or as its .mcap file."""
    path = Path(path)
    if path.suffix == '.mcap':
        path = path.parent
    if not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path}: not a rosbag2 folder (no metadata.yaml)')
    return path


@contextlib.contextmanager
def _reading(folder: Path):
    """A damaged bag's error, whatever rosbags raised, as one BagError line naming it."""
    try:
        yield
    except QuadFtcError:
        raise
    except Exception as exc:  # rosbags raises several types for a damaged bag
        raise BagError(f'{folder}: cannot read bag ({type(exc).__name__}: {exc})') from None


def read_bag(path: Path, topics: list[str] | None = None) -> BagData:
    """Read a bag into arrays; ``topics`` restricts which are decoded."""
    folder = bag_folder(path)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    rows: dict[str, dict] = {}
    with _reading(folder):
        with _Known(folder, typestore) as reader:
            known = all(c.msgtype in typestore.types for c in reader.connections)
            if known:
                _collect(reader, topics, rows)
        if not known:
            # Types other than Jazzy's: AnyReader registers every definition the bag stores.
            with AnyReader([folder], default_typestore=typestore) as reader:
                _collect(reader, topics, rows)
    data = {}
    for topic, entry in rows.items():
        values = {}
        for key, items in entry['values'].items():
            if len({len(np.atleast_1d(item)) for item in items}) <= 1:
                values[key] = np.array(items)
        data[topic] = TopicData(entry['msgtype'], np.array(entry['log'], dtype=np.int64),
                                np.array(entry['stamp'], dtype=np.int64), values)
    return BagData(folder, data, dict(bag_metadata(folder).get('custom_data') or {}))


def _collect(reader, topics: list[str] | None, rows: dict[str, dict]) -> None:
    """Every message of ``topics`` (default all) as log time, stamp and values, by topic."""
    connections = [c for c in reader.connections if topics is None or c.topic in topics]
    if not connections:
        return                  # rosbags reads every connection when given none
    for connection in connections:
        rows.setdefault(connection.topic, {'msgtype': connection.msgtype, 'log': [],
                                           'stamp': [], 'values': {}})
    for connection, log_ns, raw in reader.messages(connections=connections):
        msg = reader.deserialize(raw, connection.msgtype)
        entry = rows[connection.topic]
        entry['log'].append(log_ns)
        stamp = stamp_of(msg)
        entry['stamp'].append(log_ns if stamp is None else stamp)
        for key, value in values_of(connection.msgtype, msg).items():
            entry['values'].setdefault(key, []).append(value)


class _Known(Reader):
    """rosbags' rosbag2 Reader with AnyReader's ``deserialize``, for bags of known types."""

    def __init__(self, folder: Path, typestore) -> None:
        super().__init__(folder)
        self._typestore = typestore

    def deserialize(self, raw: bytes, msgtype: str):
        return self._typestore.deserialize_cdr(raw, msgtype)


def bag_metadata(folder: Path) -> dict:
    """The ``rosbag2_bagfile_information`` mapping of a bag's metadata.yaml."""
    try:
        # libyaml's loader where pyyaml has it: metadata.yaml holds every topic's QoS text
        info = yaml.load((Path(folder) / 'metadata.yaml').read_text(),
                         Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
        return dict(info['rosbag2_bagfile_information'])
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        raise BagError(f'{folder}: metadata.yaml is not rosbag2 metadata') from None


def message_counts(path: Path) -> dict[str, int]:
    """Messages per topic as the bag's metadata.yaml counts them (nothing decoded)."""
    counts: dict[str, int] = {}
    for entry in bag_metadata(bag_folder(path)).get('topics_with_message_count') or []:
        try:
            topic = entry['topic_metadata']['name']
            counts[topic] = counts.get(topic, 0) + int(entry['message_count'])
        except (KeyError, TypeError, ValueError):
            raise BagError(f'{path}: metadata.yaml has a malformed topic count') from None
    return counts


def describe(path: Path) -> str:
    """A summary like ``ros2 bag info``: storage, duration, topics with types and counts."""
    folder = bag_folder(path)
    metadata = bag_metadata(folder)
    try:
        reader = Reader(folder)
        reader.open()
    except Exception as exc:  # rosbags raises several types for a damaged bag
        raise BagError(f'{folder}: cannot read bag ({type(exc).__name__}: {exc})') from None
    try:
        lines = [f'Bag:          {folder}',
                 f'Storage:      {metadata.get("storage_identifier", "?")}',
                 f'Files:        {", ".join(metadata.get("relative_file_paths", []))}',
                 f'Duration:     {reader.duration / NS_PER_S:.3f} s',
                 f'Start:        {reader.start_time / NS_PER_S:.3f} s',
                 f'End:          {reader.end_time / NS_PER_S:.3f} s',
                 f'Messages:     {reader.message_count}',
                 'Topics:']
        width = max((len(c.topic) for c in reader.connections), default=0)
        for connection in reader.connections:
            lines.append(f'  {connection.topic:<{width}}  {connection.msgtype:<34} '
                         f'{connection.msgcount} msgs')
        custom = metadata.get('custom_data') or {}
        if 'quad_ftc_ros.complete' in custom:
            complete = json.loads(custom['quad_ftc_ros.complete'])
            lines.append(f'Complete:     {"yes" if complete else "no"}')
        if 'quad_ftc_ros.scenario' in custom:
            scenario = json.loads(custom['quad_ftc_ros.scenario'])
            lines.append(f'Scenario:     {scenario["name"]}')
            # bags recorded before the controller seam were all flown by the default law
            law = (scenario.get('controller') or {}).get('name', DEFAULT_LAW)
            lines.append(f'Controller:   {law}')
        for failure in _failures(custom):
            lines.append(f'Failed:       {failure}')
    finally:
        reader.close()
    return '\n'.join(lines)


def raw_messages(path: Path, topics: list[str]) -> dict[str, tuple[str, list[bytes]]]:
    """The serialized messages of ``topics`` as recorded, with each topic's type."""
    types, messages = bag_messages(path, topics, strict=False)
    out: dict[str, tuple[str, list[bytes]]] = {topic: (msgtype, []) for topic, msgtype
                                               in types.items()}
    for _, topic, raw in messages:
        out[topic][1].append(raw)
    return out


def decoded_messages(path: Path, topic: str) -> list:
    """The messages of one topic as objects (rosbags'), in log-time order; none when the bag
    lacks the topic."""
    types, messages = bag_messages(path, [topic], strict=False)
    store = get_typestore(Stores.ROS2_JAZZY)
    return [store.deserialize_cdr(raw, types[name]) for _, name, raw in messages]


def bag_messages(path: Path, topics=None, *, strict: bool = True
                 ) -> tuple[dict[str, str], list[tuple[int, str, bytes]]]:
    """({topic: type} of ``topics`` (default all), [(log time [ns], topic, serialized bytes)]
    in log-time order); a topic the bag lacks is a BagError naming it (``strict``) or left
    out."""
    folder = bag_folder(path)
    with _reading(folder), AnyReader([folder],
                                     default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        known = {c.topic: c.msgtype for c in reader.connections}
        wanted = list(known) if not topics else [t for t in topics if t in known or strict]
        missing = [t for t in wanted if t not in known]
        if missing:
            raise BagError(f'{path}: no topic {missing[0]} (has {", ".join(known)})')
        connections = [c for c in reader.connections if c.topic in wanted]
        messages = [(log_ns, c.topic, bytes(raw))
                    for c, log_ns, raw in reader.messages(connections=connections)]
    return {t: known[t] for t in wanted}, messages
