"""The bundled Foxglove layout names only topics the graph publishes, and only fields their
messages have (a typo there is an empty plot in the app, with no error)."""

from __future__ import annotations

import json
from pathlib import Path
import re

from quad_ftc_ros.ros.conversions import message_class
from quad_ftc_ros.ros.topics import load_topic_map

LAYOUT = Path(__file__).resolve().parents[2] / 'msg_configs' / 'foxglove_layout.json'


def test_every_plotted_path_is_a_field_of_a_topic_of_the_graph():
    layout = json.loads(LAYOUT.read_text())
    topics = {spec.name: spec.type for spec in load_topic_map('sim').topics.values()}
    paths = [p['value'] for config in layout['configById'].values()
             for p in config.get('paths', [])]
    assert len(paths) >= 10
    for path in paths:
        topic, *fields = path.split('.')
        assert topic in topics, path
        value = message_class(topics[topic])()
        for field in fields:
            if field.startswith('@'):         # a Foxglove modifier: @roll of a quaternion
                assert field in ('@roll', '@pitch', '@yaw'), path
                continue
            name, index = re.fullmatch(r'(\w+)(?:\[(\d+)\])?', field).groups()
            assert hasattr(value, name), path
            value = getattr(value, name)
            if index is not None:
                assert isinstance(value, (list, tuple)) or hasattr(value, '__len__'), path
                value = 0.0
    shown = {topic for config in layout['configById'].values()
             for topic in config.get('topics', {})}
    assert shown <= set(topics)
