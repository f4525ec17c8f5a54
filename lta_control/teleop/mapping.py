"""Scaled relative pose mapping, thesis eq 3.14: x_t^target = x_0^target + μ (x_t^m - x_0^m).

Positions: the hand displacement (hip frame) is rotated into the world by the
robot heading latched at the anchor, scaled by ``mu_position`` and added to the
target anchor. Rotations: eq 3.14 adds roll/pitch/yaw differences, which is not
a rotation composition; we apply the hand's rotation increment (hip frame,
mapped to world like positions) scaled on the rotation vector by ``mu_rotation``:
``R_target = Exp(μ_r · Log(Rz ΔR Rzᵀ)) R_target,0`` with ``ΔR = R_t R_0ᵀ``.
Anchors are set on entering a strategy, so leaving through TS0 and re-entering
re-anchors and the robot never jumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from lta_control.types import HandPose


def yaw_rotation(R: np.ndarray) -> np.ndarray:
    """Rotation about world z with the heading of R's x axis."""
    yaw = math.atan2(float(R[1, 0]), float(R[0, 0]))
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class RelativePoseMap:
    """Eq 3.14 for one controlled frame.

    Attributes:
        mu_position: scale μ on hand displacement (dimensionless).
        mu_rotation: scale on the hand rotation increment (dimensionless).
    """

    mu_position: float = 1.0
    mu_rotation: float = 1.0
    _hand0: HandPose | None = None
    _p0: np.ndarray | None = None
    _R0: np.ndarray | None = None
    _Rz: np.ndarray | None = None

    def anchor(
        self, hand: HandPose, p_target: np.ndarray, R_target: np.ndarray, R_heading: np.ndarray
    ) -> None:
        """Latch the hand pose and the current target (world) at strategy entry."""
        self._hand0 = hand
        self._p0 = np.array(p_target, dtype=float)
        self._R0 = np.array(R_target, dtype=float)
        self._Rz = yaw_rotation(R_heading)

    @property
    def anchored(self) -> bool:
        return self._hand0 is not None

    def displacement(self, hand: HandPose) -> tuple[np.ndarray, np.ndarray]:
        """Hand displacement since the anchor in world axes: (dp m, rotation vector rad), unscaled."""
        assert self._hand0 is not None and self._Rz is not None
        dp = self._Rz @ (hand.position - self._hand0.position)
        dR = hand.rotation @ self._hand0.rotation.T
        dw = self._Rz @ pin.log3(dR)
        return dp, dw

    def target(self, hand: HandPose) -> tuple[np.ndarray, np.ndarray]:
        """(p, R) target in world for the current hand pose."""
        assert self._p0 is not None and self._R0 is not None
        dp, dw = self.displacement(hand)
        return self._p0 + self.mu_position * dp, pin.exp3(self.mu_rotation * dw) @ self._R0
