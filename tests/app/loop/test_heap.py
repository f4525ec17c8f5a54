"""The garbage-collector policy of paced loops (``app.loop.heap``)."""

from __future__ import annotations

import gc

from app.loop.clocks import PacedClock, SimClock
from app.loop.heap import SERVE_THRESHOLDS, heap_for, real_time_heap


class _Node:
    def __init__(self) -> None:
        self.me = self  # a reference cycle: only the collector frees it


def test_the_heap_is_frozen_inside_and_released_after_with_the_thresholds_kept():
    before, objects = gc.get_threshold(), len(gc.get_objects())
    with real_time_heap() as heap:
        assert gc.get_freeze_count() >= objects // 2  # what existed is frozen, not scanned
        assert gc.get_threshold() == before
        gc.collect()
        assert heap.collections()[2] >= 1
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0


def test_serve_thresholds_leave_young_cycles_uncollected_and_are_restored():
    before = gc.get_threshold()
    with real_time_heap(SERVE_THRESHOLDS) as heap:
        assert gc.get_threshold() == SERVE_THRESHOLDS
        for _ in range(20_000):  # the default thresholds collect these ~28 times
            _Node()
        assert heap.collections() == [0, 0, 0]
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0
    n0 = gc.get_stats()[0]["collections"]
    for _ in range(20_000):
        _Node()
    assert gc.get_stats()[0]["collections"] > n0  # the restored thresholds collect them


def test_only_a_paced_clock_gets_the_real_time_heap():
    with heap_for(SimClock(0.002, 1)) as heap:
        assert heap is None and gc.get_freeze_count() == 0
    with heap_for(PacedClock(0.002, 0.0, 1.0, spin=False)) as heap:
        assert heap is not None and gc.get_freeze_count() > 0
