"""A frame's pose (or some of its six DoFs) toward a target, eqs 3.8-3.9."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task, frame_error


class FrameTask(Task):
    """Cartesian velocity task on one frame, eq 3.9: ẋ = ẋ_target + K (x_target - x).

    Attributes:
        weights: (6,) per-DoF weight ``[x, y, z, roll, pitch, yaw]`` (world axes);
            a zero weight masks that DoF out of the task.
        gain: K in 1/s. With the 500 Hz loop, K·dt must stay below 1.
        p_target: (3,) m, world.  R_target: (3, 3) world <- frame.
        v_target: (6,) feed-forward twist [m/s, rad/s], world axes.
        max_speed: (linear m/s, angular rad/s) cap on the norm of the feedback term
            K·e (eq 3.9 has none; default: no cap). A target that jumps (a mocap glitch,
            a UI nudge) otherwise asks for K·Δx at once (3 m/s for 2 cm at K = 150):
            every joint saturates, the body lurches and, in MuJoCo, the feet slip.
            With a cap the frame slews to the new target at that speed instead.
    """

    def __init__(
        self,
        kin: KinematicModel,
        frame: str,
        weights: np.ndarray,
        gain: float,
        name: str = "",
        max_speed: tuple[float, float] = (np.inf, np.inf),
    ) -> None:
        self.name = name or f"frame:{frame}"
        self.frame = frame
        self.fid = kin.frame_id(frame)
        self.gain = float(gain)
        self.max_speed = (float(max_speed[0]), float(max_speed[1]))
        self.set_weights(weights)
        M = kin.placement(self.fid)
        self.p_target = M.translation.copy()
        self.R_target = M.rotation.copy()
        self.v_target = np.zeros(6)

    def set_weights(self, weights: np.ndarray) -> None:
        w = np.asarray(weights, dtype=float).reshape(6)
        self.weights = w
        sel = np.flatnonzero(w > 0.0)
        # Contiguous selections become slices (views, no fancy-indexing copies).
        if sel.size and np.array_equal(sel, np.arange(sel[0], sel[-1] + 1)):
            self._sel = slice(int(sel[0]), int(sel[-1]) + 1)
        else:
            self._sel = sel
        self._w = w[self._sel]
        self._wcol = self._w[:, None]
        self._needs_rotation = bool(np.any(w[3:] > 0.0))

    def set_target(self, p: np.ndarray, R: np.ndarray, v: np.ndarray | None = None) -> None:
        self.p_target = np.asarray(p, dtype=float)
        self.R_target = np.asarray(R, dtype=float)
        if v is not None:
            self.v_target = np.asarray(v, dtype=float)

    def error(self, kin: KinematicModel) -> np.ndarray:
        return frame_error(kin, self.fid, self.p_target, self.R_target)

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        sel = self._sel
        J = kin.jacobian(self.fid)
        M = kin.placement(self.fid)
        fb = np.empty(6)
        fb[:3] = self.p_target - M.translation
        if self._needs_rotation:
            fb[3:] = pin.log3(self.R_target @ M.rotation.T)
        else:
            fb[3:] = 0.0
        fb *= self.gain
        vmax, wmax = self.max_speed
        if vmax < np.inf or wmax < np.inf:
            lx, ly, lz, ax, ay, az = fb.tolist()
            n = math.sqrt(lx * lx + ly * ly + lz * lz)
            if n > vmax:
                fb[:3] *= vmax / n
            n = math.sqrt(ax * ax + ay * ay + az * az)
            if n > wmax:
                fb[3:] *= wmax / n
        fb += self.v_target
        return J[sel] * self._wcol, fb[sel] * self._w
