"""ament_python packaging: colcon and pip install the same nodes, configs and executables."""

from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = 'quad_ftc_ros'
NODES = ('plant', 'delay', 'fault_injector', 'smc_controller', 'recorder')
HERE = Path(__file__).parent


def config_files():
    """msg_configs/ as it is, under share/quad_ftc_ros/msg_configs/."""
    entries = {}
    files = [*(HERE / 'msg_configs').rglob('*.yaml'), *(HERE / 'msg_configs').rglob('*.xml')]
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
        # pip puts console scripts in bin/; these shims give `ros2 run` its lib/<pkg>/<exe>.
        (f'lib/{PACKAGE}', [f'resource/ros2_run/{node}' for node in NODES]),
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
        'ros-jazzy-ament-index-python',
        'numpy',
        'scipy',
        'pyyaml',
        'rosbags>=0.11',
        'mcap',
        'mcap-ros2-support',
        'matplotlib',
    ],
    extras_require={'test': ['pytest']},
    zip_safe=True,
    maintainer='quad_ftc_ros maintainers',
    description='Fault-tolerant SMC of a quadrotor with delayed feedback, as a ROS 2 graph',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'quad-ftc = quad_ftc_ros.cli:main',
            'plant = quad_ftc_ros.nodes.plant:main',
            'delay = quad_ftc_ros.nodes.delay:main',
            'fault_injector = quad_ftc_ros.nodes.fault_injector:main',
            'smc_controller = quad_ftc_ros.nodes.smc_controller:main',
            'recorder = quad_ftc_ros.bag.recorder:main',
        ],
    },
)
