"""The control loop's clocks: when a tick starts, and when the run ends.

:class:`SimClock` runs ticks back to back (replay, walk, benchmarks: simulated time only).
:class:`PacedClock` holds each tick to a wall-clock deadline (``serve``): it rests a short
while in the slack and spins to the deadline (or, real-time off, sleeps through it), guards
the loop's CPU share against RT throttling, skips the periods a stall swallowed, and keeps
the per-tick work and wake-up lateness histograms and the last misses.

The loop calls ``start()`` once, then per tick ``begin_tick()`` (False: stop),
``end_work()`` once the command is applied, and ``wait()`` after the sinks.
"""

from __future__ import annotations

import collections
import threading
import time
from typing import Protocol

import numpy as np

from app.loop.cpu_share_guard import CpuShareGuard

_BINS = 2000  # timing histograms: 10 µs bins, 0-20 ms (last bin: beyond)


class Clock(Protocol):
    """Paces the loop. ``t``: the current tick's controller time, s."""

    period_s: float

    @property
    def t(self) -> float: ...

    def start(self) -> None: ...

    def begin_tick(self) -> bool: ...

    def end_work(self) -> None: ...

    def wait(self) -> None: ...


class SimClock:
    """``n_ticks`` ticks as fast as possible; tick i starts at ``i · period_s``."""

    def __init__(self, period_s: float, n_ticks: int) -> None:
        self.period_s, self.n_ticks = period_s, n_ticks
        self.i = 0
        self.wall_s = 0.0  # wall time from start() to the end of the last tick's work
        self._wall0 = 0.0

    @property
    def t(self) -> float:
        return self.i * self.period_s

    def start(self) -> None:
        self.i = 0
        self._wall0 = time.perf_counter()

    def begin_tick(self) -> bool:
        return self.i < self.n_ticks

    def end_work(self) -> None:
        pass

    def wait(self) -> None:
        self.i += 1

    def stop_timer(self) -> float:
        """Wall seconds since :meth:`start`."""
        self.wall_s = time.perf_counter() - self._wall0
        return self.wall_s


