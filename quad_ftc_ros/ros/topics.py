"""Topic maps (``msg_configs/topics/*.yaml``): the topic, type and QoS of each role of the graph.

Pure YAML and dataclasses, no rclpy: the nodes turn a QosSpec into a QoSProfile.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.params import load_yaml, resolve_config_file
from quad_ftc_ros.ros.graph import per_step_roles, ROLE_TYPES

QOS_CHOICES = {'reliability': ('reliable', 'best_effort'), 'history': ('keep_all', 'keep_last'),
               'durability': ('volatile', 'transient_local')}
DEFAULT_MAP = 'sim'


@dataclasses.dataclass(frozen=True)
class QosSpec:
    """A QoS profile as written in a topic map."""

    reliability: str = 'reliable'
    history: str = 'keep_all'
    depth: int = 1000
    durability: str = 'volatile'


@dataclasses.dataclass(frozen=True)
class TopicSpec:
    """One role's topic."""

    name: str
    type: str
    qos: QosSpec


@dataclasses.dataclass(frozen=True)
class TopicMap:
    """Every role's topic, and where the map came from."""

    topics: dict[str, TopicSpec]
    source: str

    def __getitem__(self, role: str) -> TopicSpec:
        return self.topics[role]

    def name(self, role: str) -> str:
        """The topic name of a role."""
        return self.topics[role].name


def resolve_topic_map(name_or_path: str) -> Path:
    """A path as given, or the bundled map of that name."""
    return resolve_config_file(name_or_path, 'topics', 'topic map')


def load_topic_map(name_or_path: str = DEFAULT_MAP) -> TopicMap:
    """Load and validate a topic map given by bundled name or path."""
    path = resolve_topic_map(name_or_path)
    return parse_topic_map(load_yaml(path), str(path))


def _qos(value: Any, source: str, key: str) -> QosSpec:
    if not isinstance(value, Mapping):
        raise ConfigError(source, key, f'expected a mapping, got {type(value).__name__}')
    fields = {f.name for f in dataclasses.fields(QosSpec)}
    for item in value:
        if item not in fields:
            raise ConfigError(source, f'{key}.{item}', f'unknown key (expected '
                              f'{", ".join(sorted(fields))})')
    spec = QosSpec(**value)
    for field, choices in QOS_CHOICES.items():
        if getattr(spec, field) not in choices:
            raise ConfigError(source, f'{key}.{field}', f'must be one of {", ".join(choices)}, '
                              f'got {getattr(spec, field)!r}')
    if isinstance(spec.depth, bool) or not isinstance(spec.depth, int) or spec.depth < 1:
        raise ConfigError(source, f'{key}.depth', f'must be an integer >= 1, got {spec.depth!r}')
    return spec


def parse_topic_map(data: Mapping[str, Any], source: str) -> TopicMap:
    """Validate a topic map: every role present once, with its own type and a known QoS."""
    for key in data:
        if key not in ('qos_profiles', 'topics'):
            raise ConfigError(source, str(key), 'unknown key (expected qos_profiles, topics)')
    profiles_data = data.get('qos_profiles') or {}
    if not isinstance(profiles_data, Mapping):
        raise ConfigError(source, 'qos_profiles', 'expected a mapping')
    profiles = {name: _qos(value, source, f'qos_profiles.{name}')
                for name, value in profiles_data.items()}
    topics_data = data.get('topics')
    if not isinstance(topics_data, Mapping):
        raise ConfigError(source, 'topics', 'expected a mapping of roles')
    topics = {}
    for role, spec in topics_data.items():
        key = f'topics.{role}'
        if role not in ROLE_TYPES:
            raise ConfigError(source, key, f'unknown role (expected {", ".join(ROLE_TYPES)})')
        if not isinstance(spec, Mapping) or set(spec) - {'name', 'type', 'qos'}:
            raise ConfigError(source, key, 'expected {name, type, qos}')
        name = spec.get('name')
        if not isinstance(name, str) or not name.startswith('/'):
            raise ConfigError(source, f'{key}.name', f'expected an absolute topic name, '
                              f'got {name!r}')
        msgtype = spec.get('type', ROLE_TYPES[role])
        if msgtype != ROLE_TYPES[role]:
            raise ConfigError(source, f'{key}.type', f'the {role} role carries '
                              f'{ROLE_TYPES[role]}, got {msgtype!r}')
        qos = spec.get('qos', 'contract')
        if isinstance(qos, str):
            if qos not in profiles:
                raise ConfigError(source, f'{key}.qos', f'no QoS profile {qos!r} (defined: '
                                  f'{", ".join(profiles) or "none"})')
            qos = profiles[qos]
        else:
            qos = _qos(qos, source, f'{key}.qos')
        taken = next((other for other, spec in topics.items() if spec.name == name), None)
        if taken is not None:
            raise ConfigError(source, f'{key}.name', f'{name} is the topic of role {taken} '
                              'already: each role needs its own topic (a node would read '
                              'its own output)')
        topics[role] = TopicSpec(name, msgtype, qos)
    missing = [role for role in ROLE_TYPES if role not in topics]
    if missing:
        raise ConfigError(source, f'topics.{missing[0]}', 'missing role')
    return TopicMap(topics, source)


DEFAULT_TOPICS = load_topic_map(DEFAULT_MAP)


def per_step_topics(realtime: bool = False, topics: TopicMap = DEFAULT_TOPICS,
                    optional: tuple[str, ...] = ()) -> list[str]:
    """Topic names with one message per control step (on the wall clock there is no /clock);
    ``optional``: the optional roles the run enables (the disturbance)."""
    return [topics.name(role) for role in per_step_roles(realtime=realtime, optional=optional)]


PER_STEP_TOPICS = per_step_topics()
