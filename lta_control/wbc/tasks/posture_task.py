"""Joints toward a posture: every actuated joint (TS5's home), or a subset (the loco WBC's
arm regulariser)."""

from __future__ import annotations

import numpy as np

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class PostureTask(Task):
    """Drive actuated joints toward ``q_ref`` (rad, pinocchio q order) with gain K (1/s);
    used by TS5 (home). ``joints_v``: the q̇ indices it acts on (default: every actuated
    joint, 6..nv); the model's revolute joints have q index = q̇ index + 1."""

    structured = True

    def __init__(
        self,
        kin: KinematicModel,
        q_ref: np.ndarray,
        weight: float,
        gain: float,
        name: str = "posture",
        joints_v: np.ndarray | None = None,
    ):
        self.name = name
        self.weight = float(weight)
        self.gain = float(gain)
        self.q_ref = np.asarray(q_ref, dtype=float)
        iv = np.arange(6, kin.nv) if joints_v is None else np.asarray(joints_v, dtype=int)
        self.joints_v = iv
        self._iq = iv + 1
        self._S = np.zeros((len(iv), kin.nv))
        self._S[np.arange(len(iv)), iv] = 1.0
        self._S.setflags(write=False)

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        err = self.q_ref[self._iq] - kin.q[self._iq]
        return self._S * self.weight, self.gain * err * self.weight

    def accumulate(self, kin: KinematicModel, H: np.ndarray, f: np.ndarray) -> None:
        w2 = self.weight * self.weight
        iv = self.joints_v
        H[iv, iv] += w2
        f[iv] -= w2 * self.gain * (self.q_ref[self._iq] - kin.q[self._iq])
