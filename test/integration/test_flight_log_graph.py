"""A flight log through the graph: the fault-estimator node, a real process on real DDS,
replayed on the inputs ``quad-ftc fdi --bag`` wrote for a RflyMAD HIL log, gives the estimates
and decisions fdi made in process."""

from __future__ import annotations

import numpy as np

from quad_ftc_ros import cli
from quad_ftc_ros.bags.diff import first_divergence
from quad_ftc_ros.bags.flight_log import import_log
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros.run.replay import replay_node
from test.conftest import REPO

LOG = REPO / 'data' / 'rflymad' / 'hil_hover_motor1_k0.0.ulg'


def test_the_fault_estimator_node_on_a_logs_grid_makes_fdis_decisions(tmp_path):
    import_log(LOG, load_model_config('rflymad_x450').vehicle, tmp_path / 'log')
    assert cli.main(['fdi', str(tmp_path / 'log'), '--estimator', 'mm', '--bag',
                     str(tmp_path / 'fdi')]) == 0
    written = read_bag(tmp_path / 'fdi')
    decisions = written['/quad/fault_estimate'].values['velocity']
    assert decisions[:, 0].max() == 1 and len(decisions) > 5000     # motor 1 found: a real run
    replay = replay_node(tmp_path / 'fdi', 'fault_estimator', None)
    assert replay.failures == []
    assert first_divergence(replay.reports) is None, first_divergence(replay.reports)
    # every message matched (a count or stamp mismatch is an infinite difference), the
    # decisions exactly (integers: any change is >= 1), k_hat to the odometry's float round trip
    report = next(r for r in replay.reports if r.topic == '/quad/fault_estimate')
    assert np.isfinite(report.max_abs_diff) and report.max_abs_diff < 1e-5, report
