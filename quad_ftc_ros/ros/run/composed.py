"""Every node of the graph in one process on one executor (``quad-ftc run --composed``).

Still separate nodes on real topics through DDS, still recorded: only the process boundaries
go, and with them most of the messaging cost. Usage:

    python -m quad_ftc_ros.ros.run.composed NODE... --ros-args --params-file FILE

NODE is any node of the graph (quad_ftc_ros.ros.graph), built in the graph's start order. The
process ends when the nodes that finish a run (those of them it hosts) have finished.
"""

from __future__ import annotations

import importlib
import sys

from rclpy.utilities import remove_ros_args

from quad_ftc_ros.core.errors import EXIT_BAD_INPUT
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.nodes.main import spin_nodes


def node_class(spec: graph.NodeSpec):
    """The node class a graph entry names."""
    return getattr(importlib.import_module(spec.module), spec.node_class)


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    names = remove_ros_args(argv)[1:]
    unknown = [name for name in names if name not in graph.BY_NAME]
    if unknown or not names:
        print(f'[composed] error: nodes {unknown or "none"}: choose from '
              f'{", ".join(graph.BY_NAME)}', file=sys.stderr, flush=True)
        return EXIT_BAD_INPUT
    ordered = [spec for spec in graph.NODES if spec.name in names]
    return spin_nodes([node_class(spec) for spec in ordered], argv,
                     finishers=[spec.name for spec in ordered if spec.finishes])


if __name__ == '__main__':
    sys.exit(main())
