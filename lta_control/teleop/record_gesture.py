"""The operator's recording gesture: start, stop-and-keep and discard a dataset episode
without leaving the suit.

Both hands show the same posture, held for ``hold_s`` (thumb..pinky, 1 = closed):

- **both hands "OK"** ``11000`` (thumb and index closed on each other, the other three
  fingers open): start an episode when none is recording; stop it and keep it when one is;
- **both hands "three"** ``10001`` (thumb folded over the pinky, index, middle and ring
  open): discard the episode being recorded.

Why these two: neither pair is in Table 3.1, so while the operator forms them the robot is
in TS0 (held), and each differs from every Table 3.1 pair and every gripper pair in at least
four of the ten digits (``tests/teleop/test_record_gesture.py`` checks it), so a Table 3.1
posture decoded with one or two digits wrong cannot fire it. A gesture fires once: the
posture has to be released before it can fire again.
"""

from __future__ import annotations

from dataclasses import dataclass

from lta_control.types import Code, code

#: Both hands in this posture, held: start / stop-and-keep.
RECORD_TOGGLE: Code = code("11000")
#: Both hands in this posture, held, while recording: discard.
RECORD_DISCARD: Code = code("10001")


@dataclass(frozen=True)
class GestureConfig:
    """hold_s: how long the posture must hold before it fires, s. dt: the tick, s."""

    hold_s: float = 1.0
    dt: float = 0.002


class RecordGesture:
    """Feeds on each tick's decoded codes; :meth:`update` says when a gesture fires."""

    def __init__(self, config: GestureConfig = GestureConfig()) -> None:
        self.config = config
        self._held: str | None = None  # the posture being held ("toggle" | "discard")
        self._ticks = 0
        self._fired = False
        #: Ticks from the start of the hold to the tick it fired (to trim the episode's end).
        self.hold_ticks = max(1, round(config.hold_s / config.dt))

    def update(self, left: Code | None, right: Code | None) -> str | None:
        """``"toggle"`` or ``"discard"`` on the tick the posture has held ``hold_s``, else None."""
        now = None
        if left is not None and left == right:
            now = "toggle" if left == RECORD_TOGGLE else "discard" if left == RECORD_DISCARD else None
        if now != self._held:
            self._held, self._ticks, self._fired = now, 0, False
        if now is None or self._fired:
            return None
        self._ticks += 1
        if self._ticks >= self.hold_ticks:
            self._fired = True
            return now
        return None
