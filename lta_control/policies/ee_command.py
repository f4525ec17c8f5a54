"""The end-effector command M_cmd = [p_cmd, θ_cmd] of thesis eqs 6.1-6.8.

Frames (eq 6.2): p_cmd's x, y are in the base-yaw frame B{x, y, yaw} (they move and turn
with the base), its z is a world height (the base's height and pitch do not feed back
into it). θ_cmd is in the base-yaw frame B{yaw}. With only a position commanded, θ_cmd
points the EE's x axis at the target, its z axis as close to world up as that allows
(eqs 6.4-6.7), plus an optional roll about the EE's own x axis.

The pointing direction is taken from a *pointing origin* fixed in the base-yaw frame to
the target: eq 6.4 normalises p_cmd itself (the origin at the base). On B1 + Z1 that
asks the wrist to pitch up for every target near the nominal EE, past joint4's limit
(measured: 3-14 cm position error at the home EE); the controller's default origin is
0.64 m above the base origin, where the home EE orientation is the pointing one, and
every target of the tests' sweep is then reached exactly (``LtaMConfig.pointing_origin``).
"""

from __future__ import annotations

import math

import numpy as np


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def pointing_rotation(direction: np.ndarray, roll: float = 0.0) -> np.ndarray:
    """Eqs 6.4-6.7: R = [x̂, ŷ, ẑ] with x̂ along ``direction``, ẑ world-up made orthogonal
    to x̂, ŷ = ẑ × x̂; then ``roll`` (rad) about x̂ (the Δθ_x,EE adjustment).

    A direction along ±up has no unique ẑ: the frame's x axis of the caller (base yaw)
    is used in place of up there (ẑ = -x̂_yaw when pointing up, +x̂_yaw pointing down),
    so the result stays continuous approaching from the front. Scalar arithmetic (this
    runs every 500 Hz tick; numpy's cross and norm on 3-vectors cost ~10 µs each).
    """
    dx, dy, dz = (float(v) for v in direction)
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-9:
        raise ValueError("pointing_rotation: zero direction")
    x0, x1, x2 = dx / n, dy / n, dz / n  # eq 6.4
    z0, z1, z2 = -x2 * x0, -x2 * x1, 1.0 - x2 * x2  # eq 6.5 numerator: α - (α·x̂) x̂
    nz = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    if nz < 1e-6:
        r = -math.copysign(1.0, x2)  # reference axis ±x of the yaw frame
        d = r * x0
        z0, z1, z2 = r - d * x0, -d * x1, -d * x2
        nz = math.sqrt(z0 * z0 + z1 * z1 + z2 * z2)
    z0, z1, z2 = z0 / nz, z1 / nz, z2 / nz
    y0, y1, y2 = z1 * x2 - z2 * x1, z2 * x0 - z0 * x2, z0 * x1 - z1 * x0  # eq 6.6: ẑ × x̂
    ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    R = np.array([[x0, y0 / ny, z0], [x1, y1 / ny, z1], [x2, y2 / ny, z2]])  # eq 6.7
    return R @ rot_x(roll) if roll else R


def rpy(R: np.ndarray) -> np.ndarray:
    """Eq 6.8: roll-pitch-yaw (x-y-z fixed axes, R = Rz Ry Rx) of a rotation, rad."""
    roll = np.arctan2(R[2, 1], R[2, 2])
    pitch = -np.arcsin(np.clip(R[2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def ee_position_world(p_cmd: np.ndarray, base_pos: np.ndarray, base_yaw: float) -> np.ndarray:
    """p_cmd = [x_B{x,y,yaw}, y_B{x,y,yaw}, z_W] → world position (m)."""
    c, s = math.cos(base_yaw), math.sin(base_yaw)
    x, y = float(p_cmd[0]), float(p_cmd[1])
    return np.array([base_pos[0] + c * x - s * y, base_pos[1] + s * x + c * y, float(p_cmd[2])])


def ee_target_world(
    p_cmd: np.ndarray,
    base_pos: np.ndarray,
    base_yaw: float,
    roll: float = 0.0,
    origin: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """M_cmd → world: (p_W (3,) m, R_W (3, 3)) from ``p_cmd`` = [x_B{x,y,yaw}, y_B{x,y,yaw}, z_W].

    ``origin``: the pointing origin, base-yaw frame, relative to the base position (m).
    """
    # Scalar arithmetic, as pointing_rotation: this runs every 500 Hz tick.
    c, s = math.cos(base_yaw), math.sin(base_yaw)
    x, y, z = float(p_cmd[0]), float(p_cmd[1]), float(p_cmd[2])
    bx, by, bz = float(base_pos[0]), float(base_pos[1]), float(base_pos[2])
    p = np.array([bx + (c * x - s * y), by + (s * x + c * y), z])
    local = (x - origin[0], y - origin[1], z - bz - origin[2])
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return p, Rz @ pointing_rotation(local, roll)
