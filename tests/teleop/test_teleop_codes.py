"""Hand postures → strategies (thesis Table 3.1), debounce, stale input, eq 3.14 mapping."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from lta_control.teleop.hand_code import (
    STRATEGIES,
    STRATEGY_CODES,
    DigitDecoder,
    Selection,
    StrategySelector,
    ThresholdError,
    code,
    lookup,
)
from lta_control.teleop.mapping import RelativePoseMap, yaw_rotation
from lta_control.types import HandPose

#: Thesis Table 3.1, left and right hand (thumb..pinky, 1 = closed). TS3b's cell is
#: empty in the thesis; the project fills it with 00001 (hand_code module docstring).
TABLE_3_1 = [
    ("TS0", "00000", "00000"),
    ("TS1a", "00000", "11111"),
    ("TS1b", "00000", "00111"),
    ("TS1c", "00000", "01111"),
    ("TS2a", "11111", "01111"),
    ("TS2b", "11111", "00111"),
    ("TS3a", "01111", "00111"),
    ("TS3b", "00001", "00111"),
    ("TS3c", "00111", "00111"),
    ("TS3d", "00011", "00111"),
    ("TS4", "11111", "10110"),
    ("TS5", "11111", "11111"),
]
ALL_CODES = ["".join(b) for b in itertools.product("01", repeat=5)]
DT = 0.002


@pytest.mark.parametrize(("name", "left", "right"), TABLE_3_1)
def test_table_3_1_row_decodes_to_its_strategy(name, left, right):
    sel = lookup(code(left), code(right))
    assert sel.strategy == name
    # TS1 codes open the gripper (left 00000); no other strategy touches it.
    assert sel.gripper_closed is (False if name.startswith("TS1") else None)


def test_table_is_complete_and_unambiguous():
    assert len(STRATEGY_CODES) == len(TABLE_3_1)
    assert set(STRATEGIES) == {name for name, _, _ in TABLE_3_1}
    assert len({(lf, rt) for _, lf, rt in TABLE_3_1}) == len(TABLE_3_1)


@pytest.mark.parametrize(("name", "right"), [("TS1a", "11111"), ("TS1b", "00111"), ("TS1c", "01111")])
def test_gripper_gesture_left_thumb_closes_in_ts1(name, right):
    assert lookup(code("10000"), code(right)) == Selection(name, True)
    assert lookup(code("00000"), code(right)) == Selection(name, False)


def test_gripper_gesture_only_with_ts1_right_codes():
    for right in ("00000", "10110", "11110", "00011"):
        assert lookup(code("10000"), code(right)).strategy == "TS0"


def test_every_other_posture_is_ts0():
    known = {(lf, rt) for _, lf, rt in TABLE_3_1}
    gripper = {("10000", rt) for rt in ("11111", "00111", "01111")}
    n_ts0 = 0
    for lf, rt in itertools.product(ALL_CODES, ALL_CODES):
        sel = lookup(code(lf), code(rt))
        if (lf, rt) in known or (lf, rt) in gripper:
            assert sel.strategy != "TS0" or (lf, rt) == ("00000", "00000")
        else:
            assert sel == Selection("TS0"), (lf, rt, sel)
            n_ts0 += 1
    assert n_ts0 == 1024 - len(known) - len(gripper)


def test_missing_hand_is_ts0():
    assert lookup(None, code("11111")) == Selection("TS0")
    assert lookup(code("00000"), None) == Selection("TS0")
    assert lookup(None, None) == Selection("TS0")


@pytest.mark.parametrize("bad", ["0000", "000000", "00200", "0a000", ""])
def test_code_rejects_malformed_strings(bad):
    with pytest.raises(ValueError, match="5 digits"):
        code(bad)


# -- DigitDecoder ------------------------------------------------------------------------------


def test_digit_decoder_hysteresis_on_the_flexion_coordinate():
    dec = DigitDecoder()  # every digit: close above 0.65, open below 0.35 (0 open .. 1 closed)
    f = lambda v: np.array([0.0, v, v, v, v])  # noqa: E731
    assert dec.update(f(0.5)) == (0, 0, 0, 0, 0)  # between thresholds, starting open: stays open
    assert dec.update(f(0.66)) == (0, 1, 1, 1, 1)
    assert dec.update(f(0.5)) == (0, 1, 1, 1, 1)  # between thresholds, closed: stays closed
    assert dec.update(f(0.36)) == (0, 1, 1, 1, 1)
    assert dec.update(f(0.34)) == (0, 0, 0, 0, 0)
    assert dec.update(f(0.64)) == (0, 0, 0, 0, 0)
    assert dec.update(f(-0.5)) == (0, 0, 0, 0, 0)  # more open than the open reference


def test_digit_decoder_per_digit_thresholds_from_a_calibration():
    dec = DigitDecoder()
    dec.set_thresholds((0.8, 0.6, 0.6, 0.6, 0.6), (0.5, 0.4, 0.4, 0.4, 0.4))
    assert dec.update(np.array([0.7, 0.7, 0, 0, 0])) == (0, 1, 0, 0, 0)  # 0.7 closes the index only
    assert dec.update(np.array([0.9, 0.45, 0, 0, 0])) == (1, 1, 0, 0, 0)
    assert dec.update(np.array([0.55, 0.35, 0, 0, 0])) == (1, 0, 0, 0, 0)
    with pytest.raises(ThresholdError, match="ring"):
        dec.set_thresholds((0.6,) * 5, (0.4, 0.4, 0.4, 0.7, 0.4))
    with pytest.raises(ThresholdError, match="5 thresholds"):
        DigitDecoder(close_above=(0.6,) * 4)


def test_digit_decoder_missing_or_invalid_is_none_and_keeps_state():
    dec = DigitDecoder()
    dec.update(np.full(5, 1.2))
    assert dec.update(None) is None
    assert dec.update(np.array([0.0, np.nan, 0.0, 0.0, 0.0])) is None
    assert dec.update(np.array([0.0, 0.0, np.inf, 0.0, 0.0])) is None
    assert dec.update(np.zeros(4)) is None
    assert dec.update(np.full(5, 0.7)) == (1, 1, 1, 1, 1)  # state survived the bad samples


# -- StrategySelector --------------------------------------------------------------------------


def flexion(s: str) -> np.ndarray:
    return np.array([1.3 if c == "1" else 0.0 for c in s])


def feed(sel: StrategySelector, t0: float, t1: float, left: str, right: str, valid: bool = True):
    """Feed one posture at 500 Hz over [t0, t1); returns [(t, active strategy)]."""
    out = []
    for i in range(round((t1 - t0) / DT)):
        t = t0 + i * DT
        out.append((t, sel.update(t, flexion(left), flexion(right), valid).strategy))
    return out


def test_short_posture_never_takes_effect():
    sel = StrategySelector(debounce_s=0.25, timeout_s=0.2)
    feed(sel, 0.0, 0.5, "00000", "00000")
    hist = feed(sel, 0.5, 0.7, "00000", "11111")  # TS1a for 0.2 s < 0.25 s
    hist += feed(sel, 0.7, 1.5, "00000", "00000")
    assert {s for _, s in hist} == {"TS0"}


def test_long_posture_takes_effect_after_debounce():
    sel = StrategySelector(debounce_s=0.25, timeout_s=0.2)
    feed(sel, 0.0, 0.5, "00000", "00000")
    hist = feed(sel, 0.5, 1.2, "11111", "11111")  # TS5 from t = 0.5
    t_switch = next(t for t, s in hist if s == "TS5")
    assert 0.75 - 1e-9 <= t_switch <= 0.75 + DT + 1e-9
    assert all(s == "TS0" for t, s in hist if t < t_switch)
    assert all(s == "TS5" for t, s in hist if t >= t_switch)


def test_transitional_codes_reset_the_debounce():
    sel = StrategySelector(debounce_s=0.25, timeout_s=0.2)
    hist = feed(sel, 0.0, 0.2, "00000", "11111")
    hist += feed(sel, 0.2, 0.21, "00000", "01111")  # finger passes through TS1c for 10 ms
    hist += feed(sel, 0.21, 0.6, "00000", "11111")
    t_switch = next(t for t, s in hist if s == "TS1a")
    assert t_switch >= 0.21 + 0.25 - 1e-9
    assert "TS1c" not in {s for _, s in hist}


def test_stale_stream_drops_to_ts0_after_timeout():
    sel = StrategySelector(debounce_s=0.25, timeout_s=0.2)
    feed(sel, 0.0, 0.5, "00000", "11111")
    assert sel.active.strategy == "TS1a"
    t_last = 0.5 - DT
    assert sel.stale(t_last + 0.1).strategy == "TS1a"  # within the timeout: hold
    assert sel.stale(t_last + 0.2).strategy == "TS1a"
    assert sel.stale(t_last + 0.2 + DT).strategy == "TS0"
    # A stream that never delivered anything is TS0 at once.
    assert StrategySelector().stale(10.0).strategy == "TS0"


def test_invalid_frames_drop_to_ts0_after_timeout():
    sel = StrategySelector(debounce_s=0.25, timeout_s=0.2)
    feed(sel, 0.0, 0.5, "11111", "11111")
    assert sel.active.strategy == "TS5"
    hist = feed(sel, 0.5, 1.0, "11111", "11111", valid=False)
    t_drop = next(t for t, s in hist if s == "TS0")
    assert 0.5 - DT + 0.2 - 1e-9 <= t_drop <= 0.5 - DT + 0.2 + DT + 1e-9
    assert all(s == "TS5" for t, s in hist if t < t_drop)
    # The stream comes back with the same posture: debounced again, not instant.
    hist = feed(sel, 1.0, 1.5, "11111", "11111")
    t_back = next(t for t, s in hist if s == "TS5")
    assert t_back >= 1.25 - 1e-9


def test_missing_finger_data_is_ts0_after_debounce():
    sel = StrategySelector(debounce_s=0.25, timeout_s=0.2)
    feed(sel, 0.0, 0.5, "00000", "11111")
    hist = [(0.5 + i * DT, sel.update(0.5 + i * DT, None, flexion("11111")).strategy) for i in range(200)]
    t_drop = next(t for t, s in hist if s == "TS0")
    assert t_drop <= 0.75 + DT + 1e-9  # an unknown posture, debounced like any other


# -- RelativePoseMap (eq 3.14) -----------------------------------------------------------------


def rz(a: float) -> np.ndarray:
    return pin.exp3(np.array([0.0, 0.0, a]))


@pytest.fixture
def anchored():
    rng = np.random.default_rng(3)
    hand0 = HandPose(np.array([0.4, -0.2, 0.3]), pin.exp3(rng.normal(size=3)))
    p0 = np.array([1.0, 2.0, 0.8])
    R0 = pin.exp3(rng.normal(size=3))
    heading = rz(0.7) @ pin.exp3(np.array([0.1, -0.2, 0.0]))  # yaw 0.7 with some roll/pitch
    m = RelativePoseMap(mu_position=0.5, mu_rotation=0.3)
    assert not m.anchored
    m.anchor(hand0, p0, R0, heading)
    assert m.anchored
    return m, hand0, p0, R0


def test_yaw_rotation_extracts_heading():
    R = rz(0.7) @ pin.exp3(np.array([0.1, -0.2, 0.0]))
    Rz = yaw_rotation(R)
    assert np.allclose(Rz, rz(np.arctan2(R[1, 0], R[0, 0])))
    assert np.allclose(yaw_rotation(rz(-2.5)), rz(-2.5))


def test_map_at_anchor_is_anchored_target(anchored):
    m, hand0, p0, R0 = anchored
    p, R = m.target(hand0)
    assert np.allclose(p, p0, atol=1e-12) and np.allclose(R, R0, atol=1e-12)


def test_map_displacement_is_scaled_and_turned_by_heading(anchored):
    m, hand0, p0, R0 = anchored
    Rz = yaw_rotation(rz(0.7) @ pin.exp3(np.array([0.1, -0.2, 0.0])))
    for dp in (np.array([0.1, 0.0, 0.0]), np.array([0.0, -0.05, 0.02]), np.array([0.03, 0.04, -0.1])):
        p, R = m.target(HandPose(hand0.position + dp, hand0.rotation))
        assert np.allclose(p, p0 + 0.5 * Rz @ dp, atol=1e-12)
        assert np.allclose(R, R0, atol=1e-12)  # pure translation: orientation unchanged
    # Roll/pitch of the heading frame do not tilt the mapping: horizontal stays horizontal.
    p, _ = m.target(HandPose(hand0.position + np.array([0.2, 0.0, 0.0]), hand0.rotation))
    assert abs(p[2] - p0[2]) < 1e-12
    # Hand forward (hip x) with heading 0.7 rad: target moves along (cos 0.7, sin 0.7).
    m2 = RelativePoseMap(0.5, 0.3)
    m2.anchor(hand0, p0, R0, rz(0.7))
    p, _ = m2.target(HandPose(hand0.position + np.array([0.2, 0.0, 0.0]), hand0.rotation))
    assert np.allclose(p - p0, 0.1 * np.array([np.cos(0.7), np.sin(0.7), 0.0]), atol=1e-12)


@pytest.mark.parametrize("theta", [0.3, -1.0, 2.0])
def test_map_hand_yaw_gives_scaled_target_yaw(anchored, theta):
    m, hand0, p0, R0 = anchored
    p, R = m.target(HandPose(hand0.position, rz(theta) @ hand0.rotation))
    assert np.allclose(p, p0, atol=1e-12)
    # The increment from R0 is a rotation about world z by mu_r * theta.
    assert np.allclose(pin.log3(R @ R0.T), [0.0, 0.0, 0.3 * theta], atol=1e-9)


def test_map_hand_roll_is_turned_by_heading():
    hand0 = HandPose(np.zeros(3), np.eye(3))
    m = RelativePoseMap(1.0, 1.0)
    m.anchor(hand0, np.zeros(3), np.eye(3), rz(np.pi / 2))  # robot faces world +y
    _, R = m.target(HandPose(np.zeros(3), pin.exp3(np.array([0.2, 0.0, 0.0]))))  # roll about hip x
    assert np.allclose(pin.log3(R), [0.0, 0.2, 0.0], atol=1e-9)  # = rotation about world y


def test_reanchoring_gives_no_jump(anchored):
    m, hand0, p0, _R0 = anchored
    hand1 = HandPose(hand0.position + np.array([0.1, 0.05, 0.0]), rz(0.4) @ hand0.rotation)
    p1, R1 = m.target(hand1)
    assert np.linalg.norm(p1 - p0) > 0.01
    # TS0: the operator moves the hand while nothing follows, then re-enters.
    hand2 = HandPose(hand1.position + np.array([-0.3, 0.2, 0.1]), rz(-1.0) @ hand1.rotation)
    m.anchor(hand2, p1, R1, rz(0.7))
    p2, R2 = m.target(hand2)
    assert np.allclose(p2, p1, atol=1e-12) and np.allclose(R2, R1, atol=1e-12)
    # From there on it follows relative motion again.
    p3, _ = m.target(HandPose(hand2.position + np.array([0.02, 0.0, 0.0]), hand2.rotation))
    assert np.allclose(p3 - p1, 0.5 * rz(0.7) @ np.array([0.02, 0.0, 0.0]), atol=1e-12)
