"""The kinematic walker's attitude damping: the base target's tilt against the body rates."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.policies.kinematic_walker import _tilt_against
from lta_control.types import BaseState


def _state(R: np.ndarray, omega_world: np.ndarray) -> BaseState:
    q = pin.Quaternion(R)
    return BaseState(np.zeros(3), np.array([q.x, q.y, q.z, q.w]), np.zeros(3), omega_world)


def test_level_base_tilts_against_its_roll_and_pitch_rates():
    R = _tilt_against(_state(np.eye(3), np.array([0.4, -0.2, 5.0])), 0.05)
    # −0.05 s × (0.4, −0.2) rad/s about x and y; the yaw rate is not damped
    np.testing.assert_allclose(pin.log3(R), [-0.02, 0.01, 0.0], atol=1e-12)


def test_rates_are_taken_in_the_body_frame():
    # heading 90°: a world-x rate is a body −y rate (pitch), so the tilt is about body y
    Rz = pin.utils.rotate("z", np.pi / 2)
    R = _tilt_against(_state(Rz, np.array([1.0, 0.0, 0.0])), 0.1)
    np.testing.assert_allclose(pin.log3(R), [0.0, 0.1, 0.0], atol=1e-12)
    # and a rolled base: its own x rate is damped about its own x
    Rx = pin.utils.rotate("x", 0.3)
    R = _tilt_against(_state(Rx, Rx @ np.array([0.0, 0.5, 0.0])), 0.1)
    np.testing.assert_allclose(pin.log3(R), [0.0, -0.05, 0.0], atol=1e-12)
