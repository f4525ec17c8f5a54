"""A frame held still, eq 3.3, or still relative to another frame, eq 3.12 (equality rows)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from lta_control.wbc.constraints.constraint import Constraint, skew
from lta_control.wbc.kinematics import KinematicModel


class HaltConstraint(Constraint):
    """Hold selected DoFs of a frame still, eq 3.3, or still relative to another frame, eq 3.12.

    ``mask`` (6,) bools over ``[x, y, z, roll, pitch, yaw]`` (world axes).
    World halt: ``J_sel q̇ = k_c e``; local halt: ``(J_halt - J_local)_sel q̇ = k_c e``,
    where J_local is the Jacobian of the point rigidly attached to ``relative_to``
    that coincides with the halted frame (so the halted frame moves as if welded
    to it). The pose is latched when the constraint is created; ``e`` is the drift
    from that latched pose and ``k_c`` (1/s) a small Baumgarte correction: the
    thesis' pure ``J q̇ = 0`` lets first-order integration error accumulate over
    minutes of operation.

    ``rolling_radius`` r > 0 (position-only world halts of sphere feet): the
    non-slip condition of §3.2.1 is imposed on the *material point at the bottom of
    the sphere*, ``v_c + (r ẑ) × ω = 0``, not on the sphere centre. A shank that
    pitches by Δθ over a fixed centre would have to slide the sole by r Δθ; real
    (and simulated) feet roll instead, and the centre moves by r Δθ. The latched
    centre position follows that rolling (``advance``), so the correction pulls
    toward where a rolling, non-slipping foot is.
    """

    equality = True

    def __init__(
        self,
        kin: KinematicModel,
        frame: str,
        mask: np.ndarray,
        relative_to: str | None = None,
        correction_gain: float = 20.0,
        name: str = "",
        rolling_radius: float = 0.0,
    ) -> None:
        self.frame = frame
        self.rolling_radius = float(rolling_radius)
        if self.rolling_radius > 0.0 and (relative_to is not None or np.any(np.asarray(mask, bool)[3:])):
            raise ValueError("rolling_radius applies to position-only world halts (sphere feet)")
        self._roll = skew(np.array([0.0, 0.0, self.rolling_radius]))
        self.relative_to = relative_to
        self.name = name or (f"halt:{frame}" + (f"@{relative_to}" if relative_to else ""))
        self.fid = kin.frame_id(frame)
        self.rid = kin.frame_id(relative_to) if relative_to else None
        self.sel = np.flatnonzero(np.asarray(mask, dtype=bool).reshape(6))
        self._position_only = bool(np.array_equal(self.sel, [0, 1, 2]))
        self.k = float(correction_gain)
        M = kin.placement(self.fid)
        if self.rid is None:
            self.p_lock = M.translation.copy()
            self.R_lock = M.rotation.copy()
        else:
            B = kin.placement(self.rid)
            self.p_lock = B.rotation.T @ (M.translation - B.translation)  # in relative_to frame
            self.R_lock = B.rotation.T @ M.rotation

    def rows(self, kin: KinematicModel, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        M = kin.placement(self.fid)
        J = kin.jacobian(self.fid)
        if self._position_only and self.rid is None:  # the hot path: stance feet, 500 Hz x 4
            C = J[:3] if self.rolling_radius == 0.0 else J[:3] + self._roll @ J[3:]
            rhs = self.k * (self.p_lock - M.translation)
            return C, rhs, rhs
        if self._position_only:  # welded position (TS4: EE to the base): three rows only
            B = kin.placement(self.rid)
            Jb = kin.jacobian(self.rid)
            Rb, pb = B.rotation, B.translation
            # point of the base frame coinciding with the halted frame: v = v_b + ω_b × r
            C = J[:3] - Jb[:3] + skew(M.translation - pb) @ Jb[3:]
            rhs = self.k * (Rb @ self.p_lock + pb - M.translation)
            return C, rhs, rhs
        err = np.empty(6)
        if self.rid is None:
            C = J[self.sel] if self.rolling_radius == 0.0 else (J[:3] + self._roll @ J[3:])[self.sel]
            err[:3] = self.p_lock - M.translation
            err[3:] = pin.log3(self.R_lock @ M.rotation.T)
        else:
            B = kin.placement(self.rid)
            Jb = kin.jacobian(self.rid)
            r = M.translation - B.translation
            J_local = np.empty_like(J)
            J_local[:3] = Jb[:3] - skew(r) @ Jb[3:]
            J_local[3:] = Jb[3:]
            C = (J - J_local)[self.sel]
            err[:3] = B.rotation @ self.p_lock + B.translation - M.translation
            err[3:] = pin.log3(B.rotation @ self.R_lock @ M.rotation.T)
        rhs = self.k * err[self.sel]
        return C, rhs, rhs

    def advance(self, kin: KinematicModel, dq: np.ndarray, dt: float) -> None:
        if self.rolling_radius > 0.0:
            # Centre velocity of a sphere rolling without slip: v_c = -(r ẑ) × ω (horizontal).
            # Not J_lin q̇: that also carries this constraint's own drift correction, and
            # following it would feed the correction back into the lock.
            omega = kin.jacobian(self.fid)[3:] @ dq
            self.p_lock = self.p_lock - (self._roll @ omega) * dt
