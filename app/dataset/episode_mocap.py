"""The raw mocap input of a console-recorded episode, kept beside it as BVH.

``record`` cuts its clip by clip time (``mocap_segment``); in ``serve`` the operator may
pause, seek or change the replay speed mid-episode, or drive the robot from a live suit, so
the input is tracked as the loop consumed it:

- :class:`ReplayTrack`: the clip time of every tick; the episode's BVH has the clip's
  hierarchy and one motion line per clip frame period of *episode* time, the clip line the
  loop was reading then (a pause repeats lines, a seek jumps), so replaying it at speed 1
  feeds the controller what it got;
- :class:`LiveTrack`: every channel row the live stream delivered while recording, in
  arrival order, under the streamed avatar's hierarchy (the template's ``Frame Time``).
"""

from __future__ import annotations

import threading

import numpy as np

from app.dataset.mocap_segment import BvhText


def _bvh(header: list[str], frame_time_line: str, rows: list[str]) -> bytes:
    return ("\n".join([*header, f"Frames: {len(rows)}", frame_time_line, *rows]) + "\n").encode()


class ReplayTrack:
    """Clip times (s) of a replayed clip, one per 500 Hz tick, into a BVH file."""

    def __init__(self, clip: BvhText, dt: float, max_ticks: int) -> None:
        self.clip, self.dt = clip, dt
        self._t = np.zeros(max_ticks)
        self.n = 0

    def tick(self, clip_t: float) -> None:
        """The clip time the loop read on this tick (s)."""
        if self.n < self._t.size:
            self._t[self.n] = clip_t
            self.n += 1

    def bvh(self) -> bytes:
        c = self.clip
        if self.n == 0:
            return _bvh(c.header, c.frame_time_line, [])
        span = self.n * self.dt
        k = np.arange(max(1, round(span / c.frame_time)))
        ticks = np.minimum((k * c.frame_time / self.dt).round().astype(int), self.n - 1)
        rows = np.floor(self._t[ticks] / c.frame_time + 1e-9).astype(int) % len(c.motion)
        return _bvh(c.header, c.frame_time_line, [c.motion[i] for i in rows])


class LiveTrack:
    """Channel rows (file units: cm, degrees) of a live stream, appended from its thread."""

    def __init__(self, template: BvhText) -> None:
        self.template = template
        self._rows: list[str] = []
        self._lock = threading.Lock()

    def add(self, row: np.ndarray, _frame=None) -> None:
        """One streamed row (``AxisLiveSource.row_sink``'s signature)."""
        line = " ".join(f"{v:.4f}".rstrip("0").rstrip(".") for v in row)
        with self._lock:
            self._rows.append(line)

    @property
    def n(self) -> int:
        return len(self._rows)

    def bvh(self) -> bytes:
        with self._lock:
            rows = list(self._rows)
        return _bvh(self.template.header, self.template.frame_time_line, rows)
