"""Campaign files: expansion into runs (grid x draws, ids, seeds, dotted paths) and every bad
input refused in one line naming the file and key."""

from __future__ import annotations

import copy
import subprocess
import sys

import numpy as np
import pytest

from quad_ftc_ros.campaigns.spec import bundled_campaigns, load_campaign, parse_campaign, run_seed
from quad_ftc_ros.core.delays import TABLE_I
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.model import STATE_NAMES

GOOD = {
    'name': 'c', 'base': 'paper_fig4_dsf', 'set': {'duration': 2.5},
    'grid': {'faults.0.k': [1.0, 0.8, 0.7], 'delays.x': [0.0, 0.5]},
    'random': {'n': 4, 'seed': 9, 'vary': {
        'plant.mass': {'uniform': [0.6, 0.7]}, 'faults.0.rotor': {'choice': [1, 2, 3, 4]},
        'sensors.noise.x': {'normal': [0.01, 0.002]}, 'faults.0.start': {'integers': [0, 1]}}},
}


def campaign(**changes):
    data = copy.deepcopy(GOOD)
    for key, value in changes.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    return parse_campaign(data, 'c.yaml')


def test_a_campaign_is_every_grid_cell_times_the_same_n_draws():
    c = campaign()
    runs = c.runs()
    assert c.size == len(runs) == 3 * 2 * 4
    assert len({run.run_id for run in runs}) == len(runs)
    assert runs[0].run_id == 'c0r0' and runs[-1].run_id == 'c5r3'
    by_cell = [runs[i:i + 4] for i in range(0, len(runs), 4)]
    for cell in by_cell:
        assert [r.values['plant.mass'] for r in cell] == [r.values['plant.mass']
                                                          for r in by_cell[0]]
        assert len({(r.values['faults.0.k'], r.values['delays.x']) for r in cell}) == 1
    masses = [r.values['plant.mass'] for r in by_cell[0]]
    assert all(0.6 <= m < 0.7 for m in masses) and len(set(masses)) == 4
    assert {r.values['faults.0.start'] for r in runs} <= {0, 1}
    # the same file gives the same runs; another campaign seed other draws
    assert [r.record for r in campaign().runs()] == [r.record for r in runs]
    other = copy.deepcopy(GOOD)
    other['random']['seed'] = 10
    assert parse_campaign(other, 'c.yaml').runs()[0].values != runs[0].values


def test_each_run_has_its_own_seed_unless_seed_is_set_or_varied():
    runs = campaign().runs()
    seeds = [run.record['seed'] for run in runs]
    assert len(set(seeds)) == len(runs)
    assert seeds[5] == run_seed(9, runs[5].run_id)
    fixed = campaign(set={'duration': 2.5, 'seed': 42}).runs()
    assert {run.record['seed'] for run in fixed} == {42}
    varied = campaign(grid={'seed': [1, 2]}, random=None).runs()
    assert [run.record['seed'] for run in varied] == [1, 2]


def test_dotted_paths_reach_into_the_scenario_as_its_record_has_it():
    c = campaign()
    run = c.runs()[4]          # cell 1: faults.0.k = 1.0, delays.x = 0.5
    scenario = c.scenario(run)
    assert scenario.duration == 2.5
    assert scenario.faults[0].k == run.values['faults.0.k'] == 1.0
    assert scenario.faults[0].rotor == run.values['faults.0.rotor']
    delays = dict(zip(STATE_NAMES, scenario.delays))
    assert delays['x'] == 0.5 and delays['y'] == TABLE_I['y']     # the table's others kept
    assert dict(scenario.plant)['mass'] == run.values['plant.mass']
    assert scenario.sensors.noise[0] == run.values['sensors.noise.x']


def test_delays_scale_and_a_new_law_with_its_own_defaults():
    c = campaign(grid={'delays.scale': [0.0, 2.0], 'controller.name': ['ftsmc', 'lqr']},
                 random=None)
    scenarios = [c.scenario(run) for run in c.runs()]
    assert [s.controller.name for s in scenarios] == ['ftsmc', 'lqr', 'ftsmc', 'lqr']
    assert not scenarios[0].delays.any()
    doubled = dict(zip(STATE_NAMES, scenarios[2].delays))
    assert doubled['x'] == 0.5 and doubled['roll'] == 0.09
    assert c.runs()[0].run_id == 'c0'


