"""The console's Calibrate (issue 12): timed prompts on the running input, flexion bars."""

from __future__ import annotations

import numpy as np
from pn_postures import PN_PART1, operator, pn_clip, session_rows

from app.operator.live_calibration import CalibrationSession
from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource
from operator_ui.hand_panel import bar, hands_markdown


class _Clock:
    """The session's clock, moved on by the test: one step per row, 60 rows a second."""

    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def test_prompted_session_calibrates_the_operator_it_saw() -> None:
    """Rows arrive at 60 Hz on the session's clock, as the operator moves: they follow each
    prompt 0.3 s late (still in the last posture meanwhile), which the 0.5 s settle skips;
    a session that took those rows or the wrong prompt's would calibrate fists as open."""
    template = load_bvh(PN_PART1)
    weak = operator(thumb_reach=0.45, finger_reach=0.7, offset_deg=6.0, seed=5)
    rows = {
        c: session_rows(template, [(c, c, 0.5)], weak, 60.0, seed=k) for k, c in enumerate(("00000", "11111"))
    }
    clock = _Clock()
    t0 = clock.t
    s = CalibrationSession(template, "test", prompt_s=2.0, settle_s=0.5, clock=clock)
    said: list[str] = []
    k, posture, asked_at = 0, "11111", clock.t  # starts in fists: the first prompt must change that
    while not s.finished:
        prompt = s.prompt()
        if not said or said[-1] != prompt:
            said.append(prompt)
        asked = "00000" if prompt.startswith("open") else "11111"
        if asked != posture and clock.t - asked_at >= 0.3:
            posture = asked
        elif asked == posture:
            asked_at = clock.t
        s.add(rows[posture][k % len(rows[posture])])
        k += 1
        clock.t = t0 + k / 60
    assert said == [f"{p} ({n} s)" for p in ("open both hands", "make two fists") for n in (2, 1, 0)]
    assert k == 240  # 4 s of prompts at 60 Hz, on the session's clock
    cal = s.result()
    fist = BvhReplaySource(pn_clip(rows["11111"][-1:]), references=cal.references).frame(0)
    open_ = BvhReplaySource(pn_clip(rows["00000"][-1:]), references=cal.references).frame(0)
    assert np.all(fist.left_flexion > 0.8) and np.all(fist.right_flexion > 0.8)
    assert np.all(np.abs(open_.left_flexion) < 0.2) and np.all(np.abs(open_.right_flexion) < 0.2)
    assert cal.source == "console, test"


def test_flexion_bars_show_the_value_and_both_thresholds() -> None:
    b = bar(0.5, 0.35, 0.65)
    assert b.endswith("+0.50") and b.count("█") > 0 and ("|" in b or "┃" in b)
    assert bar(None, 0.35, 0.65).count("█") == 0
    assert bar(1.0, 0.35, 0.65).count("█") > bar(0.0, 0.35, 0.65).count("█")
    hands = {
        "calibration": None,
        "references": "Perception Neuron legacy defaults",
        "prompt": "open both hands (2 s)",
        "left": {"flexion": [0.0, 1.0, 1.0, 1.0, 1.0], "close_above": [0.65] * 5, "open_below": [0.35] * 5},
        "right": {"flexion": None, "close_above": [0.65] * 5, "open_below": [0.35] * 5},
    }
    md = hands_markdown(hands)
    assert "no calibration** (Perception Neuron legacy defaults)" in md and "open both hands" in md
    assert "L thumb" in md and "R pinky" in md
