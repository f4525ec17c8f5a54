"""Joint position tracking of the policy's references, thesis eq 6.15."""

from __future__ import annotations

import numpy as np

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class JointTrackingTask(Task):
    """``A = S``, ``b = K_p^Jnt (q_ref − q)/δt + K_d^Jnt (−q̇)`` on selected joints (eq 6.15).

    ``v_idx``: the q̇ indices of the tracked joints (the legs); S selects them, other
    joints (the arm) get no row. ``q_ref`` (rad) and ``dq`` (rad/s, the joints' current
    rates) are in ``v_idx`` order; q is read from the IK model at ``v_idx + 1`` (q has one
    more entry than q̇ for the free flyer's quaternion). Thesis gains: K_p = 0.45
    (dimensionless: the fraction of the error asked for per tick), K_d = 0.001 s.
    Structured: adds to the diagonal of H directly (eq 6.13's unit weight by default;
    ``weight`` w scales the rows, so w² is added to H).
    """

    structured = True

    def __init__(
        self,
        kin: KinematicModel,
        v_idx: np.ndarray,
        kp: float = 0.45,
        kd: float = 0.001,
        dt: float = 0.002,
        name: str = "joint_tracking",
        weight: float = 1.0,
    ) -> None:
        self.name = name
        self.weight = float(weight)
        self.v_idx = np.asarray(v_idx, dtype=int)
        self.q_idx = self.v_idx + 1
        self.kp, self.kd, self.dt = float(kp), float(kd), float(dt)
        self.q_ref = kin.q[self.q_idx].copy()
        self.dq = np.zeros(len(self.v_idx))
        self._S = np.zeros((len(self.v_idx), kin.nv))
        self._S[np.arange(len(self.v_idx)), self.v_idx] = 1.0
        self._S.setflags(write=False)

    def desired_rates(self, kin: KinematicModel) -> np.ndarray:
        return self.kp * (self.q_ref - kin.q[self.q_idx]) / self.dt - self.kd * self.dq

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        w = self.weight
        return self._S * w, self.desired_rates(kin) * w

    def accumulate(self, kin: KinematicModel, H: np.ndarray, f: np.ndarray) -> None:
        w2 = self.weight * self.weight
        H[self.v_idx, self.v_idx] += w2
        f[self.v_idx] -= w2 * self.desired_rates(kin)
