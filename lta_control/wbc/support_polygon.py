"""Support-polygon geometry on the ground plane (x, y in metres): convex hull, the
half-planes of a shrunk polygon, signed margins and shifted targets.
"""

from __future__ import annotations

import math

import numpy as np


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


def project_into(point_xy: np.ndarray, N: np.ndarray, d: np.ndarray, tol: float = 1e-9) -> np.ndarray | None:
    """Nearest point to ``point_xy`` of the convex region ``N p ≤ d`` (2-D), None if it is empty.

    For the few half-planes of a support polygon: the nearest point is the point itself,
    its projection on one edge line, or the meeting point of two; the nearest feasible
    candidate wins (closed form, no solver).
    """
    p = np.asarray(point_xy, dtype=float)[:2]
    N = np.asarray(N, dtype=float)
    d = np.asarray(d, dtype=float)

    def feasible(x: np.ndarray) -> bool:
        return bool(np.all(N @ x <= d + tol))

    if feasible(p):
        return p.copy()
    best: np.ndarray | None = None
    best_d = math.inf
    k = len(d)
    candidates = [p - (float(N[i] @ p) - d[i]) * N[i] for i in range(k)]
    for i in range(k):
        for j in range(i + 1, k):
            A = N[[i, j]]
            if abs(float(np.linalg.det(A))) > 1e-12:
                candidates.append(np.linalg.solve(A, d[[i, j]]))
    for q in candidates:
        dist = float(np.linalg.norm(q - p))
        if dist < best_d and feasible(q):
            best, best_d = q, dist
    return best


def triangle_depth(vertices_xy: np.ndarray) -> float:
    """How deep a point can be inside the triangle ``vertices_xy`` (3, 2): its inradius
    2·area / perimeter, m (0 for a degenerate triangle). A CoM cannot be held further
    inside than this, whatever the target."""
    a, b, c = (np.asarray(v, dtype=float)[:2] for v in vertices_xy)
    area2 = abs(float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])))
    perimeter = float(np.linalg.norm(b - a) + np.linalg.norm(c - b) + np.linalg.norm(a - c))
    return area2 / perimeter if perimeter > 0.0 else 0.0
