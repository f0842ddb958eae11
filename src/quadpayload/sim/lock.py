"""One writer per output folder: ``quadpayload run``, ``sweep`` and ``study`` (and
:meth:`Result.save`, :func:`run_sweep`, :func:`run_field_study`) hold an exclusive ``flock`` on
``DIR/.quadpayload.lock`` while they write DIR, and a second writer is refused at once.

The kernel drops a ``flock`` when its process ends, however it ends, so a killed command never
leaves a stale lock: the file it leaves behind holds no lock, and the next writer takes it. The
file is removed when its holder lets go. Within one process the lock is re-entrant for the
thread that holds it (a command holds it from the start, the library's writers inside again).
"""

from __future__ import annotations

import errno
import os
import threading
from contextlib import contextmanager
from pathlib import Path

LOCK = ".quadpayload.lock"

# errors of a filesystem that has no flock (some network filesystems): write unlocked there
_NO_LOCKS = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS)


class FolderBusy(Exception):
    """Another process (or another thread of this one) is writing the folder."""


_held: dict[str, tuple[int, int | None, int]] = {}   # folder -> (thread, fd, depth)
_guard = threading.Lock()


@contextmanager
def folder_lock(folder: str | Path):
    """Hold ``folder``'s writer lock (the folder must exist). Raises :class:`FolderBusy` while
    another process or thread holds it, and an ``OSError`` naming the folder when it cannot be
    written (read-only, no permission, full)."""
    folder = Path(folder)
    key = os.path.realpath(folder)
    me = threading.get_ident()
    with _guard:
        owner = _held.get(key)
        if owner is not None and owner[0] != me:
            raise FolderBusy(f"{folder}: another thread of this process is writing this folder")
        if owner is None:
            _held[key] = (me, _acquire(folder), 1)
        else:
            _held[key] = (me, owner[1], owner[2] + 1)
    try:
        yield
    finally:
        with _guard:
            thread, fd, depth = _held[key]
            if depth > 1:
                _held[key] = (thread, fd, depth - 1)
            else:
                del _held[key]
                _release(folder, fd)


def _acquire(folder: Path) -> int | None:
    import fcntl

    path = folder / LOCK
    for _ in range(100):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(folder)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _read_pid(fd)
            os.close(fd)
            who = f"another quadpayload process (pid {pid})" if pid else "another process"
            raise FolderBusy(f"{folder}: {who} is writing this folder; wait for it to end or "
                             f"use another folder") from None
        except OSError as exc:
            os.close(fd)
            if exc.errno in _NO_LOCKS:
                return None
            raise OSError(exc.errno, exc.strerror, str(folder)) from None
        # the previous holder removes the file as it lets go: a lock on a file no longer at
        # that path guards nothing, so take the new one
        try:
            same = os.path.samestat(os.stat(path), os.fstat(fd))
        except FileNotFoundError:
            same = False
        if same:
            try:   # the pid, for the message of a writer refused
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            except OSError as exc:   # a full disk: refused before anything runs
                _release(folder, fd)
                raise OSError(exc.errno, exc.strerror, str(folder)) from None
            return fd
        os.close(fd)
    raise FolderBusy(f"{folder}: cannot take the folder's lock {path}")


def _read_pid(fd: int) -> int | None:
    try:
        return int(os.pread(fd, 32, 0).decode().strip() or 0) or None
    except (OSError, ValueError):
        return None


def _release(folder: Path, fd: int | None) -> None:
    if fd is None:
        return
    try:
        (folder / LOCK).unlink(missing_ok=True)   # before letting go: see _acquire
    except OSError:
        pass
    os.close(fd)
