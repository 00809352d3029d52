"""ament_python packaging: colcon and pip install the same nodes, configs and executables.

The nodes, their modules and executables come from the graph declaration
(quad_ftc_ros/ros/graph.py), read here before anything is installed.
"""

import importlib.util
from pathlib import Path
import sys

from setuptools import find_packages, setup

HERE = Path(__file__).parent
GRAPH = HERE / 'quad_ftc_ros' / 'ros' / 'graph.py'
_spec = importlib.util.spec_from_file_location('_graph', GRAPH)
graph = sys.modules['_graph'] = importlib.util.module_from_spec(_spec)   # dataclasses ask
_spec.loader.exec_module(graph)
PACKAGE = graph.PACKAGE
SHIM = """#!/bin/sh
# ros2 run {package} {exe}: start the node with the Python of this install prefix.
prefix=$(cd "$(dirname "$0")/../.." && pwd)
python="$prefix/bin/python3"
[ -x "$python" ] || python=python3
exec "$python" -m {module} "$@"
"""


def ros2_run_shims():
    """lib/<pkg>/<exe> for a pip install (pip puts console scripts in bin/, ros2 run looks in
    lib/<pkg>/): one small shell script per node, written into build/ from the graph."""
    folder = HERE / 'build' / 'ros2_run'
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for spec in graph.NODES:
        path = folder / spec.name
        path.write_text(SHIM.format(package=PACKAGE, exe=spec.name, module=spec.module))
        path.chmod(0o755)
        paths.append(str(path.relative_to(HERE)))
    return paths


def config_files():
    """msg_configs/ as it is (YAML, the Fast DDS XML, the Foxglove layout), under
    share/quad_ftc_ros/msg_configs/."""
    entries = {}
    files = [path for pattern in ('*.yaml', '*.xml', '*.json')
             for path in (HERE / 'msg_configs').rglob(pattern)]
    for path in sorted(files):
        folder = Path('share', PACKAGE, path.parent.relative_to(HERE))
        entries.setdefault(str(folder), []).append(str(path.relative_to(HERE)))
    return list(entries.items())


setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'lib/{PACKAGE}', ros2_run_shims()),
        *config_files(),
    ],
    python_requires='>=3.10',
    install_requires=[
        'ros-jazzy-rclpy[fastrtps]',
        'ros-jazzy-nav-msgs',
        'ros-jazzy-geometry-msgs',
        'ros-jazzy-sensor-msgs',
        'ros-jazzy-std-msgs',
        'ros-jazzy-rosgraph-msgs',
        'ros-jazzy-visualization-msgs',
        'ros-jazzy-diagnostic-msgs',
        'ros-jazzy-ament-index-python',
        'numpy',
        'scipy',
        # the inertial EKF's arithmetic, compiled (core/state_estimators/kernels.py)
        'numba',
        'pyyaml',
        'rosbags>=0.11',
        'mcap',
        'mcap-ros2-support',
        'matplotlib',
        # campaigns: the `dask scheduler` / `dask worker` commands come with them
        'dask[distributed]',
        'pyarrow',
        # the live view (quad-ftc run --live): a Foxglove WebSocket server
        'foxglove-sdk',
        # PX4 flight logs (quad-ftc import): PX4's own ULog reader
        'pyulog',
    ],
    # colcon and its ROS extensions: the tests build a workspace with them; ruff and
    # import-linter: the tests run the linter and the layer contract (pyproject.toml).
    extras_require={'test': ['pytest', 'colcon-core', 'colcon-ros', 'colcon-python-setup-py',
                             'colcon-bash', 'ros-jazzy-ament-package', 'ruff',
                             'import-linter']},
    zip_safe=True,
    maintainer='quad_ftc_ros maintainers',
    description='Fault-tolerant SMC of a quadrotor with delayed feedback, as a ROS 2 graph',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'quad-ftc = quad_ftc_ros.cli:main',
            *graph.console_scripts(),
        ],
    },
)
