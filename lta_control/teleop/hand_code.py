"""Hand postures → teleoperation strategy (thesis Table 3.1).

A hand's posture is a 5-digit code (thumb..pinky), 0 = open, 1 = closed. Each
digit's flexion is a signed coordinate between that digit's open (0) and closed (1)
reference postures (the source computes it: ``mocap_adapters.digit_flexion``,
from measured Perception Neuron postures or an operator's calibration); it is
turned into a digit with hysteresis (:class:`DigitDecoder`); the pair
(left, right) is looked up in :data:`STRATEGY_CODES`; a posture must hold for a
debounce time before it takes effect (:class:`StrategySelector`). Any posture not
in the table, missing finger data or a stale stream means TS0.

Table 3.1 as extracted lists the left-hand codes of TS3a, TS3c and TS3d
(01111, 00111, 00011) but the TS3b cell is empty. We fill it with 00001: not
used by any other row, and it keeps the number of closed left digits distinct
between the four TS3 variants (4, 1, 3, 2). Change it here if your copy of the
thesis says otherwise.

Gripper gesture (the thesis says only "end-effector can be opened and closed"):
in TS1a/b/c the *left thumb* commands the gripper: left 00000 = open, left
10000 = closed, the right hand still selects the sub-strategy. The gripper state
is latched, so an object stays gripped in every other strategy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lta_control.errors import LtaError
from lta_control.teleop.strategy_id import StrategyId
from lta_control.types import DIGITS, Code, code

#: (left, right) -> strategy name. Thesis Table 3.1 (+ TS3b filled, see module docstring).
S = StrategyId
STRATEGY_CODES: dict[tuple[Code, Code], StrategyId] = {
    (code("00000"), code("00000")): S.TS0,
    (code("00000"), code("11111")): S.TS1A,
    (code("00000"), code("00111")): S.TS1B,
    (code("00000"), code("01111")): S.TS1C,
    (code("11111"), code("01111")): S.TS2A,
    (code("11111"), code("00111")): S.TS2B,
    (code("01111"), code("00111")): S.TS3A,
    (code("00001"), code("00111")): S.TS3B,
    (code("00111"), code("00111")): S.TS3C,
    (code("00011"), code("00111")): S.TS3D,
    (code("11111"), code("10110")): S.TS4,
    (code("11111"), code("11111")): S.TS5,
}

GRIPPER_CLOSED_LEFT: Code = code("10000")
_TS1 = {right: name for (left, right), name in STRATEGY_CODES.items() if name.startswith("TS1")}

STRATEGIES: tuple[StrategyId, ...] = tuple(dict.fromkeys(STRATEGY_CODES.values()))


@dataclass(frozen=True)
class Selection:
    """Decoded posture: strategy name and the gripper command it carries (None = unchanged)."""

    strategy: StrategyId | str
    gripper_closed: bool | None = None


def lookup(left: Code | None, right: Code | None) -> Selection:
    """Map a (left, right) posture to a strategy; unknown or missing -> TS0."""
    if left is None or right is None:
        return Selection("TS0")
    name = STRATEGY_CODES.get((left, right))
    if name is not None:
        return Selection(name, False if name.startswith("TS1") else None)
    if left == GRIPPER_CLOSED_LEFT and right in _TS1:
        return Selection(_TS1[right], True)
    return Selection("TS0")


#: Default hysteresis on the flexion coordinate (0 = open reference, 1 = closed), thumb..pinky.
CLOSE_ABOVE: tuple[float, ...] = (0.65,) * 5
OPEN_BELOW: tuple[float, ...] = (0.35,) * 5


class ThresholdError(LtaError, ValueError):
    """Hysteresis thresholds that cannot work (the message names the digit)."""


def check_thresholds(close_above: tuple[float, ...], open_below: tuple[float, ...]) -> None:
    """Raise :class:`ThresholdError` unless there are 5 finite pairs with open_below < close_above."""
    if len(close_above) != 5 or len(open_below) != 5:
        n = (len(close_above), len(open_below))
        raise ThresholdError(f"need 5 thresholds (thumb..pinky), got {n[0]} and {n[1]}")
    for name, c, o in zip(DIGITS, close_above, open_below, strict=True):
        if not (math.isfinite(c) and math.isfinite(o) and o < c):
            raise ThresholdError(f"{name}: open_below {o} must be finite and below close_above {c}")


@dataclass
class DigitDecoder:
    """Flexion (0 = open reference, 1 = closed) -> open/closed per digit with hysteresis.

    Digit ``i`` closes when its flexion exceeds ``close_above[i]`` and opens again
    only below ``open_below[i]``; in between it keeps its state. An operator's
    calibration sets per-digit values (:meth:`set_thresholds`).
    """

    close_above: tuple[float, ...] = CLOSE_ABOVE
    open_below: tuple[float, ...] = OPEN_BELOW
    state: np.ndarray = field(default_factory=lambda: np.zeros(5, dtype=np.int8))

    def __post_init__(self) -> None:
        self.set_thresholds(self.close_above, self.open_below)

    def set_thresholds(self, close_above: tuple[float, ...], open_below: tuple[float, ...]) -> None:
        """Per-digit hysteresis (thumb..pinky); raises :class:`ThresholdError` if unusable."""
        close, open_ = tuple(float(x) for x in close_above), tuple(float(x) for x in open_below)
        check_thresholds(close, open_)
        self.close_above, self.open_below = close, open_
        self._close, self._open = list(close), list(open_)

    def update(self, flexion: np.ndarray | None) -> Code | None:
        if flexion is None:
            return None
        f = np.asarray(flexion, dtype=float)
        if f.shape != (5,):
            return None
        values = f.tolist()
        if not all(math.isfinite(x) for x in values):
            return None
        st = self.state
        code = []
        for i, x in enumerate(values):  # plain floats: 5 digits, every tick, both hands
            s = int(st[i])
            if x > self._close[i]:
                s = 1
            elif x < self._open[i]:
                s = 0
            code.append(s)
        st[:] = code
        return tuple(code)  # type: ignore[return-value]


@dataclass
class StrategySelector:
    """Debounced strategy selection.

    ``debounce_s``: a new posture must be seen continuously this long before it
    takes effect (short finger transitions pass through unrelated codes).
    A stale input (no valid frame for ``timeout_s``) drops to TS0 at once: a
    dropped stream holds the robot.
    """

    debounce_s: float = 0.25
    timeout_s: float = 0.2
    active: Selection = field(default_factory=lambda: Selection("TS0"))
    _candidate: Selection | None = None
    _since: float = 0.0
    _last_valid_t: float | None = None
    left: DigitDecoder = field(default_factory=DigitDecoder)
    right: DigitDecoder = field(default_factory=DigitDecoder)
    left_code: Code | None = None
    right_code: Code | None = None

    def update(
        self, t: float, left_flexion: np.ndarray | None, right_flexion: np.ndarray | None, valid: bool = True
    ) -> Selection:
        if valid:
            self._last_valid_t = t
            self.left_code = self.left.update(left_flexion)
            self.right_code = self.right.update(right_flexion)
        elif self._last_valid_t is None or t - self._last_valid_t > self.timeout_s:
            self.active, self._candidate = Selection("TS0"), None
            return self.active
        else:
            return self.active
        sel = lookup(self.left_code, self.right_code)
        if sel == self.active:
            self._candidate = None
        elif sel != self._candidate:
            self._candidate, self._since = sel, t
        elif t - self._since >= self.debounce_s:
            self.active, self._candidate = sel, None
        return self.active

    def stale(self, t: float) -> Selection:
        """Call when no frame arrived this tick."""
        if self._last_valid_t is None or t - self._last_valid_t > self.timeout_s:
            self.active, self._candidate = Selection("TS0"), None
        return self.active
