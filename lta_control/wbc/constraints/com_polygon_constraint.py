"""The CoM's ground projection inside the support polygon, eq 3.7 (inequality rows)."""

from __future__ import annotations

import numpy as np

from lta_control.wbc.constraints.constraint import Constraint
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.support_polygon import support_halfplanes


class ComPolygonConstraint(Constraint):
    """Keep the CoM's ground projection inside a convex support polygon, eq 3.7.

    The thesis writes eq 3.7 with box bounds ``x_lb, x_ub``; a box over-approximates
    a triangle (one foot lifted) badly, so each polygon edge becomes a half-plane
    ``n_i·c_xy ≤ d_i``, linearised over one tick: ``n_i J_CoM,xy q̇ ≤ (d_i - n_i·c_xy)/δt``.
    ``margin`` (m) shrinks the polygon. When the CoM is already outside an edge
    (e.g. the polygon just shrank), the bound is clamped to ``-recovery_speed`` so
    the QP stays feasible and pulls the CoM back at a bounded speed.
    """

    equality = False

    def __init__(
        self,
        vertices_xy: np.ndarray,
        margin: float = 0.03,
        recovery_speed: float = 0.05,
        name: str = "com_polygon",
    ) -> None:
        self.name = name
        self.margin = float(margin)
        self.recovery_speed = float(recovery_speed)
        self.set_polygon(vertices_xy)

    def set_polygon(self, vertices_xy: np.ndarray) -> None:
        self.normals, self.offsets = support_halfplanes(np.asarray(vertices_xy, dtype=float), self.margin)

    def rows(self, kin: KinematicModel, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        C = self.normals @ kin.J_com[:2]
        slack = self.offsets - self.normals @ kin.com[:2]
        upper = np.maximum(slack / dt, -self.recovery_speed)
        lower = np.full_like(upper, -1e30)
        return C, lower, upper
