"""One live writer per job: a lock file with the writer's pid beside the job's log.

A job whose Snakemake process was killed (``kill -9`` of Snakemake alone, not of its
process group) keeps running and would write its outputs later; a resumed run started
meanwhile would start the same job again, a second writer of the same files. Every rule
script takes this lock when it starts (:func:`wheelgp.logs.log_to`): ``<log>.lock`` holds
the pid and the start time of the process that writes the job's outputs. A second job
with the same log refuses to start while that process lives; a lock of a dead process
(or of a pid reused by another process, told apart by its start time) is stale and
taken over. The lock is removed when its process exits.
"""

from __future__ import annotations

import atexit
import os
from pathlib import Path

from wheelgp.errors import WheelgpError


class WriterAlive(WheelgpError):
    """Another live process is writing the outputs of this job."""


def process_start(pid: int) -> str | None:
    """A process's start time (clock ticks since boot, Linux ``/proc``); None if it is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        except PermissionError:
            return "?"
        return "?"  # alive, no /proc: compare by pid alone
    return stat.rsplit(")", 1)[1].split()[19]


def _holder(lock: Path) -> tuple[int, str] | None:
    try:
        pid, start = lock.read_text().split()
        return int(pid), start
    except (OSError, ValueError):
        return None


def _alive(pid: int, start: str) -> bool:
    now = process_start(pid)
    return now is not None and (now == start or "?" in (now, start))


def acquire(lock: str | os.PathLike, what: str = "") -> Path:
    """Take ``lock`` for this process, or raise :class:`WriterAlive` naming its holder."""
    lock = Path(lock)
    lock.parent.mkdir(parents=True, exist_ok=True)
    me = f"{os.getpid()} {process_start(os.getpid())}\n"
    for _ in range(5):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            holder = _holder(lock)
            if holder is not None and holder[0] != os.getpid() and _alive(*holder):
                raise WriterAlive(
                    f"{what or lock}: another process (pid {holder[0]}) is still writing this"
                    f" job's outputs; wait for it to end or stop it, then run again"
                    f" (lock {lock})"
                ) from None
            lock.unlink(missing_ok=True)  # stale: its writer is gone
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(me)
        atexit.register(release, lock)
        return lock
    raise WriterAlive(f"{what or lock}: cannot take the lock {lock}")


def release(lock: str | os.PathLike) -> None:
    """Remove ``lock`` if this process holds it."""
    lock = Path(lock)
    holder = _holder(lock)
    if holder is not None and holder[0] == os.getpid():
        lock.unlink(missing_ok=True)


def job_lock(log_path: str | os.PathLike) -> Path:
    """The lock of the job that writes ``log_path``: ``<log_path>.lock``, taken."""
    log_path = Path(log_path)
    return acquire(log_path.with_name(log_path.name + ".lock"), f"job of {log_path}")
