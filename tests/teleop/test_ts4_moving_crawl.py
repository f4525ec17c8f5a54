"""TS4 on the moving crawl (``TeleopConfig.ts4_moving_crawl``), in MuJoCo: the hand's offset
drives it forward without a fall, and with the hand at its anchor it stands (no stepping in
place). The default TS4 keeps the parked-CoM StaticCrawl."""

from __future__ import annotations

import numpy as np
import pytest

from app.backends.mujoco_sim import MujocoSim
from lta_control.gait.moving_crawl import MovingCrawl
from lta_control.gait.static_crawl import StaticCrawl
from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.controller import TeleopController
from lta_control.types import HandPose, OperatorFrame
from robots import registry

DT = 0.002
HAND0 = HandPose(np.array([0.35, -0.25, 0.25]), np.eye(3))
LEFT_HAND = HandPose(np.array([0.35, 0.25, 0.25]), np.eye(3))


def flexion(code: str) -> np.ndarray:
    return np.array([1.3 if c == "1" else 0.0 for c in code])


def drive_ts4(
    moving: bool, offset_m: float, seconds: float
) -> tuple[TeleopController, np.ndarray, np.ndarray]:
    """TS4 (left 10110, right 11111) with the right hand ``offset_m`` forward after 1 s."""
    desc = registry.get("b1_z1")
    ctl = TeleopController(desc, TeleopConfig(ts4_moving_crawl=moving))
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    try:
        start = sim.read().base_pos.copy()
        roll_pitch = 0.0
        for i in range(round(seconds / DT)):
            t = i * DT
            if t < 0.5:
                frame = OperatorFrame(t, HAND0, LEFT_HAND, None, flexion("00000"), flexion("00000"))
            else:
                dp = np.array([offset_m, 0.0, 0.0]) if t > 1.0 else np.zeros(3)
                hand = HandPose(HAND0.position + dp, np.eye(3))
                frame = OperatorFrame(t, hand, LEFT_HAND, None, flexion("10110"), flexion("11111"))
            m = sim.read()
            x, y, z, w = m.base_quat
            roll_pitch = max(roll_pitch, abs(2 * (w * x + y * z)), abs(2 * (w * y - z * x)))
            sim.send(ctl.step(t, m, frame))
            sim.advance(DT)
        end = sim.read().base_pos.copy()
    finally:
        sim.close()
    assert ctl.strategy_name == "TS4"
    return ctl, end - start, np.array(roll_pitch)


def test_ts4_moving_crawl_follows_the_hand_forward():
    ctl, moved, tilt = drive_ts4(True, 0.1, 6.0)  # 10 cm -> 0.09 m/s past the 1 cm deadband
    crawl = ctl.strategy.crawl
    assert isinstance(crawl, MovingCrawl)
    assert crawl.legs_done >= 6
    assert moved[0] == pytest.approx(0.09 * 5.0, rel=0.3)  # commanded from t = 1 s
    assert abs(moved[1]) < 0.05
    assert float(tilt) < 0.3  # sin of roll / pitch: nowhere near a fall


def test_ts4_moving_crawl_stands_with_the_hand_at_its_anchor_and_default_ts4_is_static():
    ctl, moved, _ = drive_ts4(True, 0.0, 2.5)
    assert isinstance(ctl.strategy.crawl, MovingCrawl)
    assert ctl.strategy.crawl.legs_done == 0 and not ctl.strategy.busy
    assert np.linalg.norm(moved[:2]) < 0.01
    ctl, _, _ = drive_ts4(False, 0.0, 1.0)
    assert isinstance(ctl.strategy.crawl, StaticCrawl)


def test_moving_crawl_pulls_the_ik_base_by_its_own_base_feedback():
    """While a moving crawl's problem is installed, the IK base moves MovingCrawlConfig.base_feedback
    of the way to the measured base per tick (TeleopConfig.base_feedback, a full reset, otherwise)."""
    desc = registry.get("b1_z1")
    ctl = TeleopController(desc)
    q0 = ctl.frames.home_q()
    ctl.reset(q0)
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    try:
        m = sim.read()
    finally:
        sim.close()
    assert ctl.problem.base_feedback == ctl.config.base_feedback == 1.0
    ctl.crawl_step(0.0, m, np.zeros(2), 0.0)  # installs the crawl's problem
    gain = ctl.config.ts4_crawl.base_feedback
    assert ctl.problem.base_feedback == gain and 0.0 < gain < 1.0
    for _ in range(3):
        m.base_pos = ctl.q[:3] + np.array([0.01, 0.0, 0.0])  # the body 1 cm ahead of the IK's
        x_ik = float(ctl.q[0])
        ctl.crawl_step(0.0, m, np.zeros(2), 0.0)
        # the pull, plus whatever the standing crawl's IK moved the base this tick (< 0.3 mm)
        assert float(ctl.q[0]) - x_ik == pytest.approx(gain * 0.01, abs=3e-4)
    ctl.problem.reset(("FL", "FR", "RL", "RR"))  # another problem: the config's gain again
    assert ctl.problem.base_feedback == 1.0
