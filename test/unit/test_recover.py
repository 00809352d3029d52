"""Recovery of a bag the recorder did not close: any folder with one .mcap, whatever its name
(a folder copied off a full disk under another name), or the .mcap itself; info says what to do."""

from __future__ import annotations

import shutil

import pytest

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.cli import main
from quad_ftc_ros.ros.run.golden import golden_dir

GOLDEN = golden_dir() / 'paper_fig4_dsf'


def truncated_copy(tmp_path, folder_name: str, keep: float = 0.6):
    """The golden bag's .mcap cut at ``keep`` of its size, alone in a folder of another name
    (its metadata.yaml left behind, as when the recorder is killed)."""
    folder = tmp_path / folder_name
    folder.mkdir()
    source = GOLDEN / 'paper_fig4_dsf.mcap'
    data = source.read_bytes()
    target = folder / source.name
    target.write_bytes(data[:int(len(data) * keep)])
    return folder, target


@pytest.mark.parametrize('given', ['folder', 'mcap'])
def test_a_renamed_folder_recovers_from_its_one_mcap(tmp_path, capsys, given):
    folder, mcap = truncated_copy(tmp_path, 'copied_off_the_disk')
    assert main(['info', str(folder)]) == 1
    assert f'`quad-ftc recover {folder}` rebuilds what was written' in capsys.readouterr().out
    assert main(['recover', str(folder if given == 'folder' else mcap)]) == 0
    out = capsys.readouterr().out
    assert out.startswith('recovered ') and f'into {folder} (marked incomplete)' in out
    data = read_bag(folder)
    counts = data.counts()
    assert 0 < counts['/quad/odom'] < 4000 and set(counts) >= {'/quad/odom', '/clock'}
    assert (folder / 'paper_fig4_dsf.mcap.partial').is_file()
    assert main(['info', str(folder)]) == 0
    assert 'Complete:     no' in capsys.readouterr().out


def test_info_says_why_a_bag_cannot_be_recovered(tmp_path, capsys):
    folder, _ = truncated_copy(tmp_path, 'early', keep=0.001)    # no chunk reached the disk
    assert main(['info', str(folder)]) == 1
    assert 'holds no complete chunk' in capsys.readouterr().out
    two = tmp_path / 'two'
    shutil.copytree(folder, two)
    (two / 'paper_fig4_dsf.mcap').rename(two / 'a.mcap')
    shutil.copy(two / 'a.mcap', two / 'b.mcap')
    assert main(['info', str(two)]) == 1
    assert f'holds 2 .mcap files (a.mcap, b.mcap); name the one to recover: quad-ftc recover ' \
        f'{two / "a.mcap"}' in capsys.readouterr().out
    assert main(['recover', str(two)]) == 2
    assert 'name the one to recover' in capsys.readouterr().err


def test_a_cut_short_mcap_beside_its_metadata_is_recovered(tmp_path, capsys):
    """A copy that stopped half way keeps the metadata.yaml of the whole bag: info says the
    .mcap is cut short and to recover it, and recover does."""
    folder, _ = truncated_copy(tmp_path, 'half_copied')
    shutil.copy(GOLDEN / 'metadata.yaml', folder / 'metadata.yaml')
    assert main(['info', str(folder)]) == 1
    out = capsys.readouterr().out
    assert 'Complete:     no: the recorder did not close it (paper_fig4_dsf.mcap is cut short ' \
        '(no MCAP footer))' in out and f'`quad-ftc recover {folder}`' in out, out
    assert main(['recover', str(folder)]) == 0
    assert 'marked incomplete' in capsys.readouterr().out
    data = read_bag(folder)
    assert 0 < data.counts()['/quad/odom'] < 4000
    assert data.custom_data['quad_ftc_ros.complete'] == 'false'
    assert main(['info', str(folder)]) == 0                 # the rebuilt bag is closed
    assert main(['recover', str(folder)]) == 2              # and there is nothing more to do
    assert 'nothing to recover' in capsys.readouterr().err


def test_a_complete_bag_needs_no_recovery():
    from quad_ftc_ros.bags.recover import needs_recovery

    assert not needs_recovery(GOLDEN)


def test_replay_refuses_a_recovered_bag(tmp_path, capsys):
    """A node answering the steps a partial recording has would pass on part of a run."""
    folder, _ = truncated_copy(tmp_path, 'killed')
    assert main(['recover', str(folder)]) == 0
    steps = read_bag(folder).counts()['/quad/control_effort']
    capsys.readouterr()
    assert main(['replay', str(folder), '--node', 'smc_controller']) == 2
    err = capsys.readouterr().err
    # (the truncated copy has no sidecar, so no scenario to count the steps it should have)
    assert err == (f'quad-ftc replay: error: {folder}: an incomplete recording ({steps} steps; '
                   'its recorder did not close it): replay compares complete runs only\n'), err
