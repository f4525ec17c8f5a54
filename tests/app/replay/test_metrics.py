"""Report metrics on analytic cases."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from app.replay.metrics import sphere_slip

R = 0.03  # m


@pytest.mark.parametrize("axis", [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.6, -0.8, 0.0)])
@pytest.mark.parametrize("angle", [0.05, -0.2, 0.3])
def test_pure_rolling_has_no_slip(axis, angle):
    theta = angle * np.asarray(axis)
    R0 = pin.exp3(np.array([0.1, -0.2, 0.3]))
    R1 = pin.exp3(theta) @ R0
    dp = np.cross(theta, [0.0, 0.0, R])  # the centre of a sphere rolling about a fixed horizontal axis
    assert np.linalg.norm(sphere_slip(dp, R0, R1, R)) < 1e-12
    assert np.linalg.norm(dp) == pytest.approx(R * abs(angle))


def test_sliding_without_turning_is_all_slip():
    dp = np.array([0.004, -0.003, 0.0])
    assert np.allclose(sphere_slip(dp, np.eye(3), np.eye(3), R), dp)


def test_turning_in_place_is_slip_of_the_rolling_distance():
    """A foot that turns without its centre moving skids by r·θ at the contact."""
    theta = np.array([0.0, 0.2, 0.0])
    s = sphere_slip(np.zeros(3), np.eye(3), pin.exp3(theta), R)
    assert np.linalg.norm(s) == pytest.approx(R * 0.2)


def test_yaw_about_the_vertical_does_not_roll():
    s = sphere_slip(np.zeros(3), np.eye(3), pin.exp3(np.array([0.0, 0.0, 0.5])), R)
    assert np.linalg.norm(s) < 1e-12


def test_a_joint_on_its_limit_is_not_a_violation_past_the_tolerance_it_is():
    """Honest limit counting (issue 12): the simulator's 3e-9 rad overshoot of a joint held on
    its limit is reported as the largest excess, not counted; past 1e-4 rad it counts."""
    from app.replay.metrics import ReplayMetrics, TickInfo
    from robots import registry

    desc = registry.get("b1_z1")
    m = ReplayMetrics(desc=desc, wbc=True)
    q = np.concatenate([[0.0, 0.0, desc.home_base_height, 0.0, 0.0, 0.0, 1.0], [j.home for j in desc.joints]])
    info = TickInfo("TS0", False, None, (), False, 100.0, 50.0)
    g = [j.name for j in desc.joints].index(desc.gripper_joint)
    zero = np.zeros(len(desc.joints))
    for excess, counted in ((3e-9, 0), (5e-5, 0), (2e-4, 1)):
        qq = q.copy()
        qq[7 + g] = desc.joints[g].upper + excess
        m.update(0.0, qq, zero, 0.002, info)
        assert m.position_violations == counted
    s = m.summary()
    assert s["joint_position_limit_max_excess"] == pytest.approx(2e-4)
    assert s["joint_position_limit_tolerance"] == 1e-4 and s["joint_position_limit_violations"] == 1
