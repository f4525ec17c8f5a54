"""Stride duration and its coefficient of variation (CV), the periodicity/stability metric.

A *touchdown* of a leg is a rising edge of its measured contact (False → True between two
consecutive ticks). A *stride* of that leg is the time between two consecutive touchdowns of
the same leg, s. The first sample only initialises the contact state: a leg already in
contact at the start has an unknown touchdown time and does not count.

CV (dimensionless) = std / mean of stride durations, population std (ddof = 0, i.e.
``np.std``). It is computed per leg and the per-leg CVs are averaged over the legs that have
at least ``min_strides`` strides (default 2; a single stride would give a meaningless 0).
Pooling per leg first keeps a phase offset or a systematic duration difference between legs
from being read as variability.

* :attr:`StrideTimer.cv`: sliding window of each leg's last ``window`` strides.
* :attr:`StrideTimer.cv_run`: every stride since construction/reset (running sums, Welford).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


class StrideTimer:
    """Per-leg touchdown tracker with a sliding-window and a whole-run stride CV.

    Feed one :meth:`update` per tick with the time (s, non-decreasing) and the measured
    contact booleans. Contacts should already be debounced; ``min_stride_s`` additionally
    ignores touchdowns closer than that to the leg's previous counted touchdown (chatter).
    Buffers are allocated in the constructor; a tick without touchdown allocates nothing.
    """

    def __init__(self, n_legs: int = 4, window: int = 10, min_strides: int = 2, min_stride_s: float = 0.0):
        if n_legs < 1:
            raise ValueError(f"StrideTimer: n_legs must be ≥ 1, got {n_legs}")
        if window < 2:
            raise ValueError(f"StrideTimer: window must be ≥ 2 strides, got {window}")
        if not 1 <= min_strides <= window:
            raise ValueError(f"StrideTimer: min_strides must be in 1..window={window}, got {min_strides}")
        if not min_stride_s >= 0.0:
            raise ValueError(f"StrideTimer: min_stride_s must be ≥ 0 s, got {min_stride_s!r}")
        self.n_legs = n_legs
        self.window = window
        self.min_strides = min_strides
        self.min_stride_s = float(min_stride_s)
        self._durations = np.zeros((n_legs, window))  # s, ring per leg
        self._rows = [memoryview(self._durations[leg]) for leg in range(n_legs)]
        self.reset()

    def __repr__(self) -> str:
        return (
            f"StrideTimer(n_legs={self.n_legs}, window={self.window}, strides={self.count}, cv={self.cv:.4g})"
        )

    def reset(self) -> None:
        """Forget all touchdowns and strides."""
        self._durations[:] = 0.0
        self._prev: list[bool] | None = None
        self._last_td = [math.nan] * self.n_legs  # s
        self._counts = [0] * self.n_legs  # strides per leg since reset
        self._touchdowns = [0] * self.n_legs
        self._run_mean = [0.0] * self.n_legs  # Welford running mean, s
        self._run_m2 = [0.0] * self.n_legs  # Welford sum of squared deviations, s²

    def update(self, t: float, contact: Sequence[bool]) -> None:
        """One tick: time ``t`` in s and measured contact per leg (True = stance)."""
        c = contact.tolist() if isinstance(contact, np.ndarray) else list(contact)
        prev = self._prev
        self._prev = c
        if prev is None:
            if len(c) != self.n_legs:
                raise ValueError(f"StrideTimer: expected {self.n_legs} contact flags, got {len(c)}")
            return
        for leg, (now, before) in enumerate(zip(c, prev, strict=True)):
            if now and not before:
                self._touchdown(leg, t)

    def _touchdown(self, leg: int, t: float) -> None:
        last = self._last_td[leg]
        if last == last:  # a previous touchdown exists
            d = t - last
            if d < self.min_stride_s:
                return
            k = self._counts[leg]
            self._rows[leg][k % self.window] = d
            k += 1
            self._counts[leg] = k
            mean = self._run_mean[leg]
            delta = d - mean
            mean += delta / k
            self._run_mean[leg] = mean
            self._run_m2[leg] += delta * (d - mean)
        self._last_td[leg] = t
        self._touchdowns[leg] += 1

    @property
    def count(self) -> int:
        """Total strides recorded over all legs since reset."""
        return sum(self._counts)

    @property
    def counts(self) -> tuple[int, ...]:
        """Strides recorded per leg since reset (a leg needs ≥ 2 touchdowns for its first)."""
        return tuple(self._counts)

    @property
    def touchdowns(self) -> tuple[int, ...]:
        """Touchdowns detected per leg since reset."""
        return tuple(self._touchdowns)

    def durations(self, leg: int) -> np.ndarray:
        """The leg's strides in the window, oldest first, s (a copy)."""
        k = self._counts[leg]
        row = self._durations[leg]
        if k <= self.window:
            return row[:k].copy()
        i = k % self.window
        return np.concatenate((row[i:], row[:i]))

    @property
    def cv(self) -> float:
        """Windowed stride CV: per-leg std/mean over its last ``window`` strides, averaged over
        legs with ≥ ``min_strides`` strides; nan if no leg has enough."""
        cvs = []
        for leg in range(self.n_legs):
            k = min(self._counts[leg], self.window)
            if k >= self.min_strides:
                d = self._durations[leg, :k]
                cvs.append(float(np.std(d)) / float(np.mean(d)))
        return sum(cvs) / len(cvs) if cvs else math.nan

    @property
    def cv_run(self) -> float:
        """Whole-run stride CV: per-leg std/mean over all strides since reset, averaged over legs."""
        cvs = [
            math.sqrt(m2 / k) / mean
            for k, mean, m2 in zip(self._counts, self._run_mean, self._run_m2, strict=True)
            if k >= self.min_strides
        ]
        return sum(cvs) / len(cvs) if cvs else math.nan
