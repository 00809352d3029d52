"""The graph declared once: what every reader of the declaration derives from it."""

from __future__ import annotations

import importlib
import importlib.metadata

import pytest

from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.run.composed import node_class
from quad_ftc_ros.ros.run.params_files import node_parameters, nodes_of_run
from quad_ftc_ros.ros.topics import DEFAULT_TOPICS, PER_STEP_TOPICS


def test_every_node_has_its_module_main_and_class():
    for spec in graph.NODES:
        module = importlib.import_module(spec.module)
        assert callable(module.main), spec.name
        assert node_class(spec).__module__ == spec.module
        assert set(spec.inputs + spec.outputs + spec.active_inputs) <= set(graph.ROLE_TYPES)


def test_per_step_topics_follow_the_loop():
    assert PER_STEP_TOPICS == ['/clock', '/quad/odom', '/quad/odom_delayed',
                               '/quad/control_effort', '/quad/thrust_cmd',
                               '/quad/thrust_applied', '/quad/fault_state']
    assert 'clock' not in graph.per_step_roles(realtime=True)


def test_each_output_waits_for_every_reader_of_the_run():
    nodes = nodes_of_run()
    assert graph.min_subscribers('plant', nodes) == {'clock': 1, 'state_in': 2, 'markers': 1}
    assert graph.min_subscribers('fault_injector', nodes) == {'thrust_applied': 2,
                                                              'fault_state': 1}
    assert graph.min_subscribers('fault_injector', nodes, active=True)['fault_state'] == 2
    without_plant = nodes_of_run(no_plant=True)
    assert graph.min_subscribers('fault_injector', without_plant)['thrust_applied'] == 1


def test_a_node_added_to_the_declaration_is_waited_for(monkeypatch):
    observer = graph.NodeSpec('observer', 'quad_ftc_ros.ros.nodes.delay', 'DelayNode',
                              inputs=('state_in', 'thrust_applied'), outputs=())
    monkeypatch.setattr(graph, 'NODES', (*graph.NODES, observer))
    monkeypatch.setattr(graph, 'BY_NAME', {spec.name: spec for spec in graph.NODES})
    params = node_parameters(load_scenario('nominal'), load_model_config(), 'bag',
                             realtime=False)
    assert params['plant']['ros__parameters']['min_subscribers']['state_in'] == 3
    waits = params['fault_injector']['ros__parameters']['min_subscribers']
    assert waits['thrust_applied'] == 3
    assert params['observer']['ros__parameters'] == {'topic_map': 'sim'}   # no outputs
    assert 'observer' in nodes_of_run()


def test_the_recorder_records_every_role_of_the_map():
    assert set(graph.node(graph.RECORDER).inputs) == set(DEFAULT_TOPICS.topics)


def test_the_installed_console_scripts_start_every_node_of_the_declaration():
    # What pip installed (the distribution's own metadata), not the declaration read back.
    scripts = {ep.name: ep for ep in importlib.metadata.entry_points(group='console_scripts')
               if ep.dist is not None and ep.dist.name == graph.PACKAGE}
    assert set(scripts) == {'quad-ftc', *(spec.name for spec in graph.NODES)}
    for spec in graph.NODES:
        main = scripts[spec.name].load()
        assert main is importlib.import_module(spec.module).main, spec.name
    with pytest.raises(KeyError, match='no node'):
        graph.node('autopilot')
