"""M_cmd's pointing orientation (thesis eqs 6.4-6.8) on known vectors."""

from __future__ import annotations

import numpy as np
import pytest

from lta_control.policies.ee_command import ee_target_world, pointing_rotation, rot_z, rpy


def test_forward_is_identity() -> None:
    np.testing.assert_allclose(pointing_rotation(np.array([2.0, 0.0, 0.0])), np.eye(3), atol=1e-12)


def test_left_is_yaw_quarter_turn() -> None:
    R = pointing_rotation(np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(R[:, 0], [0, 1, 0], atol=1e-12)  # x̂ at the target
    np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)  # ẑ up
    np.testing.assert_allclose(R[:, 1], [-1, 0, 0], atol=1e-12)  # ŷ = ẑ × x̂
    np.testing.assert_allclose(rpy(R), [0, 0, np.pi / 2], atol=1e-12)


def test_forward_and_down_is_pitch() -> None:
    R = pointing_rotation(np.array([1.0, 0.0, -1.0]))
    np.testing.assert_allclose(rpy(R), [0.0, np.pi / 4, 0.0], atol=1e-12)  # nose down = +pitch
    np.testing.assert_allclose(R[:, 2], [np.sqrt(0.5), 0, np.sqrt(0.5)], atol=1e-12)


def test_roll_adjustment_keeps_pointing() -> None:
    d = np.array([0.5, 0.3, 0.2])
    R = pointing_rotation(d, roll=0.7)
    np.testing.assert_allclose(R[:, 0], d / np.linalg.norm(d), atol=1e-12)
    R0 = pointing_rotation(d)
    assert np.isclose(R[:, 2] @ R0[:, 2], np.cos(0.7))


@pytest.mark.parametrize("d", [[0, 0, 1.0], [0, 0, -1.0], [1e-9, 0, -1.0]])
def test_straight_up_or_down_is_a_rotation(d) -> None:
    R = pointing_rotation(np.array(d))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
    assert np.isclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(R[:, 0], np.array(d) / np.linalg.norm(d), atol=1e-6)


def test_random_directions_give_the_pointing_frame_as_a_proper_rotation() -> None:
    rng = np.random.default_rng(0)
    for d in rng.normal(size=(50, 3)):
        R = pointing_rotation(d)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(R), 1.0)
        x = d / np.linalg.norm(d)
        np.testing.assert_allclose(R[:, 0], x, atol=1e-12)  # x̂ along the direction
        up = np.array([0.0, 0.0, 1.0]) - x[2] * x  # eq 6.5: world up made orthogonal to x̂
        np.testing.assert_allclose(R[:, 2], up / np.linalg.norm(up), atol=1e-12)
        np.testing.assert_allclose(R[:, 1], np.cross(R[:, 2], R[:, 0]), atol=1e-12)  # ŷ = ẑ × x̂
        assert R[2, 1] == pytest.approx(0.0, abs=1e-12)  # ŷ horizontal: no roll


def test_target_frames_follow_base_xy_and_yaw_not_height() -> None:
    base = np.array([1.0, 2.0, 0.45])
    p, R = ee_target_world(np.array([0.6, 0.0, 0.45]), base, np.pi / 2)
    np.testing.assert_allclose(p, [1.0, 2.6, 0.45], atol=1e-12)  # x_B turned 90°, z world
    np.testing.assert_allclose(R, rot_z(np.pi / 2), atol=1e-12)  # level, facing +y
    p2, _ = ee_target_world(np.array([0.6, 0.0, 0.45]), base + np.array([0, 0, 0.2]), np.pi / 2)
    assert p2[2] == 0.45  # base height does not feed back into z
