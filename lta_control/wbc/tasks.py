"""Least-squares tasks of the IK-WBC (thesis §3.2.1, eqs 3.6, 3.8-3.11).

Each task yields rows ``(A_i, b_i)`` already multiplied by its weight, so that the
solver minimises ``Σ ||A_i q̇ - b_i||²`` (eq 3.1 with A, b stacked as in eq 3.6).
Targets and errors are in the IK model's world frame; orientation errors use
the logarithm map ``log3(R_target R_current^T)`` (world axes), which always gives
the shortest rotation (the thesis adopts this form in eq 6.14; Ch. 3 subtracts
RPY angles, which breaks near ±π).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel

_I3 = np.eye(3)


class Task(ABC):
    """A weighted least-squares objective on q̇."""

    name: str
    #: True when the task overrides :meth:`accumulate` with a cheaper structured update.
    structured: bool = False

    @abstractmethod
    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(A, b)`` with A of shape (k, nv), weights applied."""

    def accumulate(self, kin: KinematicModel, H: np.ndarray, f: np.ndarray) -> None:
        """Add this task's ``AᵀA`` to H and ``-Aᵀb`` to f (override for structured tasks)."""
        A, b = self.rows(kin)
        H += A.T @ A
        f -= A.T @ b


def frame_error(kin: KinematicModel, fid: int, p_target: np.ndarray, R_target: np.ndarray) -> np.ndarray:
    """6-vector ``[p_t - p, log3(R_t R^T)]`` of frame ``fid`` in world axes (m, rad)."""
    M = kin.placement(fid)
    err = np.empty(6)
    err[:3] = p_target - M.translation
    err[3:] = pin.log3(R_target @ M.rotation.T)
    return err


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
