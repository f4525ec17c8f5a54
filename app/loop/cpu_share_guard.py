"""Keep a real-time loop under the kernel's RT-throttling ceiling.

The kernel stops SCHED_FIFO threads that use more than
``sched_rt_runtime_us / sched_rt_period_us`` (95 %) of a CPU for up to 50 ms. The
serve loop sleeps a short *rest* in each tick's slack and spins the rest of it; once a
window (500 ticks, ~1 s) the loop hands this guard its thread's CPU time and the wall
time of the window, and the guard lengthens the rest when the share is over its ceiling.

Pure arithmetic on the two clock readings the caller passes in, so it is tested with
made-up readings (``tests/app/loop/test_cpu_share_guard.py``); what it does to a real loop's share
on this host is measured by ``bench/serve_guard.py``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class CpuShareGuard:
    """Per-tick rest that keeps the loop thread's CPU share under ``ceiling``.

    ceiling: the largest CPU share (thread CPU time / wall time, 0..1) allowed.
    rest_s: the rest in use, seconds per tick; only ever raised.
    period_s: the loop's period, seconds.
    max_rest_s: the rest never grows past this (default half the period).
    margin: the guard aims this far under the ceiling when it acts.
    """

    ceiling: float
    rest_s: float
    period_s: float
    max_rest_s: float | None = None
    margin: float = 0.01
    share: float = 0.0  # the last window's share
    share_max: float = 0.0  # the largest window share seen

    def __post_init__(self) -> None:
        if not 0.0 < self.ceiling <= 1.0:
            raise ValueError(f"CpuShareGuard: ceiling must be in (0, 1], got {self.ceiling}")
        if self.period_s <= 0.0:
            raise ValueError(f"CpuShareGuard: period_s must be > 0, got {self.period_s}")
        if self.max_rest_s is None:
            self.max_rest_s = 0.5 * self.period_s

    def update(self, cpu_s: float, wall_s: float) -> float:
        """Account one window (``cpu_s`` of the thread's CPU time over ``wall_s`` seconds of
        wall time); returns the rest to use from now on, seconds per tick."""
        share = cpu_s / max(wall_s, 1e-6)
        self.share = share
        self.share_max = max(self.share_max, share)
        if share > self.ceiling:
            # x more seconds of sleep a tick lower the share by x / period
            extra = (share - self.ceiling + self.margin) * self.period_s
            assert self.max_rest_s is not None
            self.rest_s = min(self.rest_s + extra, self.max_rest_s)
        return self.rest_s