def test_delays_scale_acts_on_delays_the_set_names_table1():
    """A base without delays, ``set: {delays: table1}``: the scale multiplies Table I (a name
    the scenario reads, not a mapping yet)."""
    c = campaign(base='hover_fault', set={'delays': 'table1'},
                 grid={'delays.scale': [0.5, 2.0]}, random=None)
    half, doubled = (dict(zip(STATE_NAMES, c.scenario(run).delays)) for run in c.runs())
    assert half['x'] == 0.125 and doubled['x'] == 0.5 and doubled['roll'] == 0.09
    none = campaign(base='hover_fault', set={'delays': 'none'}, grid={'delays.scale': [2.0]},
                    random=None)
    assert not none.scenario(none.runs()[0]).delays.any()


def test_a_star_sets_every_entry_of_a_list():
    pair = [{'rotor': 1, 'k': 0.7, 'start': 2.0}, {'rotor': 4, 'k': 0.8, 'start': 2.0}]
    c = campaign(grid={'faults': [pair, [pair[0]], []]},
                 random={'n': 3, 'seed': 1, 'vary': {'faults.*.start': {'uniform': [0.5, 2.0]}}})
    scenarios = [c.scenario(run) for run in c.runs()]
    starts = [[f.start for f in s.faults] for s in scenarios]
    assert [len(s) for s in starts] == [2, 2, 2, 1, 1, 1, 0, 0, 0]
    assert all(len(set(s)) == 1 for s in starts[:3]) and len({s[0] for s in starts[:3]}) == 3
    assert [s[0] for s in starts[3:6]] == [s[0] for s in starts[:3]]    # the same draws
    with pytest.raises(ConfigError, match=r"c.yaml: random.vary.delays.\*.x: 'delays' is not "
                                          r'a list'):
        campaign(random={'n': 2, 'seed': 1, 'vary': {'delays.*.x': {'uniform': [0.0, 0.1]}}})


def test_fdi_mc_fails_both_rotors_of_a_pair_at_one_instant():
    c = load_campaign('fdi_mc')
    pairs = [c.scenario(run) for run in c.runs() if len(run.record['faults']) == 2]
    assert len(pairs) == 200
    assert all(s.faults[0].start == s.faults[1].start for s in pairs)
    assert len({s.faults[1].start for s in pairs}) == 40        # drawn, not the grid's 2 s
    assert all(1.5 <= s.faults[0].start <= 4.0 for s in pairs)


def test_the_bundled_campaigns_load():
    assert {'survivability', 'robustness_mc', 'fdi_mc', 'fdi_healthy',
            'fdi_stuck'} <= set(bundled_campaigns())
    survivability = load_campaign('survivability')
    assert survivability.size == 3 * 4 * 10 * 5
    assert load_campaign('robustness_mc').size == 300


def test_grid_and_random_keys_are_checked_on_the_scenario_the_set_gives():
    """A stuck fault set over the base's loss: its thrust may be varied, a k may not."""
    stuck = {'name': 'stuck', 'base': 'paper_fig4_ftsmc',
             'set': {'faults': [{'rotor': 1, 'kind': 'stuck', 'thrust': 1.2, 'start': 2.0}]},
             'random': {'n': 2, 'vary': {'faults.0.thrust': {'uniform': [0.8, 2.0]}}}}
    campaign = parse_campaign(stuck, 'test')
    assert [s.faults[0].kind for s in campaign.scenarios()] == ['stuck', 'stuck']
    stuck['random']['vary'] = {'faults.0.k': {'uniform': [0.5, 0.9]}}
    with pytest.raises(ConfigError, match='unknown key for kind stuck'):
        parse_campaign(stuck, 'test')


