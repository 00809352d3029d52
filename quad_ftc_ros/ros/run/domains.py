"""Private ROS domains: a ROS_DOMAIN_ID per run that no other run or live process is on, and
the environment that keeps every process of a run on it and on loopback."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
import random
import tempfile

from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.params import config_dir

DOMAIN_IDS = range(1, 101)
LOCK_DIR = Path(tempfile.gettempdir()) / 'quad_ftc_ros'
MAX_DOMAIN_ID = 232          # the largest domain Fast DDS maps to valid ports


def processes_on_domain(domain: int) -> list[int]:
    """PIDs of live processes (but this one) whose environment has ROS_DOMAIN_ID=domain."""
    wanted = f'ROS_DOMAIN_ID={domain}'.encode()
    pids = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            state = (entry / 'stat').read_text().rsplit(')', 1)[-1].split()[0]
        except OSError:
            continue
        if wanted in environ and state != 'Z':
            pids.append(int(entry.name))
    return pids


def _lock_file(domain: int):
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    return open(LOCK_DIR / f'domain-{domain}.lock', 'w')


class DomainLease:
    """A ROS_DOMAIN_ID no other run holds (a file lock per id) and no live process is on.

    The second test keeps a run off a domain where processes of an earlier run that were never
    stopped are still alive, and would answer its messages.
    """

    def __init__(self) -> None:
        ids = list(DOMAIN_IDS)
        random.shuffle(ids)
        for domain in ids:
            handle = _lock_file(domain)
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            if processes_on_domain(domain):
                handle.close()
                continue
            self.domain, self._handle = domain, handle
            return
        raise QuadFtcError(f'all ROS domain ids {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} '
                           'are held by other runs')

    def release(self) -> None:
        """Give the id back."""
        self._handle.close()


class FixedDomain:
    """A ROS_DOMAIN_ID chosen by the user (to meet an outside source).

    Where it can, it holds a shared lock on the id, so that no private run picks it meanwhile.
    """

    def __init__(self, domain: int) -> None:
        if not 0 <= domain <= MAX_DOMAIN_ID:
            raise QuadFtcError(f'--domain {domain}: must be within 0..{MAX_DOMAIN_ID}')
        self.domain = domain
        self._handle = _lock_file(domain)
        try:
            fcntl.flock(self._handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:     # whoever holds it chose this domain for us
            pass

    def release(self) -> None:
        """Give the shared lock back."""
        self._handle.close()


def ros_environment(domain: int, log_dir: Path) -> dict[str, str]:
    """Environment of every process of a run: DDS on loopback, a private domain, and our Fast
    DDS defaults (msg_configs/fastdds.xml) unless the caller names a profiles file."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_LOG_DIR=str(log_dir), PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
    env.pop('ROS_STATIC_PEERS', None)
    profiles = config_dir() / 'fastdds.xml'
    if profiles.is_file():
        env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(profiles))
    return env


