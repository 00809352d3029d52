"""Fast DDS shared-memory files left in /dev/shm by processes that died without cleaning up.

A live participant maps its segment and the port segments it uses, and keeps its ``_el`` lock
files open. So such a file that no live process maps or has open belongs to nobody and can go:
what ``fastdds shm clean`` does, decided from /proc instead of guessed. A port's semaphore
(``sem.fastrtps_portN_mutex``) is opened only while it is used, so it follows its port
segment: it goes when that segment is unused or gone.
"""

from __future__ import annotations

import os
from pathlib import Path
import time

SHM = Path('/dev/shm')
MARK = 'fastrtps_'
MIN_AGE = 2.0   # [s] never touch a file this young: its creator may not have mapped it yet


def _in_use(shm: Path) -> set[str]:
    """Names of the files under ``shm`` that some live process maps or holds open."""
    used: set[str] = set()
    prefix = str(shm) + '/'
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            for line in (proc / 'maps').read_text().splitlines():
                path = line.split(maxsplit=5)[-1] if line.count(' ') >= 5 else ''
                if path.startswith(prefix):
                    used.add(path[len(prefix):].removesuffix(' (deleted)'))
            for fd in (proc / 'fd').iterdir():
                target = os.readlink(fd)
                if target.startswith(prefix):
                    used.add(target[len(prefix):])
        except OSError:
            continue
    return used


def zombie_files(shm: Path = SHM) -> list[Path]:
    """Fast DDS files in ``shm`` that no live process uses."""
    if not shm.is_dir():
        return []
    now = time.time()
    candidates = []
    for path in shm.iterdir():
        try:
            old = now - path.stat().st_mtime >= MIN_AGE
        except OSError:
            continue
        if MARK in path.name and old:
            candidates.append(path)
    if not candidates:
        return []
    used = _in_use(shm)
    zombies = []
    for path in candidates:
        if path.name.startswith('sem.'):
            segment = path.name.removeprefix('sem.').removesuffix('_mutex')
            if segment not in used:
                zombies.append(path)
        elif path.name not in used:
            zombies.append(path)
    return zombies


def clean_zombie_segments(shm: Path = SHM) -> list[str]:
    """Remove every Fast DDS file nobody uses; return the names removed."""
    removed = []
    for path in zombie_files(shm):
        try:
            path.unlink()
            removed.append(path.name)
        except FileNotFoundError:
            pass
    return removed


def fastdds_files(shm: Path = SHM) -> set[str]:
    """Names of every Fast DDS file in /dev/shm now."""
    if not shm.is_dir():
        return set()
    return {p.name for p in shm.iterdir() if MARK in p.name}
