"""Least-squares tasks of the IK-WBC (thesis §3.2.1, eqs 3.6, 3.8-3.11).

Each task yields rows ``(A_i, b_i)`` already multiplied by its weight, so that the
solver minimises ``Σ ||A_i q̇ - b_i||²`` (eq 3.1 with A, b stacked as in eq 3.6).
Targets and errors are in the IK model's world frame; orientation errors use
the logarithm map ``log3(R_target R_current^T)`` (world axes), which always gives
the shortest rotation (the thesis adopts this form in eq 6.14; Ch. 3 subtracts
RPY angles, which breaks near ±π).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel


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
