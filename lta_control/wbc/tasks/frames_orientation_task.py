"""Roll/pitch of several frames held (the stance shanks), one structured task."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class FramesOrientationTask(Task):
    """Hold the orientation of several frames about selected world axes, one stacked task.

    Used for the stance shanks (roll and pitch): one task for all stance feet costs one
    row stack instead of one task each (the 500 Hz budget is ~200 µs). Targets are the
    orientations latched by :meth:`add`; eq 3.9 law with gain K (1/s), no feed-forward.
    """

    def __init__(self, kin: KinematicModel, axes_weights: np.ndarray, gain: float, name: str = "frames_ori"):
        self.name = name
        self.gain = float(gain)
        w = np.asarray(axes_weights, dtype=float).reshape(3)
        self._rows = np.flatnonzero(w > 0.0) + 3
        self._w = w[self._rows - 3]
        # Row selections as slices where contiguous (roll+pitch: 3:5): views, no copies.
        r = self._rows
        contiguous = r.size > 0 and np.array_equal(r, np.arange(r[0], r[-1] + 1))
        self._jsel = slice(int(r[0]), int(r[-1]) + 1) if contiguous else r
        self._esel = slice(int(r[0]) - 3, int(r[-1]) - 2) if contiguous else r - 3
        self._fids: dict[str, int] = {}
        self._R: dict[str, np.ndarray] = {}
        self._kin = kin
        self._tiled: dict[int, np.ndarray] = {}  # per-row weights for n frames

    def add(self, key: str, frame: str) -> None:
        """Start holding ``frame`` at its current orientation."""
        fid = self._kin.frame_id(frame)
        self._fids[key] = fid
        self._R[key] = self._kin.placement(fid).rotation.copy()

    def remove(self, key: str) -> None:
        self._fids.pop(key, None)
        self._R.pop(key, None)

    def __len__(self) -> int:
        return len(self._fids)

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        n = len(self._fids)
        if n == 0:
            return np.zeros((0, kin.nv)), np.zeros(0)
        jsel, esel, m = self._jsel, self._esel, len(self._rows)
        A = np.empty((n * m, kin.nv))
        err = np.empty(n * m)
        log3, R = pin.log3, self._R
        for i, (k, fid) in enumerate(self._fids.items()):
            A[i * m : (i + 1) * m] = kin.jacobian(fid)[jsel]
            err[i * m : (i + 1) * m] = log3(R[k] @ kin.placement(fid).rotation.T)[esel]
        wt = self._tiled.get(n)
        if wt is None:
            wt = self._tiled[n] = np.tile(self._w, n)
        A *= wt[:, None]
        err *= self.gain * wt
        return A, err
