"""The loco-manipulation EE task of thesis eq 6.14: position PD and a log-map orientation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks.task import Task


class CartesianLogTask(Task):
    """``A = J_EE``, ``b = [K_p e_p + K_d e_p / δt ; K_p R_EE log(R_EEᵀ R_cmd)^∨]`` (eq 6.14).

    ``e_p = p_ref − p_EE`` (world, m). ``R_EE log(R_EEᵀ R_cmd)`` is the rotation error
    in world axes (equal to ``log(R_cmd R_EEᵀ)``), the shortest rotation whatever the
    yaw (the Ch. 3 RPY difference breaks near ±π). Gains are 1/s; the thesis sets
    K_p = 500 (with δt = 2 ms, K_p δt = 1: the whole error is asked for in one tick,
    the velocity and position bounds then shape the motion) and gives no K_d (0 here).
    The thesis uses no task weights (eq 6.13); ``weight`` (default 1) scales the task and
    ``rot_weight`` (default 1) its three orientation rows against the position rows (the
    loco-manipulation configuration lowers it: see ``loco_manipulation``).
    """

    def __init__(
        self,
        kin: KinematicModel,
        frame: str,
        kp: float = 500.0,
        kd: float = 0.0,
        dt: float = 0.002,
        weight: float = 1.0,
        rot_weight: float = 1.0,
        name: str = "",
    ) -> None:
        self.name = name or f"cartesian:{frame}"
        self.fid = kin.frame_id(frame)
        self.kp, self.kd, self.dt = float(kp), float(kd), float(dt)
        self.weight = float(weight)
        self._w = np.full(6, float(weight))
        self._w[3:] *= float(rot_weight)
        self._wcol = self._w[:, None]
        M = kin.placement(self.fid)
        self.p_ref = M.translation.copy()
        self.R_cmd = M.rotation.copy()
        self._b = np.empty(6)

    def set_target(self, p_ref: np.ndarray, R_cmd: np.ndarray) -> None:
        """World position (m) and world rotation of the EE target."""
        self.p_ref = np.asarray(p_ref, dtype=float)
        self.R_cmd = np.asarray(R_cmd, dtype=float)

    def error(self, kin: KinematicModel) -> np.ndarray:
        """``[e_p, R_EE log(R_EEᵀ R_cmd)]`` in world axes (m, rad)."""
        M = kin.placement(self.fid)
        e = np.empty(6)
        e[:3] = self.p_ref - M.translation
        e[3:] = M.rotation @ pin.log3(M.rotation.T @ self.R_cmd)
        return e

    def rows(self, kin: KinematicModel) -> tuple[np.ndarray, np.ndarray]:
        e = self.error(kin)
        b = self._b
        b[:3] = (self.kp + self.kd / self.dt) * e[:3]
        b[3:] = self.kp * e[3:]
        return kin.jacobian(self.fid) * self._wcol, b * self._w
