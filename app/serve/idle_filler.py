"""Keep the control loop's CPU busy while the loop sleeps, at the lowest priority.

The loop runs under SCHED_FIFO and must leave its CPU ≥ 5 % of the time (the
kernel's RT throttling stops it for up to 50 ms otherwise), so it sleeps ~0.15 ms
of each 2 ms tick. On a virtual machine an idle vCPU halts (a VM exit; this
project's 2-core test VM has guest halt-polling disabled, ``guest_halt_poll_ns=0``)
and the next tick then runs with cold caches: work median 493-539 µs against
426-460 µs with this filler spinning in the loop's sleeps (p99 885-1067 against
670-801 µs; same ticks, same VM, interleaved runs).

The filler is a separate *process* (a thread would hold the loop's GIL), pinned to
the loop's CPU under SCHED_IDLE: any other task preempts it, and the loop's FIFO
wake-up preempts it at once. It burns only the time the loop leaves (~7 % of one
CPU that the loop's spin-wait already keeps ~93 % busy). It exits when its parent
(the loop process) goes.

    python -m app.serve.idle_filler CPU
"""

from __future__ import annotations

import os
import signal
import sys


class Filler:
    """Handle of a running filler process."""

    def __init__(self, pid: int) -> None:
        self.pid = pid

    def stop(self) -> None:
        try:
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
        except (ProcessLookupError, ChildProcessError):
            pass


def start(cpu: int) -> Filler | None:
    """Start the filler on ``cpu``; None where SCHED_IDLE, affinity or posix_spawn is unavailable.

    Spawned at SCHED_OTHER (posix_spawn's scheduler attribute: never at a SCHED_FIFO
    parent's priority; glibc refuses SCHED_IDLE there) and pinned at once; the filler
    lowers itself to SCHED_IDLE as its first action.
    """
    if not all(hasattr(os, a) for a in ("SCHED_IDLE", "sched_setaffinity", "posix_spawn")):
        return None
    try:
        pid = os.posix_spawn(
            sys.executable,
            [sys.executable, "-m", "app.serve.idle_filler", str(cpu)],
            os.environ,
            scheduler=(os.SCHED_OTHER, os.sched_param(0)),
        )
        os.sched_setaffinity(pid, {cpu})
    except OSError:
        return None
    return Filler(pid)


def main(argv: list[str]) -> int:
    cpu = int(argv[0])
    parent = os.getppid()
    os.sched_setaffinity(0, {cpu})  # also set by start(); here for a filler run by hand
    os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    while os.getppid() == parent:
        for _ in range(200_000):  # ~5 ms of spinning between parent checks
            pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
