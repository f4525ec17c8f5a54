"""What a sink's helper process (Rerun sender, video encoder) does first.

``serve``'s loop process runs SCHED_FIFO (or at nice -10) pinned to its own CPU, and a
process it spawns inherits both: a helper would then compete with the loop at real-time
priority on the loop's CPU. So a helper drops to normal scheduling at ``nice`` and
allows every CPU but the loop's, first thing; and it is started inside
:func:`spawning_off_the_loop`, so that even its start-up (interpreter, imports: a second
or more) never runs at the loop's priority on the loop's CPU. Measured with
``bench/record_overhead.py --realtime --only dataset``: an encoder started from the
real-time thread stalled the loop for ~1 s (540 skipped periods) while it imported.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator


def leave_the_loop_alone(nice: int = 10) -> None:
    """SCHED_OTHER, niceness ``nice`` (relative to the default), every CPU the machine has
    except the one the loop was pinned to (when it was pinned to exactly one of several).
    For the calling thread only (Linux keeps all three per thread): call it first in a
    helper process, or in a helper thread of the loop's process."""
    with contextlib.suppress(AttributeError, PermissionError, OSError):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    with contextlib.suppress(AttributeError, PermissionError, OSError):
        os.setpriority(os.PRIO_PROCESS, 0, nice)
    with contextlib.suppress(AttributeError, OSError):
        mine = os.sched_getaffinity(0)
        every = set(range(os.cpu_count() or 1))
        os.sched_setaffinity(0, every - mine if len(mine) == 1 and len(every) > 1 else every)


@contextlib.contextmanager
def spawning_off_the_loop() -> Iterator[None]:
    """Start helper processes inside this: the calling thread is at SCHED_OTHER and off the
    loop's CPU meanwhile (a child inherits both from the thread that starts it), then
    restored. Where the scheduling cannot be read or set, nothing changes."""
    try:
        policy, param, cpus = os.sched_getscheduler(0), os.sched_getparam(0), os.sched_getaffinity(0)
    except (AttributeError, OSError):
        yield
        return
    every = set(range(os.cpu_count() or 1))
    try:
        with contextlib.suppress(PermissionError, OSError):
            if policy != os.SCHED_OTHER:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            if len(cpus) == 1 and len(every) > 1:
                os.sched_setaffinity(0, every - cpus)
        yield
    finally:
        with contextlib.suppress(PermissionError, OSError):
            os.sched_setaffinity(0, cpus)
            if policy != os.SCHED_OTHER:
                os.sched_setscheduler(0, policy, param)
