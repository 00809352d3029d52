"""What a campaign on the rig's sensors costs against the same campaign on the true state,
measured in one run on this machine: `rig_mc` (the sensor suite and the inertial EKF in the
loop; its runs batch, the suite and the EKF stepped as arrays) against its draws flown on
the true state with the suite removed, each through the campaign engine on a LocalCluster.

Run: python benchmarks/bench_rig.py [DRAWS]   (DRAWS per sensor-fault cell, default the
campaign's 200: 1,000 runs, ~2 min on 2 cores; prints figures, asserts nothing)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import sys
import tempfile

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.vehicle import load_model_config


def main() -> None:
    campaign = load_campaign('rig_mc')
    if len(sys.argv) > 1:
        campaign = dataclasses.replace(campaign, draws=int(sys.argv[1]))
    # the true state: no estimator, no suite (and so no sensor draw, no sensor fault to
    # grid over); the rotor faults' draws come first, and so are the same
    truth = dataclasses.replace(campaign, name='rig_mc_true_state', grid={},
                                fixed={**campaign.fixed, 'state_estimator': None,
                                       'sensors': {}},
                                vary={key: value for key, value in campaign.vary.items()
                                      if not key.startswith('sensors.')})
    config = load_model_config()
    walls = {}
    with tempfile.TemporaryDirectory(prefix='bench-rig-') as tmp:
        for c in (truth, campaign):
            done = engine.run_campaign(c, Path(tmp) / c.name, config)
            walls[c.name] = (c.size, done['wall'], done['workers'])
            print(f'{c.name:<18} {c.size:>5} runs of 5 s in {done["wall"]:7.1f} s on '
                  f'{done["workers"]} workers ({done["wall"] / c.size * 1000:.1f} ms a run)',
                  flush=True)
    (n_rig, rig, _), (n_truth, true_state, _) = walls['rig_mc'], walls['rig_mc_true_state']
    print(f'rig_mc / the true state, per run: {(rig / n_rig) / (true_state / n_truth):.1f}x '
          '(target <= 3x)')


if __name__ == '__main__':
    main()
