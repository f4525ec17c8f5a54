"""Quasi-static feed-forward torques for the PD loop.

With the thesis' PD gains (B1 legs Kp 300) gravity alone makes a loaded leg sag
by ~0.1 rad, which shows up as centimetres of EE and foot error and, on three
legs, as the body settling toward the lifted corner. We add
``τ_ff = g_j(q) - J_c,jᵀ f`` with *vertical* stance-foot forces f that balance the
robot's weight about its CoM (Σ f_i = m g, Σ f_i (p_i - c)_xy = 0), the
minimum-norm solution when four feet share the load. Vertical-only forces are the
physical distribution on flat ground for a static stance; a minimum-norm solution
over all force components instead spreads weight into tangential forces that the
ground does not supply, and the PD then has to fight the wrong torques.
Quasi-static: no inertial terms (the IK references are slow against the PD).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.wbc.kinematics import KinematicModel


class GravityFeedForward:
    def __init__(self, kin: KinematicModel) -> None:
        self.kin = kin
        self._data = kin.model.createData()
        self.mass = float(pin.computeTotalMass(kin.model))
        self.g = float(np.linalg.norm(kin.model.gravity.linear))
        self.forces = np.zeros(0)
        self._b = np.array([self.mass * self.g, 0.0, 0.0])

    def vertical_forces(self, feet_xy: np.ndarray, com_xy: np.ndarray) -> np.ndarray:
        """Vertical force per stance foot (N) balancing the weight about the CoM."""
        r = feet_xy - com_xy  # (k, 2)
        A = np.empty((3, len(r)))
        A[0], A[1], A[2] = 1.0, r[:, 0], r[:, 1]
        b = self._b
        if len(r) == 3:
            return np.linalg.solve(A, b)
        # Minimum-norm over four (or two) feet; a tiny ridge keeps a degenerate line well posed.
        return A.T @ np.linalg.solve(A @ A.T + 1e-9 * np.eye(3), b)

    def torques(self, q: np.ndarray, stance_fids: list[int]) -> np.ndarray:
        """Joint torques (nv - 6,), N m, at configuration q with the given stance feet.

        Uses the placements, Jacobians and CoM of the last ``kin.update`` (same tick).
        """
        kin = self.kin
        g = pin.computeGeneralizedGravity(kin.model, self._data, q)
        if len(stance_fids) < 2:
            return g[6:].copy()
        feet = np.array([kin.placement(fid).translation[:2] for fid in stance_fids])
        f = self.vertical_forces(feet, kin.com[:2])
        self.forces = f
        Jz = np.array([kin.jacobian(fid)[2, 6:] for fid in stance_fids])
        return g[6:] - Jz.T @ f
