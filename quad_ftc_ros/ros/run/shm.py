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


def files_in_use(shm: Path = SHM) -> set[str]:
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


def zombie_files(shm: Path = SHM, *, min_age: float = MIN_AGE) -> list[Path]:
    """Fast DDS files in ``shm``, at least ``min_age`` s old, that no live process uses."""
    if not shm.is_dir():
        return []
    now = time.time()
    candidates = []
    for path in shm.iterdir():
        try:
            old = now - path.stat().st_mtime >= min_age
        except OSError:
            continue
        if MARK in path.name and old:
            candidates.append(path)
    if not candidates:
        return []
    used = files_in_use(shm)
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
    """Remove every Fast DDS file nobody uses; return the names removed.

    A segment that peers wrote into until a killed process's run stopped is young when the
    run ends: where an unused file is younger than MIN_AGE, wait until it is of age (at most
    MIN_AGE) and look again, so that it is not left behind."""
    removed = _remove(zombie_files(shm))
    if zombie_files(shm, min_age=0.0):         # unused, but too young to be sure yet
        time.sleep(MIN_AGE)
        removed += _remove(zombie_files(shm))
    return removed


def _remove(paths: list[Path]) -> list[str]:
    removed = []
    for path in paths:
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
