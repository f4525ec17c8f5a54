"""Constraints of the IK-WBC (thesis §3.2.1, eqs 3.2-3.5, 3.7, 3.12).

Each constraint yields rows ``(C, lower, upper)`` on q̇; equality when lower == upper.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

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


def convex_hull_xy(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)[:, :2]))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _ccw_polygon(points: np.ndarray) -> list[tuple[float, float]]:
    """Counter-clockwise convex polygon of a few support points, as (x, y) tuples.

    Feet form a convex polygon in practice: sort by angle about the centroid and
    fall back to a full convex hull only if that ordering is not convex. Plain
    Python floats: this runs every tick on 3-4 points, where each numpy call's
    overhead costs more than the arithmetic (~5 µs here against ~30 vectorised).
    """
    pts = [(float(x), float(y)) for x, y in np.asarray(points, dtype=float)[:, :2].tolist()]
    k = len(pts)
    cx = sum(p[0] for p in pts) / k
    cy = sum(p[1] for p in pts) / k
    poly = sorted(pts, key=lambda p: math.atan2(p[1] - cy, p[0] - cx))
    for i in range(k):
        (ax, ay), (bx, by), (qx, qy) = poly[i], poly[(i + 1) % k], poly[(i + 2) % k]
        if (bx - ax) * (qy - by) - (by - ay) * (qx - bx) <= 0.0:
            return [(float(x), float(y)) for x, y in convex_hull_xy(np.array(pts)).tolist()]
    return poly


def _edges(vertices_xy: np.ndarray, margin: float) -> list[tuple[float, float, float]]:
    """(n_x, n_y, d) per edge of the CCW polygon: outward unit normal and offset, n·p ≤ d inside."""
    hull = _ccw_polygon(vertices_xy)
    out = []
    for i, (ax, ay) in enumerate(hull):
        bx, by = hull[(i + 1) % len(hull)]
        nx, ny = by - ay, ax - bx  # outward for a CCW hull
        norm = math.hypot(nx, ny)
        nx, ny = nx / norm, ny / norm
        out.append((nx, ny, nx * ax + ny * ay - margin))
    return out


def support_halfplanes(vertices_xy: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals N (k, 2) and offsets d (k,) with ``N p ≤ d`` inside, shrunk by margin."""
    e = np.array(_edges(vertices_xy, margin))
    return e[:, :2].copy(), e[:, 2].copy()


def signed_margin(point_xy: np.ndarray, vertices_xy: np.ndarray) -> float:
    """Signed distance (m) of a point inside a convex polygon: > 0 inside, < 0 outside."""
    px, py = float(point_xy[0]), float(point_xy[1])
    return min(d - nx * px - ny * py for nx, ny, d in _edges(vertices_xy, 0.0))


def shift_target(point_xy: np.ndarray, vertices_xy: np.ndarray, margin: float) -> np.ndarray:
    """Nearest point to ``point_xy`` on its segment to the polygon centroid that is ``margin`` inside.

    Used to pick the CoM goal before a foot lifts: the thesis moves the CoM to
    "the centre of the support polygon" (Fig. 3.3); moving it only as far as
    needed to be ``margin`` inside (or to the centroid if that is less deep)
    halves the body motion for a side-by-side triangle, and with the thesis' low
    PD damping (B1 Kd 8) every centimetre of body motion costs settling time.
    """
    p = np.asarray(point_xy, dtype=float)[:2]
    centroid = np.asarray(vertices_xy, dtype=float)[:, :2].mean(axis=0)
    N, d = support_halfplanes(vertices_xy, 0.0)

    def depth(x: np.ndarray) -> float:
        return float(np.min(d - N @ x))

    if depth(p) >= margin:
        return p.copy()
    if depth(centroid) <= margin:
        return centroid
    # Along the segment each edge's slack is linear in s, so the first s where all of
    # them reach the margin is the largest per-edge crossing (closed form, no search).
    a = d - N @ p - margin  # slack beyond the margin at s = 0 (some < 0)
    b = N @ (p - centroid)  # its rate per unit s (> 0 where a < 0: the centroid end is deep enough)
    need = a < 0.0
    s = float(np.max(-a[need] / b[need]))
    return p + s * (centroid - p)
