"""The house in layers: the import contract and the linter hold, no module is in an import cycle,
and the ROS-free commands and library load no ROS package."""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

import grimp

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
ROS_PACKAGES = ('rclpy', 'rosidl_runtime_py', 'builtin_interfaces', 'diagnostic_msgs',
                'geometry_msgs', 'nav_msgs', 'rosgraph_msgs', 'sensor_msgs', 'std_msgs',
                'visualization_msgs')


def _ros_modules_after(code: str, packages=ROS_PACKAGES) -> list[str]:
    """The modules of ``packages`` (ROS's by default) in sys.modules after ``code`` runs in a
    fresh interpreter."""
    probe = (f'{code}\nimport json, sys\n'
             f'print(json.dumps(sorted(m for m in sys.modules '
             f'if m.split(".")[0] in {tuple(packages)!r})))')
    done = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                          cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_layer_contract_holds():
    done = subprocess.run([BIN / 'lint-imports', '--no-cache'], capture_output=True, text=True,
                          cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert 'Contracts: 3 kept, 0 broken.' in done.stdout


def test_ruff_is_clean():
    done = subprocess.run([BIN / 'ruff', 'check', '--no-cache', '--output-format', 'concise',
                           '.'], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]


def test_no_module_of_the_package_is_in_an_import_cycle():
    # Every import counts, those inside functions and under TYPE_CHECKING too.
    graph = grimp.build_graph('quad_ftc_ros', cache_dir=None)
    modules = sorted(graph.modules)
    edges = {m: graph.find_modules_directly_imported_by(m) & graph.modules for m in modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(module: str) -> None:          # Tarjan's strongly connected components
        index[module] = low[module] = counter[0]
        counter[0] += 1
        stack.append(module)
        on_stack.add(module)
        for target in edges[module]:
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in on_stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(modules)))
    for module in modules:
        if module not in index:
            visit(module)
    assert len(modules) > 60            # the walk saw the package, not an empty graph
    assert cycles == []


def test_help_and_sim_load_no_ros():
    for argv in (['--help'], ['sim', '--help']):
        code = ('import contextlib, io, sys\n'
                'from quad_ftc_ros.cli import main\n'
                f'sys.argv = ["quad-ftc", *{argv!r}]\n'
                'with contextlib.redirect_stdout(io.StringIO()):\n'
                '    try:\n        main()\n    except SystemExit:\n        pass')
        assert _ros_modules_after(code) == [], argv
    code = ('import contextlib, io\n'
            'from quad_ftc_ros.cli import main\n'
            'with contextlib.redirect_stdout(io.StringIO()):\n'
            '    assert main(["sim", "nominal"]) == 0')
    assert _ros_modules_after(code) == []


def test_numba_is_loaded_only_where_the_inertial_ekf_runs():
    """numba's import costs ~0.3 s and ~145 MB (docs/SPEED.md): `quad-ftc --help` and a
    simulation on the true state go without it; a simulation with the inertial EKF loads it."""
    def loaded(argv) -> bool:
        code = ('import contextlib, io\n'
                'from quad_ftc_ros.cli import main\n'
                'with contextlib.redirect_stdout(io.StringIO()):\n'
                f'    try:\n        main({argv!r})\n    except SystemExit:\n        pass')
        return _ros_modules_after(code, ('numba',)) != []
    assert not loaded(['--help'])
    assert not loaded(['sim', 'nominal'])
    assert loaded(['sim', 'hover_fault_suite'])


def test_the_library_simulates_and_runs_a_campaign_chunk_without_ros():
    code = '''
import dataclasses
from quad_ftc_ros import api
from quad_ftc_ros.campaigns.engine import chunk_rows
scenario = dataclasses.replace(api.load_scenario('paper_fig4_dsf'), duration=1.0)
result = api.simulate(scenario)
assert result.state.shape == (200, 12)
campaign = api.load_campaign('robustness_mc')
runs = campaign.runs()[:2]
rows = chunk_rows(([(run.run_id, dataclasses.replace(campaign.scenario(run), duration=1.0))
                    for run in runs], api.load_model_config()))
assert [row['run_id'] for row in rows] == [run.run_id for run in runs]
'''
    assert _ros_modules_after(code) == []


def test_reports_render_from_a_bag_without_ros(tmp_path):
    code = f'''
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.metrics import bag_metrics
from quad_ftc_ros.reports import figures
bag = read_bag({str(REPO / 'bags' / 'golden' / 'paper_fig4_dsf')!r})
assert bag_metrics(bag, load_model_config()).max_tilt_deg > 0
assert figures.plot_bags([{str(REPO / 'bags' / 'golden' / 'paper_fig4_dsf')!r}], {str(tmp_path)!r})
'''
    assert _ros_modules_after(code) == []
