"""What a sink's helper process (Rerun sender, video encoder) does first.

``serve``'s loop process runs SCHED_FIFO (or at nice -10) pinned to its own CPU, and a
process it spawns inherits both: a helper would then compete with the loop at real-time
priority on the loop's CPU. So a helper drops to normal scheduling at ``nice`` and
allows every CPU but the loop's.
"""

from __future__ import annotations

import contextlib
import os


def leave_the_loop_alone(nice: int = 10) -> None:
    """SCHED_OTHER, niceness ``nice`` (relative to the default), every CPU the machine has
    except the one the loop was pinned to (when it was pinned to exactly one of several)."""
    with contextlib.suppress(AttributeError, PermissionError, OSError):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    with contextlib.suppress(AttributeError, PermissionError, OSError):
        os.setpriority(os.PRIO_PROCESS, 0, nice)
    with contextlib.suppress(AttributeError, OSError):
        mine = os.sched_getaffinity(0)
        every = set(range(os.cpu_count() or 1))
        os.sched_setaffinity(0, every - mine if len(mine) == 1 and len(every) > 1 else every)