class PacedClock:
    """Ticks on a wall-clock grid of ``period_s`` (the serve loop's pacing).

    rest_s: sleep this long in each tick's slack, then spin to the deadline (``spin``);
    a vCPU that halts through the whole slack runs the next tick ~40 % slower.
    max_cpu_share: the CPU-share guard's ceiling (``app.loop.cpu_share_guard``).
    spin False: sleep through the slack (real-time off). duration_s (wall seconds) /
    max_ticks: stop by itself (None: until :meth:`stop`). time_scale: controller seconds per
    wall second, that of a remote robot running slower than real time (INFO's time scale):
    each tick advances ``t`` by ``period_s`` and takes ``period_s / time_scale`` of wall time.
    """

    def __init__(
        self,
        period_s: float,
        rest_s: float,
        max_cpu_share: float,
        spin: bool = True,
        duration_s: float | None = None,
        max_ticks: int | None = None,
        time_scale: float = 1.0,
    ) -> None:
        if not 0.0 < time_scale <= 1.0:
            raise ValueError(f"time scale {time_scale:g}: controller seconds per wall second, in (0, 1]")
        self.period_s, self.time_scale = period_s, time_scale
        self.wall_period_s = period_s / time_scale
        self.spin, self.duration_s, self.max_ticks = spin, duration_s, max_ticks
        self.guard = CpuShareGuard(max_cpu_share, rest_s, self.wall_period_s)
        self._stop = threading.Event()
        self._t = 0.0
        self.ticks = 0
        self.deadline_misses = 0  # periods whose tick ended late or never ran (skipped)
        self.skipped_periods = 0
        self.on_window: list = []  # called in the loop once per guard window (~1 s)
        # Histograms in 10 µs bins up to 20 ms: per-tick work and wake-up lateness.
        # Percentiles over a ring buffer cost ~2 ms per query, which itself broke the
        # 2 ms deadline every time it ran in the loop.
        self._work_hist = np.zeros(_BINS, dtype=np.int64)
        self._late_hist = np.zeros(_BINS, dtype=np.int64)
        self._work_max = 0.0
        self._late_max = 0.0
        self._over_max = 0.0  # the furthest past its deadline any tick ended, µs
        # The last missed deadlines: (loop time s, wake-up lateness µs, work µs wall, work µs
        # of this thread's CPU time, µs past the deadline when the tick ended). Wall ≫ CPU
        # means the thread was not running (preempted, or the VM's vCPU taken by the host);
        # wall ≈ CPU means it ran slowly.
        self._misses: collections.deque[tuple[float, float, float, float, float]] = collections.deque(
            maxlen=64
        )

    @property
    def t(self) -> float:
        return self._t

    def stop(self) -> None:
        """End the run after the current tick (any thread)."""
        self._stop.set()

    def start(self) -> None:
        self._wall0 = self._deadline = time.perf_counter()
        self._share_c, self._share_w = time.thread_time(), self._wall0  # the CPU-share window
        self._rest = self.guard.rest_s

    def begin_tick(self) -> bool:
        if self._stop.is_set():
            return False
        self._t_start = time.perf_counter()
        self._c_start = time.thread_time()
        late = self._late = (self._t_start - self._deadline) * 1e6
        self._late_hist[min(max(int(late * 0.1), 0), _BINS - 1)] += 1
        if late > self._late_max:
            self._late_max = late
        return True

    def end_work(self) -> None:
        self._t += self.period_s
        self._work = work = (time.perf_counter() - self._t_start) * 1e6
        self._work_cpu = (time.thread_time() - self._c_start) * 1e6
        self._work_hist[min(int(work * 0.1), _BINS - 1)] += 1
        if work > self._work_max:
            self._work_max = work
        self.ticks += 1
        self._deadline += self.wall_period_s
        if self.ticks % 500 == 0:
            c_now, w_now = time.thread_time(), time.perf_counter()
            self._rest = self.guard.update(c_now - self._share_c, w_now - self._share_w)
            self._share_c, self._share_w = c_now, w_now
            for f in self.on_window:
                f()

    def stop_timer(self) -> float:
        """Wall seconds since :meth:`start` (as :meth:`SimClock.stop_timer`)."""
        return time.perf_counter() - self._wall0

    def slack_s(self) -> float:
        """Seconds left before this tick's deadline (negative: late)."""
        return self._deadline - time.perf_counter()

    def wait(self) -> None:
        now = time.perf_counter()
        deadline, dt = self._deadline, self.wall_period_s
        if now > deadline:
            self.deadline_misses += 1
            over = (now - deadline) * 1e6
            self._over_max = max(self._over_max, over)
            self._misses.append((self._t, self._late, self._work, self._work_cpu, over))
            # A whole period or more lost (the host took the vCPU, a debugger stopped us):
            # skip those periods, each counted as missed, rather than run their ticks back
            # to back (as ros2_control's loop does). A real robot must not get a burst of
            # stale commands; the in-process simulation stood still with us, so the robot
            # loses nothing (simulated time then trails wall time).
            lost = int((now - deadline) / dt)
            if lost:
                self.deadline_misses += lost
                self.skipped_periods += lost
                self._deadline += lost * dt
        elif self.spin:
            nap = min(self._rest, deadline - now - 0.0002)  # never sleep across the deadline
            if nap > 0.00005:
                time.sleep(nap)
            while time.perf_counter() < deadline:
                pass
        else:
            time.sleep(deadline - now)
        if self.duration_s is not None and time.perf_counter() - self._wall0 >= self.duration_s:
            self._stop.set()
        if self.max_ticks is not None and self.ticks >= self.max_ticks:
            self._stop.set()

    def timing(self) -> dict:
        """Median / p99 (10 µs bins) / max of every tick's work and wake-up lateness, µs;
        skipped periods, the CPU-share guard's figures and the last misses."""
        if self.ticks == 0:
            return {}

        def stats(hist: np.ndarray, peak: float) -> dict[str, float]:
            c = np.cumsum(hist) / max(int(hist.sum()), 1)
            return {
                "median": float(np.searchsorted(c, 0.5) * 10 + 5),
                "p99": float(np.searchsorted(c, 0.99) * 10 + 5),
                "max": peak,
            }

        g = self.guard
        return {
            "work_us": stats(self._work_hist, self._work_max),
            "late_us": stats(self._late_hist, self._late_max),
            "skipped_periods": self.skipped_periods,
            "time_scale": self.time_scale,
            "over_us_max": round(self._over_max),
            "cpu_share": round(g.share, 4),
            "cpu_share_max": round(g.share_max, 4),
            "rest_us": round(g.rest_s * 1e6, 1),
            "recent_misses": [
                {
                    "t": round(t, 3),
                    "late_us": round(late),
                    "work_us": round(w),
                    "work_cpu_us": round(c),
                    "over_us": round(o),
                }
                for t, late, w, c, o in self._misses
            ],
        }
