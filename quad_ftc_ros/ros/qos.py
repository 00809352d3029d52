"""QoS profiles of the graph's topics, from a topic map's QosSpec."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from quad_ftc_ros.ros.topics import QosSpec


def qos_profile(spec: QosSpec) -> QoSProfile:
    """The rclpy QoS profile of a topic map's QosSpec."""
    return QoSProfile(
        reliability=(ReliabilityPolicy.RELIABLE if spec.reliability == 'reliable'
                     else ReliabilityPolicy.BEST_EFFORT),
        history=HistoryPolicy.KEEP_ALL if spec.history == 'keep_all' else HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        durability=(DurabilityPolicy.VOLATILE if spec.durability == 'volatile'
                    else DurabilityPolicy.TRANSIENT_LOCAL))


# Nothing may be lost: reliable and KEEP_ALL (the QosSpec defaults), so a reader that falls
# behind (the recorder on a busy machine) slows its writer instead of losing old samples.
CONTRACT_QOS = qos_profile(QosSpec())


