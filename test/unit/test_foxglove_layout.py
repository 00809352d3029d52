"""The shipped Foxglove layout shows what a recorded bag holds: every plotted message path
resolves to a number in a recorded message, and the 3D panel shows the vehicle markers."""

from __future__ import annotations

import json
import math
import re

from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.core.params import config_dir
from quad_ftc_ros.ros.run.golden import golden_dir
from quad_ftc_ros.ros.topics import DEFAULT_TOPICS

LAYOUT = config_dir() / 'foxglove_layout.json'


def resolve(msg, path: str):
    """The value a Foxglove message path ('pose.pose.position.x', 'effort[2]') names."""
    for part in path.split('.'):
        name, index = re.fullmatch(r'(\w+)(?:\[(\d+)\])?', part).groups()
        msg = getattr(msg, name)
        if index is not None:
            msg = msg[int(index)]
    return msg


def test_every_plotted_path_is_a_number_of_a_recorded_message():
    layout = json.loads(LAYOUT.read_text())
    paths = [p['value'] for panel in layout['configById'].values() for p in panel.get('paths', [])]
    assert len(paths) >= 20
    first: dict[str, object] = {}
    # the paper's Fig. 4 bag, and one with the state estimator for its panel
    for name in ('paper_fig4_dsf', 'hover_fault_suite'):
        with AnyReader([golden_dir() / name],
                       default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            for connection, _, raw in reader.messages():
                first.setdefault(connection.topic, reader.deserialize(raw, connection.msgtype))
    for path in paths:
        topic, _, field = path.partition('.')
        assert topic in first, path
        value = resolve(first[topic], field)
        assert isinstance(value, (int, float)) and not isinstance(value, bool), path
        assert math.isfinite(value), path


def test_the_3d_panel_shows_the_markers_topic_in_world_and_every_panel_is_placed():
    layout = json.loads(LAYOUT.read_text())
    panels = layout['configById']
    three_d = next(config for name, config in panels.items() if name.startswith('3D!'))
    assert list(three_d['topics']) == [DEFAULT_TOPICS.name('markers')]
    assert three_d['followTf'] == 'world'
    placed = re.findall(r'"(\w+![\w]+)"', json.dumps(layout['layout']))
    assert sorted(placed) == sorted(panels)
