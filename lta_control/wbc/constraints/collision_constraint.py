"""The base-EE collision constraint of thesis eq 6.16 (one inequality row)."""

from __future__ import annotations

import numpy as np

from lta_control.wbc.constraints.constraint import Constraint
from lta_control.wbc.kinematics import KinematicModel


class CollisionConstraint(Constraint):
    """Keep the EE at least ``d_s`` from the base origin: for ``d < d_i``,
    ``C q̇ ≥ c`` with ``C = ((p_B − p_EE)/d)ᵀ (J_B − J_EE)`` and ``c = −ξ (d − d_s)/(d_i − d_s)``.

    ``C q̇`` is ḋ, the rate of the base-EE distance, so the EE may approach at most
    ξ (m/s) at d_i, ever slower nearer, and not at all at d_s. Over one tick the
    distance then shrinks at most by ``δt ξ (d − d_s)/(d_i − d_s)``; with
    ``δt ξ < d_i − d_s`` (here 0.002 · 1 < 0.1) it never crosses d_s. Below d_s (started
    there) the row asks the distance to grow at that same rate. Beyond d_i the row is
    kept but unbounded (``c = −∞``): the QP's structure (the solver's cached row
    senses) does not change as the constraint switches on and off.

    Sign: ``d = ‖p_B − p_EE‖`` gives ``ḋ = n·(ṗ_B − ṗ_EE) = n (J_B − J_EE) q̇`` with
    ``n = (p_B − p_EE)/d``, which is eq 6.16's C.
    """

    equality = False

    def __init__(
        self,
        kin: KinematicModel,
        base_frame: str,
        ee_frame: str,
        d_influence: float = 0.3,
        d_security: float = 0.2,
        xi: float = 1.0,
        name: str = "collision:base-ee",
    ) -> None:
        if not d_influence > d_security > 0.0:
            raise ValueError(f"collision constraint: need d_i > d_s > 0, got {d_influence}, {d_security}")
        self.name = name
        self.bid, self.eid = kin.frame_id(base_frame), kin.frame_id(ee_frame)
        self.d_i, self.d_s, self.xi = float(d_influence), float(d_security), float(xi)
        self.active = False
        self.distance = np.inf

    def rows(self, kin: KinematicModel, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pb = kin.placement(self.bid).translation
        pe = kin.placement(self.eid).translation
        r = pb - pe
        d = float(np.linalg.norm(r))
        self.distance = d
        upper = np.array([1e30])
        if d >= self.d_i or d < 1e-9:
            self.active = False
            return np.zeros((1, kin.nv)), np.array([-1e30]), upper
        self.active = True
        n = r / d
        C = (n @ (kin.jacobian(self.bid)[:3] - kin.jacobian(self.eid)[:3]))[None, :]
        c = -self.xi * (d - self.d_s) / (self.d_i - self.d_s)
        return C, np.array([c]), upper
