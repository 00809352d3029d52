"""Per-rotor vectors as sensor_msgs/JointState (thrusts, the fault state, fault estimates, a
stuck rotor's thrust) and the efforts as a wrench."""

from __future__ import annotations

from typing import Sequence

from geometry_msgs.msg import WrenchStamped
import numpy as np
from sensor_msgs.msg import JointState

from quad_ftc_ros.bags.messages import ns_from_time
from quad_ftc_ros.core.errors import plain
from quad_ftc_ros.core.estimators.base import DECISIONS
from quad_ftc_ros.ros.conversions.common import (
    BODY_FRAME,
    MessageError,
    ROTOR_NAMES,
    set_stamp,
    WORLD_FRAME,
)


def _rotor_joint_state(stamp_ns: int, out: JointState | None) -> JointState:
    """``out`` (named rotor_1..rotor_4 in base_link if it is not yet), or a new JointState
    so named, stamped."""
    if out is None:
        out = JointState()
    if list(out.name) != list(ROTOR_NAMES):
        out.name = list(ROTOR_NAMES)
        out.header.frame_id = BODY_FRAME
    set_stamp(out.header.stamp, stamp_ns)
    return out


def joint_state_from_thrusts(thrusts: Sequence[float], stamp_ns: int,
                             out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState with effort = F1..F4 [N] for rotor_1..rotor_4."""
    out = _rotor_joint_state(stamp_ns, out)
    out.effort = [float(f) for f in thrusts]
    return out


def fault_state_message(effectiveness: Sequence[float], stamp_ns: int,
                        out: JointState | None = None, stuck=None) -> JointState:
    """sensor_msgs/JointState for rotor_1..4: position = k_1..k_4 (Delta's diagonal, 0 for a
    stuck rotor); effort = the stuck thrusts [N], nan where not stuck, or empty when no rotor
    is stuck (as every fault state was before stuck rotors existed)."""
    out = _rotor_joint_state(stamp_ns, out)
    out.position = [float(k) for k in effectiveness]
    out.effort = [] if stuck is None else [float(f) for f in stuck]
    return out


def fault_state_from_message(msg: JointState) -> tuple[int, np.ndarray, np.ndarray | None]:
    """(stamp [ns], k_1..k_4, stuck thrusts or None) of a fault_state_message; raises
    MessageError if unusable."""
    if len(msg.position) != 4:
        raise MessageError(f'position has {len(msg.position)} entries, expected 4')
    k = np.array(msg.position, dtype=float)
    if not np.all(np.isfinite(k)):
        raise MessageError('position is not finite')
    if len(msg.effort) not in (0, 4):
        raise MessageError(f'effort has {len(msg.effort)} entries, expected 0 or 4')
    stuck = np.array(msg.effort, dtype=float) if len(msg.effort) else None
    if stuck is not None and (np.any(np.isinf(stuck)) or np.any(stuck < 0.0)):
        raise MessageError('effort (stuck thrusts) must be >= 0 N or nan')
    return ns_from_time(msg.header.stamp), k, stuck


def wrench_from_force(force: Sequence[float], stamp_ns: int,
                      out: WrenchStamped | None = None) -> WrenchStamped:
    """WrenchStamped in world: force = the disturbance [N], torque zero."""
    if out is None:
        out = WrenchStamped()
        out.header.frame_id = WORLD_FRAME
    set_stamp(out.header.stamp, stamp_ns)
    out.wrench.force.x, out.wrench.force.y, out.wrench.force.z = (float(f) for f in force)
    return out


def thrusts_from_joint_state(msg: JointState) -> np.ndarray:
    """F1..F4 [N] of a JointState in rotor order; raises MessageError if unusable."""
    if len(msg.effort) != 4:
        raise MessageError(f'effort has {len(msg.effort)} entries, expected 4')
    thrusts = np.array(msg.effort, dtype=float)
    if msg.name and list(msg.name) != ROTOR_NAMES:
        order = {name: i for i, name in enumerate(msg.name)}
        if set(order) != set(ROTOR_NAMES):
            raise MessageError(f'name {list(msg.name)} is not rotor_1..rotor_4')
        thrusts = thrusts[[order[name] for name in ROTOR_NAMES]]
    if not np.all(np.isfinite(thrusts)):
        raise MessageError('effort is not finite')
    return thrusts


def wrench_from_efforts(efforts: Sequence[float], arm_length: float, stamp_ns: int,
                        out: WrenchStamped | None = None) -> WrenchStamped:
    """WrenchStamped: force.z = U1 [N]; torque = (l U2, l U3, U4) [N m] in base_link."""
    u1, u2, u3, u4 = (float(u) for u in efforts)
    if out is None:
        out = WrenchStamped()
        out.header.frame_id = BODY_FRAME
    set_stamp(out.header.stamp, stamp_ns)
    out.wrench.force.z = u1
    out.wrench.torque.x = arm_length * u2
    out.wrench.torque.y = arm_length * u3
    out.wrench.torque.z = u4
    return out


def fault_estimate_message(estimate, stamp_ns: int, out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState for rotor_1..4: position = k_hat, effort = its 1-sigma,
    velocity = the decision code (0 healthy, 1 loss of effectiveness, 2 stuck)."""
    out = _rotor_joint_state(stamp_ns, out)
    out.position = [float(k) for k in estimate.k_hat]
    out.effort = [float(s) for s in estimate.std]
    out.velocity = [float(code) for code in estimate.decision]
    return out


def fault_estimate_from_message(msg: JointState) -> tuple[int, np.ndarray, np.ndarray]:
    """(stamp [ns], k_hat, the decision codes) of a fault_estimate_message; raises
    MessageError if unusable."""
    if len(msg.position) != 4 or len(msg.velocity) != 4:
        raise MessageError(f'position and velocity have {len(msg.position)} and '
                           f'{len(msg.velocity)} entries, expected 4 each')
    k_hat = np.array(msg.position, dtype=float)
    if not np.all(np.isfinite(k_hat)) or np.any(k_hat < 0.0) or np.any(k_hat > 1.0):
        raise MessageError('position (k_hat) must be finite and within [0, 1]')
    codes = np.array(msg.velocity, dtype=float)
    if not np.all(np.isin(codes, DECISIONS)):
        raise MessageError(f'velocity (the decisions) {plain(codes)}: each must be one of '
                           f'{", ".join(map(str, DECISIONS))}')
    return ns_from_time(msg.header.stamp), k_hat, codes.astype(np.int64)


def stuck_thrust_message(stuck, stamp_ns: int, out: JointState | None = None) -> JointState:
    """sensor_msgs/JointState for rotor_1..4: effort = the estimated thrust [N] of each rotor
    declared stuck, nan elsewhere (published with each estimate that declares one)."""
    out = _rotor_joint_state(stamp_ns, out)
    out.effort = [float(f) for f in stuck]
    return out


def stuck_thrust_from_message(msg: JointState) -> tuple[int, np.ndarray]:
    """(stamp [ns], the stuck thrusts [N], nan where not stuck) of a stuck_thrust_message;
    raises MessageError if unusable."""
    if len(msg.effort) != 4:
        raise MessageError(f'effort has {len(msg.effort)} entries, expected 4')
    stuck = np.array(msg.effort, dtype=float)
    if np.any(np.isinf(stuck)) or np.any(stuck < 0.0) or np.all(np.isnan(stuck)):
        raise MessageError(f'effort (stuck thrusts) {plain(stuck)}: each must be >= 0 N or '
                           'nan, and one a thrust')
    return ns_from_time(msg.header.stamp), stuck
