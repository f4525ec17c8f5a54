"""Rotation log / exp in closed form, vectorised: the per-frame path of the live input
(finger flexion, One-Euro filter), where scipy's per-call overhead dominated."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["so3_exp", "so3_log"]


def so3_log(M: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of rotation matrices (..., 3, 3), rad; NaN in, NaN out.

    Closed form (angle from the trace, axis from the skew part), ~10x faster than scipy
    for a few matrices (the ~30 finger joints of a live frame); within 1e-3 rad of a half turn (never a
    finger joint relative to its open posture) scipy's robust conversion is used.
    """
    axial = 0.5 * np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], -1
    )
    s = np.linalg.norm(axial, axis=-1)
    c = 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1.0)
    theta = np.arctan2(s, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(s > 1e-8, theta / s, 1.0 + theta**2 / 6.0)
    out = axial * k[..., None]
    far = theta > np.pi - 1e-3
    if np.any(far):
        out[far] = Rotation.from_matrix(M[far]).as_rotvec()
    return out


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) in rad (Rodrigues)."""
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    K = np.zeros((*w.shape[:-1], 3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(th > 1e-8, np.sin(th) / th, 1.0 - th**2 / 6.0)
        b = np.where(th > 1e-8, (1.0 - np.cos(th)) / th**2, 0.5 - th**2 / 24.0)
    return np.eye(3) + a * K + b * (K @ K)
