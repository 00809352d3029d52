"""The one conversion between the paper's vectors and ROS messages (REP 103 / REP 105),
one module per what it converts (common, state, rotors, sensors, diagnostics, markers, cdr); every
name is imported from here: ``conversions.odometry_from_state``.

Odometry: pose in ``world`` (ENU), orientation the quaternion of R = Rz(yaw) Ry(pitch) Rx(roll);
twist in ``base_link`` (FLU): linear = R^T (vx, vy, vz), angular = body rates (p, q, r).

The message builders take ``out=``, a message of their own making to fill again: a publisher
that keeps one saves building the nested message every step (rclpy serializes on publish, so
the object is free again right after).
"""

from quad_ftc_ros.bags.messages import ns_from_time  # noqa: F401  (stamps, both ways)
from quad_ftc_ros.ros.conversions.cdr import (  # noqa: F401
    cdr_bytes,
    DOUBLE,
    MarkersCdr,
    odometry_and_state_from_cdr,
    PRIMITIVE_DTYPES,
)
from quad_ftc_ros.ros.conversions.common import (  # noqa: F401
    BODY_FRAME,
    clock_message,
    message_class,
    MessageError,
    ROTOR_NAMES,
    time_from_ns,
    WORLD_FRAME,
)
from quad_ftc_ros.ros.conversions.diagnostics import (  # noqa: F401
    decision_diagnostics,
    failure_diagnostics,
)
from quad_ftc_ros.ros.conversions.markers import (  # noqa: F401
    BODY,
    BODY_SIZE,
    MARKER_NAMESPACE,
    markers_from_state,
    markers_message,
    ROTOR_DIAMETER,
)
from quad_ftc_ros.ros.conversions.rotors import (  # noqa: F401
    fault_estimate_from_message,
    fault_estimate_message,
    fault_state_from_message,
    fault_state_message,
    joint_state_from_thrusts,
    stuck_thrust_from_message,
    stuck_thrust_message,
    thrusts_from_joint_state,
    wrench_from_efforts,
    wrench_from_force,
)
from quad_ftc_ros.ros.conversions.sensors import (  # noqa: F401
    imu_message,
    imu_sample_from_message,
    mocap_sample_from_message,
    pose_message,
    SENSOR_COUNT_NAMES,
    sensors_sent_from_message,
    sensors_sent_message,
    UNIT_QUATERNION_TOLERANCE,
)
from quad_ftc_ros.ros.conversions.state import (  # noqa: F401
    odometry_from_estimate,
    odometry_from_state,
    pose_from_reference,
    position_std_of_odometry,
    reference_from_pose,
    state_from_odometry,
)
