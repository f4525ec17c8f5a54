"""Support polygon geometry of the WBC's CoM constraint (thesis eq 3.7) on hand-computed cases:
convex hull, half-planes shrunk by a margin, signed margin and target shift. Ground plane
(x, y), m.
"""

from __future__ import annotations

import numpy as np
import pytest

from lta_control.wbc.support_polygon import convex_hull_xy, shift_target, signed_margin, support_halfplanes

# -- support polygon geometry ------------------------------------------------------------------

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])


def test_convex_hull_drops_interior_and_collinear_points_ccw():
    pts = np.array([[1.0, 1.0], [2.0, 0.0], [0.0, 2.0], [1.0, 0.0], [0.0, 0.0], [2.0, 2.0], [0.5, 1.5]])
    hull = convex_hull_xy(pts)
    assert np.array_equal(hull, np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]))
    # 3-D input: z ignored.
    hull3 = convex_hull_xy(np.column_stack([pts, np.arange(len(pts))]))
    assert np.array_equal(hull3, hull)


def test_support_halfplanes_of_unit_square_with_margin():
    for order in ([0, 1, 2, 3], [3, 2, 1, 0], [2, 0, 3, 1]):
        N, d = support_halfplanes(SQUARE[order], margin=0.1)
        planes = {
            (round(n[0], 12) + 0.0, round(n[1], 12) + 0.0, round(o, 12)) for n, o in zip(N, d, strict=True)
        }
        assert planes == {(1.0, 0.0, 0.9), (0.0, 1.0, 0.9), (-1.0, 0.0, -0.1), (0.0, -1.0, -0.1)}
        assert np.allclose(np.linalg.norm(N, axis=1), 1.0)


def test_support_halfplanes_of_triangle():
    N, d = support_halfplanes(TRIANGLE, margin=0.05)
    s = 1.0 / np.sqrt(2.0)
    i = int(np.argmax(N @ np.array([1.0, 1.0])))
    assert np.allclose(N[i], [s, s]) and d[i] == pytest.approx(s - 0.05)
    inside = np.array([0.1, 0.1])
    assert np.all(N @ inside <= d)
    assert np.any(N @ np.array([0.04, 0.5]) > d)  # within 5 cm of the x = 0 edge


def test_signed_margin_hand_cases():
    assert signed_margin(np.array([0.5, 0.5]), SQUARE) == pytest.approx(0.5)
    assert signed_margin(np.array([0.1, 0.7]), SQUARE) == pytest.approx(0.1)
    assert signed_margin(np.array([1.5, 0.5]), SQUARE) == pytest.approx(-0.5)
    assert signed_margin(np.array([1.0, 0.3]), SQUARE) == pytest.approx(0.0, abs=1e-12)
    assert signed_margin(np.array([2.0, 2.0]), SQUARE) < 0.0
    # Triangle: incentre at (r, r), r = (2 - √2)/2, equidistant from all three edges.
    r = (2.0 - np.sqrt(2.0)) / 2.0
    assert signed_margin(np.array([r, r]), TRIANGLE) == pytest.approx(r)
    assert signed_margin(np.array([0.4, 0.4]), TRIANGLE) == pytest.approx((1.0 - 0.8) / np.sqrt(2.0))


def test_shift_target_hand_cases():
    p = np.array([0.05, 0.5])
    assert np.allclose(shift_target(p, SQUARE, 0.2), [0.2, 0.5], atol=1e-8)  # along y = 0.5 to x = 0.2
    assert np.allclose(shift_target(np.array([0.05, 0.05]), SQUARE, 0.2), [0.2, 0.2], atol=1e-8)
    deep = np.array([0.4, 0.6])
    out = shift_target(deep, SQUARE, 0.2)
    assert np.array_equal(out, deep) and out is not deep  # already deep enough: unchanged copy
    assert np.allclose(shift_target(p, SQUARE, 0.7), [0.5, 0.5])  # deeper than the centroid: centroid
    # From outside the polygon too; the result is exactly 'margin' deep.
    out = shift_target(np.array([-0.5, 0.5]), SQUARE, 0.25)
    assert np.allclose(out, [0.25, 0.5], atol=1e-8)
    assert signed_margin(out, SQUARE) >= 0.25
    # Triangle: from the right-angle corner toward the centroid (1/3, 1/3).
    out = shift_target(np.array([0.0, 0.0]), TRIANGLE, 0.1)
    assert np.allclose(out, [0.1, 0.1], atol=1e-8)
