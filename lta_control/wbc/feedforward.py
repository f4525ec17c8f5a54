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

    def vertical_forces(self, feet_xy: np.ndarray, com_xy: np.ndarray) -> np.ndarray:
        """Vertical force per stance foot (N) balancing the weight about the CoM."""
        r = feet_xy - com_xy  # (k, 2)
        A = np.vstack([np.ones(len(r)), r[:, 0], r[:, 1]])  # (3, k)
        b = np.array([self.mass * self.g, 0.0, 0.0])
        f, *_ = np.linalg.lstsq(A, b, rcond=None)
        return f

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
        tau = g[6:].copy()
        for fid, fz in zip(stance_fids, f, strict=True):
            tau -= kin.jacobian(fid)[2, 6:] * fz
        return tau
