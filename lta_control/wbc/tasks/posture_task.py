"""Every joint toward a posture (TS5's home)."""

from __future__ import annotations

import numpy as np

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class PostureTask(Task):
    """Drive actuated joints toward ``q_ref`` (rad) with gain K (1/s); used by TS5 (home)."""

    structured = True

    def __init__(
        self, kin: KinematicModel, q_ref: np.ndarray, weight: float, gain: float, name: str = "posture"
    ):
        self.name = name
        self.weight = float(weight)
        self.gain = float(gain)
        self.q_ref = np.asarray(q_ref, dtype=float)
        n = kin.nv - 6
        self._S = np.zeros((n, kin.nv))
        self._S[:, 6:] = np.eye(n)
        self._S.setflags(write=False)

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        err = self.q_ref[7:] - kin.q[7:]
        return self._S * self.weight, self.gain * err * self.weight

    def accumulate(self, kin: KinematicModel, H: np.ndarray, f: np.ndarray) -> None:
        w2 = self.weight * self.weight
        n = H.shape[0]
        H.flat[6 * n + 6 :: n + 1] += w2
        f[6:] -= w2 * self.gain * (self.q_ref[7:] - kin.q[7:])
