"""The console's Calibrate (issue 12): timed prompts on the running input, flexion bars."""

from __future__ import annotations

import numpy as np
from pn_postures import PN_PART1, operator, pn_clip, session_rows

from app.operator.live_calibration import CalibrationSession
from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource
from operator_ui.hand_panel import bar, hands_markdown


def test_prompted_session_calibrates_the_operator_it_saw() -> None:
    """Rows are fed as the operator would move: open while asked to open, fists when asked
    for fists (the session's own prompt is polled; no sleeps)."""
    template = load_bvh(PN_PART1)
    weak = operator(thumb_reach=0.45, finger_reach=0.7, offset_deg=6.0, seed=5)
    rows = {
        c: session_rows(template, [(c, c, 0.5)], weak, 60.0, seed=k) for k, c in enumerate(("00000", "11111"))
    }
    s = CalibrationSession(template, "test", prompt_s=0.3, settle_s=0.1)
    k = 0
    while not s.finished:
        code = "00000" if s.prompt().startswith("open") else "11111"
        s.add(rows[code][k % len(rows[code])])
        k += 1
    cal = s.result()
    fist = BvhReplaySource(pn_clip(rows["11111"][-1:]), references=cal.references)
    assert np.all(fist.frame(0).left_flexion > 0.8) and np.all(fist.frame(0).right_flexion > 0.8)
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
