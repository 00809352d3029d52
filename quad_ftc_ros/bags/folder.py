"""The bag folder of a run, checked before any node starts: it can be created and written in,
and its file system has room for what the run will record."""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import tempfile
from typing import Mapping, Sequence

from quad_ftc_ros.core.errors import QuadFtcError

# Serialized size of one message of each role as the nodes publish it [B] (a test checks them
# against the conversions' messages).
ROLE_BYTES = {'clock': 12, 'state_in': 724, 'state_delayed': 724, 'effort': 76,
              'thrust_cmd': 132, 'thrust_applied': 132, 'fault_state': 132, 'markers': 1192,
              'reference': 0, 'disturbance': 72, 'diagnostics': 0,
              'fault_estimate': 168, 'fault_stuck_thrust': 0, 'imu': 324, 'mocap': 84,
              'sensors_sent': 84, 'state_estimate': 724}
MCAP_OVERHEAD = 48     # [B] per message: its record header and its entry in the chunk index
ZSTD_RATIO = 0.25      # compressed / raw, on the safe side (the golden bags: 0.18)


def estimate_bag_bytes(steps: int, per_step_roles: Sequence[str],
                       decimated: Mapping[str, int], compression: str,
                       samples: Mapping[str, float] | None = None) -> int:
    """What a run of ``steps`` writes: one message per step on each per-step role, one every
    N steps on each decimated role (role -> N, 0: none), ``samples`` (role -> messages per
    step) on the sensor suite's."""
    raw = steps * sum(ROLE_BYTES[role] + MCAP_OVERHEAD for role in per_step_roles)
    raw += int(steps * sum(per_step * (ROLE_BYTES[role] + MCAP_OVERHEAD)
                           for role, per_step in (samples or {}).items()))
    raw += sum(-(-steps // every) * (ROLE_BYTES[role] + MCAP_OVERHEAD)
               for role, every in decimated.items() if every)
    return int(raw * (ZSTD_RATIO if compression == 'zstd' else 1.0))


def check_bag_folder(bag: Path, needed: int) -> None:
    """Refuse, in one line, a bag folder that exists, cannot be created or written in, or whose
    file system has less free space than ``needed`` bytes."""
    if bag.exists():
        raise QuadFtcError(f'--bag {bag}: already exists; choose a new folder')
    parent = bag.parent
    existing = next(folder for folder in (parent, *parent.parents) if folder.exists())
    if not existing.is_dir():
        raise QuadFtcError(f'--bag {bag}: {existing} is a file, not a folder')
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise QuadFtcError(f'--bag {bag}: cannot create {parent} ({exc.strerror})') from None
    try:           # a real write: permissions, a read-only file system, /proc
        handle, probe = tempfile.mkstemp(dir=parent, prefix='.quad-ftc-probe-')
        os.close(handle)
        os.unlink(probe)
    except OSError as exc:
        raise QuadFtcError(f'--bag {bag}: cannot write in {parent} ({exc.strerror})') from None
    free = shutil.disk_usage(parent).free
    if free < needed:
        raise QuadFtcError(f'--bag {bag}: {parent} has {free / 1e6:.2f} MB free, the run '
                           f'records about {needed / 1e6:.2f} MB (--compression zstd: about a '
                           'quarter)')
