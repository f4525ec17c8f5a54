"""The operator's record gesture: fires once after its hold, needs a release, and cannot be
confused with a Table 3.1 posture."""

from __future__ import annotations

from lta_control.teleop.hand_code import _TS1, GRIPPER_CLOSED_LEFT, STRATEGY_CODES
from lta_control.teleop.record_gesture import RECORD_DISCARD, RECORD_TOGGLE, GestureConfig, RecordGesture
from lta_control.types import code


def _feed(g: RecordGesture, left, right, n: int) -> list[str]:
    return [f for _ in range(n) if (f := g.update(left, right)) is not None]


def test_toggle_fires_once_after_the_hold_and_again_only_after_a_release() -> None:
    g = RecordGesture(GestureConfig(hold_s=0.1, dt=0.002))  # 50 ticks
    assert _feed(g, RECORD_TOGGLE, RECORD_TOGGLE, 49) == []
    assert _feed(g, RECORD_TOGGLE, RECORD_TOGGLE, 1) == ["toggle"]
    assert _feed(g, RECORD_TOGGLE, RECORD_TOGGLE, 500) == []  # held on: no repeat
    _feed(g, code("00000"), code("00000"), 1)
    assert _feed(g, RECORD_TOGGLE, RECORD_TOGGLE, 50) == ["toggle"]


def test_discard_needs_both_hands_and_an_unbroken_hold() -> None:
    g = RecordGesture(GestureConfig(hold_s=0.1, dt=0.002))
    assert _feed(g, RECORD_DISCARD, code("00000"), 100) == []  # one hand only
    assert _feed(g, RECORD_DISCARD, RECORD_DISCARD, 30) == []
    assert _feed(g, None, RECORD_DISCARD, 1) == []  # finger data lost: the hold restarts
    assert _feed(g, RECORD_DISCARD, RECORD_DISCARD, 49) == []
    assert _feed(g, RECORD_DISCARD, RECORD_DISCARD, 1) == ["discard"]


def test_gestures_are_four_digits_from_every_strategy_and_gripper_posture() -> None:
    postures = [(*left, *right) for left, right in STRATEGY_CODES]
    postures += [(*GRIPPER_CLOSED_LEFT, *right) for right in _TS1]
    for g in (RECORD_TOGGLE, RECORD_DISCARD):
        both = (*g, *g)
        assert min(sum(a != b for a, b in zip(both, p, strict=True)) for p in postures) >= 4
    assert RECORD_TOGGLE != RECORD_DISCARD
