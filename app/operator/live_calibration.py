"""The console's *Calibrate* button: timed prompts on the running input, then a new calibration.

"open both hands" for ``PROMPT_S``, then "make two fists" for ``PROMPT_S``; the rows of the
last ``PROMPT_S - SETTLE_S`` of each prompt (the operator is still moving before that) go to
:func:`app.operator.calibration.derive_calibration`. Rows come from the live stream's receive thread
or, for a replayed clip, from the clip at the replay time, so the session is thread-safe.
While it runs the input sends no frames: the controller holds the robot (TS0).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from app.operator.calibration import (
    PROMPT_S,
    SETTLE_S,
    CalibrationError,
    OperatorCalibration,
    derive_calibration,
)
from mocap_adapters.bvh import BvhClip

PROMPTS = ("open both hands", "make two fists")


class CalibrationSession:
    """Collects rows of ``template``'s channels for the two prompts, each row stamped on
    arrival by ``clock`` (s; the monotonic clock unless a test drives its own)."""

    def __init__(
        self,
        template: BvhClip,
        source: str,
        prompt_s: float = PROMPT_S,
        settle_s: float = SETTLE_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.template, self.source = template, source
        self.prompt_s, self.settle_s = prompt_s, settle_s
        self.clock = clock
        self.t0 = clock()
        self._rows: list[tuple[float, np.ndarray]] = []
        self._lock = threading.Lock()

    def add(self, row: np.ndarray, _frame: object = None) -> None:
        """A channel row (file units, degrees), now; the signature of ``AxisLiveSource.row_sink``."""
        with self._lock:
            self._rows.append((self.clock(), np.array(row, dtype=float)))

    def prompt(self) -> str:
        """What the operator is asked to do now, with the seconds left."""
        dt = self.clock() - self.t0
        k = min(int(dt // self.prompt_s), 1)
        left = max(0.0, (k + 1) * self.prompt_s - dt)
        return f"{PROMPTS[k]} ({left:.0f} s)"

    @property
    def finished(self) -> bool:
        return self.clock() - self.t0 >= 2 * self.prompt_s

    def result(self) -> OperatorCalibration:
        """The calibration of the recorded rows (CalibrationError says why not)."""
        with self._lock:
            rows = list(self._rows)
        n = self.template.n_channels
        pick = []
        for k in range(2):
            a, b = self.t0 + k * self.prompt_s + self.settle_s, self.t0 + (k + 1) * self.prompt_s
            sel = [r for t, r in rows if a <= t <= b and r.size == n]
            pick.append(np.array(sel).reshape(-1, n))
        if not len(pick[0]) or not len(pick[1]):
            raise CalibrationError(
                f"{self.source}: no frames arrived during the prompts; is the stream running?"
            )
        return derive_calibration(
            self.template,
            pick[0],
            pick[1],
            source=f"console, {self.source}",
            open_s=(self.settle_s, self.prompt_s),
            fist_s=(self.prompt_s + self.settle_s, 2 * self.prompt_s),
        )
