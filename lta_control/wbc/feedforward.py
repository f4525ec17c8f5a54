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
        """Vertical force per stance foot (N) balancing the weight about the CoM.

        Solves ``A f = [m g, 0, 0]`` with rows ``[1…], [r_x…], [r_y…]`` (r = foot - CoM):
        exactly for three feet, minimum-norm ``f = Aᵀ (A Aᵀ + εI)⁻¹ b`` otherwise. Written
        out in floats (3×3 Cramer): it runs every tick and numpy's solve costs ~10 µs
        of call overhead for a 3×3 system.
        """
        cx, cy = float(com_xy[0]), float(com_xy[1])
        return self._forces([(x - cx, y - cy) for x, y in np.asarray(feet_xy, dtype=float)[:, :2].tolist()])

    def _forces(self, r: list[tuple[float, float]]) -> np.ndarray:
        """:meth:`vertical_forces` from the feet's (x, y) offsets to the CoM (m), as floats."""
        mg = self._b[0]
        k = len(r)
        if k == 3:
            cols = [(1.0, x, y) for x, y in r]
            (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = cols  # A's columns
            det = a0 * (b1 * c2 - b2 * c1) - b0 * (a1 * c2 - a2 * c1) + c0 * (a1 * b2 - a2 * b1)
            # Cramer with right-hand side (mg, 0, 0): replace column i by it.
            f0 = mg * (b1 * c2 - b2 * c1) / det
            f1 = -mg * (a1 * c2 - a2 * c1) / det
            f2 = mg * (a1 * b2 - a2 * b1) / det
            return np.array([f0, f1, f2])
        # M = A Aᵀ + εI (symmetric 3×3); y = M⁻¹ b, only its first column matters (b = mg e0).
        sx = sy = sxx = syy = sxy = 0.0
        for x, y in r:  # one pass (five generator sums cost ~2 µs each)
            sx += x
            sy += y
            sxx += x * x
            syy += y * y
            sxy += x * y
        sxx += 1e-9
        syy += 1e-9
        m00 = k + 1e-9
        c00 = sxx * syy - sxy * sxy
        c01 = -(sx * syy - sxy * sy)
        c02 = sx * sxy - sxx * sy
        det = m00 * c00 + sx * c01 + sy * c02
        y0, y1, y2 = mg * c00 / det, mg * c01 / det, mg * c02 / det
        return np.array([y0 + y1 * x + y2 * y for x, y in r])

    def torques(self, q: np.ndarray, stance_fids: list[int]) -> np.ndarray:
        """Joint torques (nv - 6,), N m, at configuration q with the given stance feet.

        Uses the placements, Jacobians and CoM of the last ``kin.update`` (same tick).
        """
        kin = self.kin
        g = pin.computeGeneralizedGravity(kin.model, self._data, q)
        if len(stance_fids) < 2:
            return g[6:].copy()
        cx, cy, _ = kin.com.tolist()
        r = []
        for fid in stance_fids:
            x, y, _ = kin.placement(fid).translation.tolist()
            r.append((x - cx, y - cy))
        f = self._forces(r)
        self.forces = f
        tau = g[6:].copy()
        for fid, fi in zip(stance_fids, f.tolist(), strict=True):
            tau -= fi * kin.jacobian(fid)[2, 6:]
        return tau
