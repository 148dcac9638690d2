"""One elevator graph per ROS domain on this host: an exclusive lock file per domain.

DDS discovery (readiness.check_domain_free) finds a graph wherever discovery reaches, but only
once discovery has shown it, which on a loaded host has taken longer than any fixed window. The
lock needs no discovery: `launch` and a lone `elevator_dynamics` take it before they start
anything, and a second graph of the same user on the same host and domain is refused at once.
The kernel releases the lock when its holder exits, however it exits (flock(2)).
"""

import contextlib
import fcntl
import os
from pathlib import Path
import tempfile

from .readiness import GraphConflictError

_held_by_process = []


def lock_path(domain: str) -> Path:
    """Return the lock file of ROS domain `domain` for this user (in the temporary directory)."""
    return Path(tempfile.gettempdir()) / f'phobos_elevator_ros-{os.getuid()}' / \
        f'domain-{domain}.lock'


def _domain() -> str | None:
    domain = os.environ.get('ROS_DOMAIN_ID', '').strip() or '0'
    return domain if domain.isdigit() else None       # rclpy refuses any other value itself


def acquire() -> int | None:
    """Take this domain's lock; return its file descriptor.

    None when the domain is not a number (which rclpy refuses on its own); raises
    GraphConflictError naming its holder.
    """
    domain = _domain()
    if domain is None:
        return None
    path = lock_path(domain)
    path.parent.mkdir(mode=0o700, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 64, 0).decode(errors='replace').strip() or 'unknown'
        os.close(fd)
        raise GraphConflictError(
            'ROS_DOMAIN_ID', domain,
            f'another elevator graph is on this domain (process {holder} on this host holds '
            f'{path}): run each graph in its own ROS_DOMAIN_ID (README: "Several graphs at '
            'once")') from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, str(os.getpid()).encode(), 0)
    return fd


@contextlib.contextmanager
def held():
    """Yield this domain's lock for the duration of a `with` block."""
    fd = acquire()
    try:
        yield
    finally:
        if fd is not None:
            os.close(fd)


def hold_for_process() -> None:
    """Hold this domain's lock until the process exits."""
    fd = acquire()
    if fd is not None:
        _held_by_process.append(fd)
