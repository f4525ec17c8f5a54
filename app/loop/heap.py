"""The garbage collector around a paced loop: freeze the heap first.

A full (generation 2) collection walks every object the process holds (the robot models,
torch, the clip) and stops the loop thread meanwhile: one took 41 ms in a 30 s in-process
replay of the sample clip (2-core host), against a 2 ms period. Inside
:func:`real_time_heap` what exists at entry is frozen (``gc.freeze``: never scanned
again), so a collection walks only what the run itself created.

Thresholds stay as they are unless given. ``serve`` raises them (:data:`SERVE_THRESHOLDS`,
tuned there). For ``replay`` over Zenoh at half real time (robot-sim ``--time-scale 0.5``,
84 s clip, alternating runs on one host), measured worst tick / deadline misses:

- as before (no freeze): 49-66 ms / 2662-3584 misses (4 runs);
- freeze only: 23-33 ms / 2270-3444 (2 runs);
- freeze + serve's thresholds: 26-49 ms / 4472-11058 (3 runs).

Serve's raised thresholds made the typical tick worse here, so paced replay and walk freeze
only.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator
from dataclasses import dataclass, field

from app.loop.clocks import PacedClock

#: serve's (generation 0, 1, 2) thresholds: young collections after 50 000 net allocations.
SERVE_THRESHOLDS = (50_000, 50, 1_000_000)


@dataclass
class HeapWatch:
    """Collections per generation since :func:`real_time_heap` was entered."""

    _start: list[int] = field(default_factory=lambda: [s["collections"] for s in gc.get_stats()])

    def collections(self) -> list[int]:
        return [s["collections"] - c for s, c in zip(gc.get_stats(), self._start, strict=True)]


@contextlib.contextmanager
def real_time_heap(thresholds: tuple[int, int, int] | None = None) -> Iterator[HeapWatch]:
    """Collect and freeze the heap (and set ``thresholds``, if given); undo both on exit."""
    old = gc.get_threshold()
    gc.collect()
    gc.freeze()
    if thresholds is not None:
        gc.set_threshold(*thresholds)
    try:
        yield HeapWatch()
    finally:
        gc.set_threshold(*old)
        gc.unfreeze()


def heap_for(clock: object) -> contextlib.AbstractContextManager[HeapWatch | None]:
    """:func:`real_time_heap` around a loop on a :class:`~app.loop.clocks.PacedClock`
    (deadlines); nothing around one on simulated time, whose runs a pause cannot change."""
    return real_time_heap() if isinstance(clock, PacedClock) else contextlib.nullcontext()
