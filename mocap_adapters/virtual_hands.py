"""Virtual hands: operate without a suit. The console sets the pose and digit codes.

Yields the same :class:`OperatorFrame` as the BVH replay. Thread-safe: the UI thread
writes, the control loop reads (one lock, held for a few copies).
"""

from __future__ import annotations

import threading

import numpy as np

from lta_control.types import Code, HandPose, OperatorFrame, code

#: Flexion written for a closed / open digit: the closed (1) and open (0) reference
#: postures of the flexion coordinate (lta_control.teleop.hand_code).
CLOSED = np.ones(5)
OPEN = 0.0

#: Default right-hand position in the hip frame (m): forward, right, above the hips.
RIGHT_HOME = np.array([0.30, -0.20, 0.15])
LEFT_HOME = np.array([0.30, 0.20, 0.15])


def flexion_of(c: Code) -> np.ndarray:
    """Per-digit flexion (0 open .. 1 closed) that decodes to code ``c``."""
    return np.where(np.asarray(c, dtype=bool), CLOSED, OPEN)


class VirtualHands:
    """Right-hand pose (hip frame) and both hands' digit codes, set from the UI."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._right = HandPose(RIGHT_HOME.copy(), np.eye(3))
        self._left = HandPose(LEFT_HOME.copy(), np.eye(3))
        self._codes: tuple[Code, Code] = (code("00000"), code("00000"))

    def set_right(self, position: np.ndarray, rotation: np.ndarray | None = None) -> None:
        """Right hand in the hip frame: position (3,) m, rotation (3, 3) hip <- hand."""
        p = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise ValueError(f"hand position must be finite, got {p}")
        R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float).reshape(3, 3)
        with self._lock:
            self._right = HandPose(p.copy(), R.copy())

    def set_codes(self, left: Code | str, right: Code | str) -> None:
        lc = code(left) if isinstance(left, str) else tuple(left)
        rc = code(right) if isinstance(right, str) else tuple(right)
        with self._lock:
            self._codes = (lc, rc)  # type: ignore[assignment]

    @property
    def codes(self) -> tuple[Code, Code]:
        with self._lock:
            return self._codes

    @property
    def right(self) -> HandPose:
        with self._lock:
            return self._right

    def frame_at(self, t: float) -> OperatorFrame:
        with self._lock:
            right, left, (lc, rc) = self._right, self._left, self._codes
        return OperatorFrame(
            t=t,
            right_hand=right,
            left_hand=left,
            head_rotation=None,
            right_flexion=flexion_of(rc),
            left_flexion=flexion_of(lc),
        )