BAD = [
    ({'wind': 1}, 'wind', 'unknown key'),
    ({'base': 'no_such_scenario'}, 'base', 'no such scenario'),
    ({'grid': {'faults.3.k': [0.5]}}, 'grid.faults.3.k', r"no 'faults.3' .*it has 1 entries"),
    ({'grid': {'wind.x': [0.5]}}, 'grid.wind.x', "no 'wind' in the base scenario"),
    ({'grid': {'faults.0.k': []}}, 'grid.faults.0.k', 'non-empty list'),
    ({'grid': {'faults.0.k': [1.0, 1.5]}}, 'faults[0].k', r'within \[0, 1\]'),
    ({'set': {'duration': -1.0}}, 'duration', '> 0'),
    ({'grid': {'plant.weight': [1.0]}}, 'plant.weight', 'unknown vehicle parameter'),
    ({'random': {'n': 3, 'vary': {'plant.mass': {'uniform': [0.7, 0.6]}}}},
     'random.vary.plant.mass.uniform', 'low < high'),
    ({'random': {'n': 3, 'vary': {'plant.mass': {'normal': [0.65, 0.0]}}}},
     'random.vary.plant.mass.normal', 'std > 0'),
    ({'random': {'n': 3, 'vary': {'faults.0.rotor': {'integers': [4, 1]}}}},
     'random.vary.faults.0.rotor.integers', 'low <= high'),
    ({'random': {'n': 3, 'vary': {'plant.mass': {'beta': [1, 2]}}}},
     'random.vary.plant.mass', "unknown distribution 'beta'"),
    ({'random': {'n': 3, 'vary': {'faults.0.rotor': {'choice': []}}}},
     'random.vary.faults.0.rotor.choice', 'non-empty list'),
    ({'random': {'n': 0, 'vary': {'plant.mass': {'uniform': [0.6, 0.7]}}}}, 'random.n',
     'integer >= 1'),
    ({'random': {'n': 2, 'vary': {'faults.0.rotor': {'choice': [1, 7]}}}}, 'faults[0].rotor',
     r'integer 1\.\.4, got 7'),
    ({'random': {'n': 200, 'seed': 3, 'vary': {'plant.mass': {'normal': [0.65, 0.3]}}}},
     None, None),
    ({'grid': {'plant.mass': [0.6]}, 'set': {'plant.mass': 0.7}}, 'plant.mass',
     'given more than once'),
]


@pytest.mark.parametrize('changes, key, reason', BAD, ids=[str(c[0])[:60] for c in BAD])
def test_bad_campaigns_are_refused_naming_the_key(changes, key, reason):
    if key is None:      # a normal's tail the scenario refuses surfaces with its run
        c = campaign(**changes)
        bad = [run for run in c.runs() if run.values['plant.mass'] <= 0.0]
        with pytest.raises(ConfigError, match='plant.mass: must be > 0') as info:
            c.scenario(bad[0])
        assert info.value.source == f'c.yaml run {bad[0].run_id}'
        return
    with pytest.raises(ConfigError, match=reason) as info:
        campaign(**changes)
    assert info.value.key == key
    assert info.value.source.startswith('c.yaml')


@pytest.mark.slow
def test_a_bad_campaign_is_one_line_and_exit_2(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('name: bad\nbase: paper_fig4_dsf\ngrid: {faults.0.q: [1]}\n')
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'campaign', str(path),
                           '--out', str(tmp_path / 'out')], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and 'faults' in lines[0], done.stderr
    assert not (tmp_path / 'out').exists()


def test_a_random_key_of_a_choice_keeps_its_values_types():
    runs = campaign(random={'n': 50, 'seed': 1, 'vary': {
        'controller.name': {'choice': ['ftsmc', 'aftsmc']}}}, grid=None).runs()
    names = {run.values['controller.name'] for run in runs}
    assert names == {'ftsmc', 'aftsmc'}
    counts = np.array([sum(run.values['controller.name'] == n for run in runs) for n in names])
    assert counts.min() >= 15


def test_resuming_into_parts_with_other_columns_is_refused(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from quad_ftc_ros.campaigns.engine import claim_output, results_dir, run_campaign
    from quad_ftc_ros.core.errors import QuadFtcError

    c = campaign()
    out = tmp_path / 'out'
    claim_output(c, out, resume=False)
    # a part an earlier version wrote: one run's row without the recoverable column
    pq.write_table(pa.table({'run_id': ['c0r0'], 'status': ['ok']}),
                   results_dir(out) / 'part-c0r0-old.parquet')
    with pytest.raises(QuadFtcError, match='no column .*recoverable.* earlier version'):
        run_campaign(c, out, None, resume=True)
