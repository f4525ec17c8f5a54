"""Constraints of the IK-WBC (thesis §3.2.1, eqs 3.2-3.5, 3.7, 3.12).

Each constraint yields rows ``(C, lower, upper)`` on q̇; equality when lower == upper.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from lta_control.wbc.kinematics import KinematicModel


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class Constraint(ABC):
    name: str
    equality: bool

    @abstractmethod
    def rows(self, kin: KinematicModel, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(C, lower, upper)``; C has shape (k, nv)."""

    def advance(self, kin: KinematicModel, dq: np.ndarray, dt: float) -> None:  # noqa: B027
        """Called after each solve with the solution (default: nothing)."""
