"""Joint-velocity damping toward the previous solution, eq 3.11, with a manipulability gradient."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class JointTask(Task):
    """Joint-space task of eq 3.11 on the actuated joints.

    ``A_Jnt = w_mnp S + w_prev S``, ``b_Jnt = w_mnp ∇f(q) + w_prev q̇*_prev`` with
    ``w_mnp + w_prev = 1`` (thesis). S selects the actuated joints (not the base).
    ``gradient`` returns ∇f for the current configuration (see manipulability).
    """

    structured = True

    def __init__(
        self,
        kin: KinematicModel,
        weight: float,
        w_mnp: float,
        gradient: Callable[[KinematicModel], np.ndarray] | None,
        name: str = "joint",
    ) -> None:
        if not 0.0 <= w_mnp <= 1.0:
            raise ValueError(f"w_mnp must lie in [0, 1] (w_mnp + w_prev = 1), got {w_mnp}")
        self.name = name
        self.weight = float(weight)
        self.w_mnp = float(w_mnp)
        self.w_prev = 1.0 - self.w_mnp
        self.gradient = gradient
        self.dq_prev = np.zeros(kin.nv)
        n = kin.nv - 6
        S = np.zeros((n, kin.nv))
        S[:, 6:] = np.eye(n)
        S.setflags(write=False)
        self._S = S

    def target_velocity(self, kin: KinematicModel) -> np.ndarray:
        b = self.w_prev * self.dq_prev[6:]
        if self.gradient is not None and self.w_mnp > 0.0:
            b = b + self.w_mnp * self.gradient(kin)[6:]
        return b

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        return self._S * self.weight, self.target_velocity(kin) * self.weight

    def accumulate(self, kin: KinematicModel, H: np.ndarray, f: np.ndarray) -> None:
        # A = w S with S selecting the joints: AᵀA is diagonal, no matrix product needed.
        w2 = self.weight * self.weight
        n = H.shape[0]
        H.flat[6 * n + 6 :: n + 1] += w2
        f[6:] -= w2 * self.target_velocity(kin)
