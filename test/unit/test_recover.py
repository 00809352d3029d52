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
