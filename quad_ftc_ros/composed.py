"""Every node of the graph in one process on one executor (``quad-ftc run --composed``).

Still separate nodes on real topics through DDS, still recorded: only the process boundaries
go, and with them most of the messaging cost. Usage:

    python -m quad_ftc_ros.composed NODE... --ros-args --params-file FILE

NODE is any of recorder, delay, fault_injector, smc_controller, plant (built in that order).
The process ends when the plant and the recorder (those of them it hosts) have finished.
"""

from __future__ import annotations

import sys

from rclpy.utilities import remove_ros_args

from quad_ftc_ros.bag.recorder import RecorderNode
from quad_ftc_ros.nodes.common import EXIT_BAD_INPUT, run_nodes
from quad_ftc_ros.nodes.delay import DelayNode
from quad_ftc_ros.nodes.fault_injector import FaultInjectorNode
from quad_ftc_ros.nodes.plant import PlantNode
from quad_ftc_ros.nodes.smc_controller import SmcControllerNode

NODE_CLASSES = {'recorder': RecorderNode, 'delay': DelayNode,
                'fault_injector': FaultInjectorNode, 'smc_controller': SmcControllerNode,
                'plant': PlantNode}
FINISHERS = ('plant', 'recorder')


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    names = remove_ros_args(argv)[1:]
    unknown = [name for name in names if name not in NODE_CLASSES]
    if unknown or not names:
        print(f'[composed] error: nodes {unknown or "none"}: choose from '
              f'{", ".join(NODE_CLASSES)}', file=sys.stderr, flush=True)
        return EXIT_BAD_INPUT
    ordered = [name for name in NODE_CLASSES if name in names]
    return run_nodes([NODE_CLASSES[name] for name in ordered], argv,
                     finishers=[name for name in FINISHERS if name in ordered])


if __name__ == '__main__':
    sys.exit(main())
