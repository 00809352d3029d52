"""The ``--params-file`` of every node of a run, composed from the scenario and the vehicle."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import yaml

from quad_ftc_ros.core.estimators.registry import ORACLE
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.topics import DEFAULT_MAP

DEFAULT_STEP_TIMEOUT = 5.0   # [s] the lockstep watchdog: longest wait for one step's command
STALE_AFTER = 0.1            # [s] on the wall clock, older input makes the controller fall back
HEALTH_PERIOD = 5.0          # [s] on the wall clock, between the nodes' health lines
FIRST_STATE_TIMEOUT = 30.0   # [s] without a plant, how long to wait for the source
MARKERS_EVERY = 10           # the plant's markers every N-th step: 20 Hz at 200 Hz


class _NoAliasDumper(yaml.SafeDumper):
    """rcl's parameter parser refuses YAML anchors and aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


class _Text(str):
    """A string parameter value, written quoted: rcl reads a plain ``nan``, ``1e5`` or
    ``on`` as a number or a bool, where PyYAML would leave it plain."""


_NoAliasDumper.add_representer(
    _Text, lambda dumper, text: dumper.represent_scalar('tag:yaml.org,2002:str', str(text),
                                                       style="'"))


def _quoted(value: Any) -> Any:
    """``value`` with every string value (not the keys) marked to be written quoted."""
    if isinstance(value, dict):
        return {key: _quoted(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_quoted(item) for item in value]
    return _Text(value) if isinstance(value, str) else value


def write_params_file(path: Path, params: dict[str, Any]) -> None:
    """Write a ``--params-file`` that rcl accepts, each string value a string to it."""
    path.write_text(yaml.dump(_quoted(params), Dumper=_NoAliasDumper, sort_keys=False))


def nodes_of_run(*, no_plant: bool = False, estimated: bool = False,
                 state_estimated: bool = False) -> list[str]:
    """The nodes of a run, in start order: the fault estimator only when ``estimated``, the
    state estimator only when ``state_estimated``."""
    runs = {'': True, 'estimator': estimated, 'state_estimator': state_estimated}
    return [spec.name for spec in graph.NODES if not (no_plant and spec.name == graph.PLANT)
            and runs[spec.runs_with]]


def scenario_nodes(scenario: Scenario, *, no_plant: bool = False) -> list[str]:
    """The nodes a run of ``scenario`` starts."""
    return nodes_of_run(no_plant=no_plant, estimated=scenario.estimator is not None,
                        state_estimated=scenario.state_estimator is not None)


def source_roles(scenario: Scenario) -> tuple[str, ...]:
    """Without a plant, the roles an outside source publishes: a rig's sensors when a state
    estimator runs (the first starts the recording), else the state."""
    return ('imu', 'mocap') if scenario.state_estimator is not None else ('state_in',)


def optional_roles(scenario: Scenario) -> tuple[str, ...]:
    """The optional roles of the graph that ``scenario`` enables."""
    return (('disturbance',) if scenario.disturbance.enabled else ()) + (
        ('fault_estimate',) if scenario.estimator is not None else ()) + (
        ('sensors_sent', *graph.SAMPLE_ROLES) if scenario.suite.enabled else ()) + (
        ('state_estimate',) if scenario.state_estimator is not None else ())


def node_parameters(scenario: Scenario, config: ModelConfig, bag: Path, *,
                    realtime: bool, compression: str = 'none',
                    step_timeout: float = DEFAULT_STEP_TIMEOUT, topic_map: str = DEFAULT_MAP,
                    no_plant: bool = False, active_law: bool = False,
                    nodes: list[str] | None = None,
                    markers_every: int = MARKERS_EVERY,
                    live_port: int = 0) -> dict[str, dict[str, Any]]:
    """The ``--params-file`` content of every node for a scenario.

    Every node acts on the header stamps of its inputs, so none runs on sim time
    (docs/ARCHITECTURE.md, Time and lockstep). Each output waits for the subscribers that
    ``nodes`` (default: the run's) have on it; ``active_law`` says the controller also reads
    the fault state. A node of the graph not named below gets the topic map and its
    subscriber counts.
    """
    estimated = scenario.estimator is not None
    state_estimated = scenario.state_estimator is not None
    nodes = scenario_nodes(scenario, no_plant=no_plant) if nodes is None else nodes
    vehicle = dataclasses.asdict(config.vehicle)       # nominal: what the controller knows
    optional = optional_roles(scenario)
    record = scenario.record()
    common = {'topic_map': topic_map}
    wall = {'health_period': HEALTH_PERIOD if realtime else 0.0}
    law = scenario.controller
    metadata = {'scenario': record, 'vehicle': vehicle,
                'realtime': realtime, 'no_plant': no_plant,
                'markers_every': 0 if no_plant else markers_every}
    # Without the plant the source's rate is not ours: record for the scenario's duration.
    recording = ({'stop_after': scenario.duration, 'expected_messages': 0,
                  'first_state_timeout': FIRST_STATE_TIMEOUT,
                  'first_role': source_roles(scenario)[0]} if no_plant else
                 {'expected_messages': scenario.steps,
                  'expected_roles': graph.per_step_roles(realtime=realtime, optional=optional)})
    params = {
        'plant': {
            'topic_map': topic_map,
            'vehicle': dataclasses.asdict(scenario.plant_vehicle(config.vehicle)),
            'rotor': dataclasses.asdict(config.rotor),
            'substeps': config.substeps, 'duration': scenario.duration,
            'control_rate': scenario.control_rate,
            'initial_state': [float(v) for v in scenario.initial_state], 'realtime': realtime,
            'step_timeout': step_timeout, 'markers_every': markers_every,
            'reference': dataclasses.asdict(scenario.reference),
            'disturbance': json.dumps(record.get('disturbance', {})),
            'seed': scenario.run_seed,
            'sensor_suite': json.dumps(scenario.suite.record()),
        },
        'delay': {**common, **wall, 'delay': scenario.delay_table(),
                  'sensors': json.dumps(scenario.state_sensors_record()),
                  'seed': scenario.run_seed,
                  'feedback': 'state_estimate' if state_estimated else 'state_in'},
        'fault_injector': {**common, **wall, 'faults': json.dumps(record['faults']),
                           'time_origin': 'first' if realtime else 'zero'},
        'smc_controller': {
            **common, **wall, 'vehicle': vehicle, 'controller': law.name,
            law.name: dataclasses.asdict(law.params),
            'reference': dataclasses.asdict(scenario.reference),
            'control_rate': scenario.control_rate,
            'fallback': {'stale_after': STALE_AFTER if realtime else 0.0},
            'wait_for_fault_state': not realtime,
            'estimator': ORACLE if scenario.estimator is None else scenario.estimator.name,
        },
        **({} if scenario.estimator is None else {'fault_estimator': {
            **common, **wall, 'vehicle': vehicle, 'control_rate': scenario.control_rate,
            'estimator': scenario.estimator.name,
            scenario.estimator.name: dataclasses.asdict(scenario.estimator.params),
            'delay': scenario.delay_table(), 'wait_for_command': not realtime,
            # the real-time simulated plant takes a command at its next tick
            'command_lag': 2 if realtime and not no_plant else 1}}),
        **({} if scenario.state_estimator is None else {'state_estimator': {
            **common, **wall, 'vehicle': vehicle, 'control_rate': scenario.control_rate,
            'state_estimator': scenario.state_estimator.name,
            scenario.state_estimator.name: dataclasses.asdict(scenario.state_estimator.params),
            'initial_state': [float(v) for v in scenario.initial_state],
            # the simulated plant announces each step's samples; a rig does not
            'announced': not no_plant}}),
        'recorder': {
            **common, 'bag_path': str(bag), 'roles': list(graph.node(graph.RECORDER).inputs),
            **recording, 'log_time': 'receive' if realtime else 'stamp',
            'metadata_json': json.dumps(metadata), 'compression': compression,
            'live_port': live_port,
        },
    }
    out = {}
    for spec in graph.NODES:     # a node with no parameters of its own gets the common ones
        values = params.get(spec.name, dict(common))
        waits = graph.min_subscribers(spec.name, nodes, active=active_law, estimated=estimated,
                                      state_estimated=state_estimated, optional=optional)
        if waits:
            values['min_subscribers'] = waits
        out[spec.name] = {'ros__parameters': values}
    return out
