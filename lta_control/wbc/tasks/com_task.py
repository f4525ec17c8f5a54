"""The centre of mass toward a target, eq 3.10."""

from __future__ import annotations

import numpy as np

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class ComTask(Task):
    """CoM tracking, eq 3.10 with the eq 3.9 law: ẋ_CoM = ẋ_target + K (x_target - x_CoM).

    ``weights`` (3,) per world axis; the desired velocity of the last call is kept
    in :attr:`desired_velocity` for the residual D of eq 3.13.
    """

    def __init__(self, kin: KinematicModel, weights: np.ndarray, gain: float, name: str = "com") -> None:
        self.name = name
        self.gain = float(gain)
        self.weights = np.asarray(weights, dtype=float).reshape(3)
        self.target = kin.com.copy()
        self.v_target = np.zeros(3)
        self.desired_velocity = np.zeros(3)

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        self.desired_velocity = self.v_target + self.gain * (self.target - kin.com)
        w = self.weights
        return kin.J_com * w[:, None], self.desired_velocity * w
