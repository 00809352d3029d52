"""The public API, ROS-free: what a plug-in author and a script import.

A control law needs ``LawInputs`` (what the host gives it each step besides the state and the
reference), ``LawOutput`` (what it may return instead of a bare U1..U4), ``Reference``,
``VehicleParams``, ``param`` (a parameter with its unit, range and description) and the array
namespaces ``SCALAR`` (one vehicle, floats) and ``BATCH`` (numpy arrays, one column per
vehicle). A fault estimator returns a ``FaultEstimate`` (k_hat, its 1-sigma, the decision codes
``HEALTHY``, ``LOSS``, ``STUCK`` and a stuck rotor's thrust [N]). A state estimator is given
``ImuSample`` and ``MocapSample`` lists and returns a ``StateEstimate`` (one that steps a batch
of vehicles as arrays is given a ``SampleBatch`` per sensor instead); the frame helpers
(``rotation_matrix``, ``quaternion_to_euler``, ``body_rates_to_euler_rates`` and back) convert
between the paper's Euler angles and rates and what sensors give. A script needs
``load_scenario``, ``simulate``, ``simulate_batch``, the campaigns (``load_campaign``,
``run_campaign``, ``read_results``) and the verdicts on a run (``tracks``, ``transient_cost``,
``result_metrics``).

Everything here stays importable under these names; the modules behind them may move.
"""

from quad_ftc_ros.campaigns.engine import read_results, run_campaign
from quad_ftc_ros.campaigns.spec import Campaign, load_campaign
from quad_ftc_ros.core.closed_loop import Result, simulate, simulate_batch
from quad_ftc_ros.core.controllers.base import LawInputs, LawOutput
from quad_ftc_ros.core.errors import ConfigError, QuadFtcError
from quad_ftc_ros.core.estimators.base import FaultEstimate, HEALTHY, LOSS, STUCK
from quad_ftc_ros.core.frames import (
    body_rates_to_euler_rates,
    euler_rates_to_body_rates,
    quaternion_to_euler,
    rotation_matrix,
)
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import load_scenario, Scenario
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample, SampleBatch
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.vehicle import load_model_config, ModelConfig, VehicleParams
from quad_ftc_ros.core.xp import BATCH, SCALAR
from quad_ftc_ros.evaluation.criteria import tracks, transient_cost
from quad_ftc_ros.evaluation.metrics import result_metrics, RunMetrics

__all__ = [
    'BATCH', 'body_rates_to_euler_rates', 'Campaign', 'ConfigError', 'euler_rates_to_body_rates',
    'FaultEstimate', 'HEALTHY', 'ImuSample', 'LawInputs', 'LawOutput', 'load_campaign',
    'load_model_config', 'load_scenario', 'LOSS', 'MocapSample', 'ModelConfig', 'param',
    'QuadFtcError', 'quaternion_to_euler', 'read_results', 'Reference', 'Result', 'result_metrics',
    'rotation_matrix', 'run_campaign', 'RunMetrics', 'SampleBatch', 'SCALAR', 'Scenario',
    'simulate', 'simulate_batch', 'StateEstimate', 'STUCK', 'tracks', 'transient_cost',
    'VehicleParams',
]
