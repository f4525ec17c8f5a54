"""Replay a BVH clip as a stream of :class:`~lta_control.teleop.operator_frame.OperatorFrame`.

Hand poses (metres, robot axes x forward / y left / z up) are the wrist joint's
pose relative to the hips joint, using the hips' *full* world orientation::

    p = R_robot_bvh @ R_world_hips.T @ (p_world_hand - p_world_hips) * unit_scale
    R = R_robot_bvh @ R_world_hips.T @ R_world_hand @ R_robot_bvh.T

``R_robot_bvh`` (from :func:`mocap_adapters.skeleton.map_skeleton`) maps the
hips' local axes to robot axes. Because the rest orientation of BVH wrist
joints differs between skeletons, the hand frame here is *the wrist joint's own
frame, relative to the skeleton's rest pose*: ``R`` is the identity whenever
the joints from the hips (exclusive) to the wrist (inclusive) have zero
rotation -- the hips' own orientation cancels out. So for a Perception Neuron
or Mixamo T-pose skeleton the right hand's fingers point along the hand's -y
and the back of the hand along +z (not the "x along the fingers" frame of the
OperatorFrame docstring; that is ``R @ Rz(-90 deg)`` for these skeletons).
With ``mirror=True`` the clip's left hand becomes the right (control) hand:
right and left are swapped and both reflected across the sagittal plane,
``p -> M p`` and ``R -> M R M`` with ``M = diag(1, -1, 1)`` (same for the head).

Finger flexion per digit (thumb..pinky, radians) is the mean over the digit's
joints 1..3 (metacarpals excluded) of the angle of the joint's local rotation
(the norm of its rotation vector), so it is 0 at the skeleton's rest pose
whatever that rest pose is (e.g. the two Axis Studio thumb rest poses). It is
unsigned: hyper-extension counts as flexion, and constant abduction offsets
(Perception Neuron index/ring/pinky joint 1) add to it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lta_control.teleop.operator_frame import HandPose, OperatorFrame
from mocap_adapters.bvh import BvhClip, load_bvh
from mocap_adapters.skeleton import Side, SkeletonMap, map_skeleton

__all__ = ["BvhReplaySource", "rotation_angle"]

_M = np.diag([1.0, -1.0, 1.0])
_M.setflags(write=False)


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Angle in [0, pi] of rotation matrices (..., 3, 3); NaN in, NaN out."""
    cos = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    axial = np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1
    )
    return np.arctan2(np.linalg.norm(axial, axis=-1) / 2.0, cos)


def _quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> (N, 4) unit quaternions (x, y, z, w), sign-continuous along N; NaN stays NaN."""
    q = np.full((R.shape[0], 4), np.nan)
    ok = np.all(np.isfinite(R), axis=(1, 2))
    if np.any(ok):
        q[ok] = Rotation.from_matrix(R[ok]).as_quat()
        prev = None
        for k in np.flatnonzero(ok):  # make consecutive valid quaternions agree in sign
            if prev is not None and np.dot(q[k], q[prev]) < 0.0:
                q[k] = -q[k]
            prev = k
    return q


def _matrix_from_quat(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _slerp(qa: np.ndarray, qb: np.ndarray, w: float) -> np.ndarray:
    """Rotation matrix of the slerp from quaternion ``qa`` (w=0) to ``qb`` (w=1)."""
    if w <= 0.0:
        return _matrix_from_quat(qa)
    if w >= 1.0:
        return _matrix_from_quat(qb)
    d = float(np.dot(qa, qb))
    if d < 0.0:
        qb, d = -qb, -d
    if d > 1.0 - 1e-10:  # (nearly) equal: normalised lerp is exact
        return _matrix_from_quat((1.0 - w) * qa + w * qb)
    th = np.arccos(d)
    return _matrix_from_quat((np.sin((1.0 - w) * th) * qa + np.sin(w * th) * qb) / np.sin(th))


def _mirror_hand(h: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray] | None:
    """Reflect (positions (F, 3), rotations (F, 3, 3)) across the sagittal plane: p -> M p, R -> M R M."""
    return None if h is None else (h[0] @ _M, _M @ h[1] @ _M)


class BvhReplaySource:
    """Operator frames from a BVH clip, sampled at any time with interpolation.

    Args:
        source: a BVH path, or an already parsed :class:`BvhClip`.
        mirror: make the clip's LEFT hand the control (right) hand, see module docstring.

    Raises:
        BvhError: the file cannot be parsed.
        ValueError: the clip has no motion frames.

    A clip without hips (hand-only) yields frames whose hands, head and flexion
    are all None; use :func:`mocap_adapters.skeleton.check_drivable` to refuse it.
    """

    def __init__(self, source: str | Path | BvhClip, *, mirror: bool = False) -> None:
        clip = source if isinstance(source, BvhClip) else load_bvh(source)
        if clip.n_frames == 0:
            raise ValueError(f"{clip.path}: the clip has 0 motion frames; nothing to replay")
        self.clip: BvhClip = clip
        self.mirror: bool = mirror
        self.skeleton: SkeletonMap = map_skeleton(clip)
        self.frame_time: float = clip.frame_time
        self.valid: np.ndarray = clip.valid.copy()
        self.valid.setflags(write=False)
        n = clip.n_frames
        idx = np.arange(n)
        prev = np.where(self.valid, idx, -1)
        self._prev_valid = np.maximum.accumulate(prev)
        nxt = np.where(self.valid, idx, n)
        self._next_valid = np.minimum.accumulate(nxt[::-1])[::-1]

        sk = self.skeleton
        C = sk.R_robot_bvh
        hands: dict[Side, tuple[np.ndarray, np.ndarray] | None] = {"right": None, "left": None}
        head: np.ndarray | None = None
        if sk.hips is not None:
            names = [sk.hips] + [x for x in (sk.right_hand, sk.left_hand, sk.head) if x is not None]
            P, R = clip.forward_kinematics(names)
            p_hips, R_hips = P[:, 0], R[:, 0]
            R_hips_T = np.swapaxes(R_hips, -1, -2)
            for side in ("right", "left"):
                name = sk.hand(side)
                if name is not None:
                    k = names.index(name)
                    p_hips_hand = np.einsum("nab,nb->na", R_hips_T, P[:, k] - p_hips)
                    hands[side] = (p_hips_hand @ C.T * sk.unit_scale, C @ (R_hips_T @ R[:, k]) @ C.T)
            if sk.head is not None:
                head = C @ (R_hips_T @ R[:, names.index(sk.head)]) @ C.T
        flex: dict[Side, np.ndarray | None] = {s: self._flexion(s) for s in ("right", "left")}
        if mirror:
            hands = {"right": _mirror_hand(hands["left"]), "left": _mirror_hand(hands["right"])}
            flex = {"right": flex["left"], "left": flex["right"]}
            head = None if head is None else _M @ head @ _M
        self._hands = {s: None if h is None else (h[0], _quat_from_matrix(h[1])) for s, h in hands.items()}
        self._head = None if head is None else _quat_from_matrix(head)
        self._flex = flex
        stored = [self._head, *flex.values()] + [a for h in self._hands.values() if h is not None for a in h]
        for arr in stored:
            if arr is not None:
                arr.setflags(write=False)

    def _flexion(self, side: Side) -> np.ndarray | None:
        digits = self.skeleton.digits(side)
        if digits is None:
            return None
        out = np.full((self.clip.n_frames, len(digits)), np.nan)
        for d, joints in enumerate(digits):
            if joints:
                angles = [rotation_angle(self.clip.local_rotations(j)) for j in joints]
                out[:, d] = np.mean(angles, axis=0)
        return out

    # ---------------------------------------------------------------- queries
    @property
    def frames(self) -> int:
        """Number of motion frames in the clip (valid or not)."""
        return self.clip.n_frames

    @property
    def duration(self) -> float:
        """Time of the last frame, seconds: ``(frames - 1) * frame_time``."""
        return (self.frames - 1) * self.frame_time

    def __len__(self) -> int:
        return self.frames

    def __iter__(self) -> Iterator[OperatorFrame]:
        """Every frame of the clip in order, without interpolation."""
        for k in range(self.frames):
            yield self.frame(k)

    def frame(self, index: int) -> OperatorFrame:
        """Frame ``index`` exactly (an invalid frame is filled from its valid neighbours)."""
        if not 0 <= index < self.frames:
            raise IndexError(f"frame {index} out of range 0..{self.frames - 1}")
        return self._sample(float(index), index * self.frame_time)

    def frame_at(self, t: float) -> OperatorFrame:
        """The operator frame at time ``t`` seconds (clamped to ``[0, duration]``).

        Positions and flexion are interpolated linearly, rotations by slerp,
        between the nearest valid frames around ``t``. ``valid`` is False when
        ``t`` falls on an invalid frame or between a frame and an invalid neighbour.
        """
        if not np.isfinite(t):
            raise ValueError(f"t must be a finite number of seconds, got {t!r}")
        t = min(max(float(t), 0.0), self.duration)
        f = t / self.frame_time
        if abs(f - round(f)) < 1e-6:
            f = float(round(f))
        return self._sample(f, t)

    def _sample(self, f: float, t: float) -> OperatorFrame:
        n = self.frames
        i0 = min(int(np.floor(f)), n - 1)
        a = f - i0
        i1 = min(i0 + 1, n - 1) if a > 0.0 else i0
        valid = bool(self.valid[i0] and self.valid[i1])
        fa, fb = int(self._prev_valid[i0]), int(self._next_valid[i1])
        if fa < 0:
            fa = fb
        if fb >= n:
            fb = fa
        w = 0.0 if fa == fb else min(max((f - fa) / (fb - fa), 0.0), 1.0)

        def hand(side: Side) -> HandPose | None:
            h = self._hands[side]
            if h is None:
                return None
            p = h[0][fa].copy() if w == 0.0 else (1.0 - w) * h[0][fa] + w * h[0][fb]
            return HandPose(position=p, rotation=_slerp(h[1][fa], h[1][fb], w))

        def flex(side: Side) -> np.ndarray | None:
            x = self._flex[side]
            if x is None:
                return None
            return x[fa].copy() if w == 0.0 else (1.0 - w) * x[fa] + w * x[fb]

        head = None if self._head is None else _slerp(self._head[fa], self._head[fb], w)
        return OperatorFrame(
            t=t,
            right_hand=hand("right"),
            left_hand=hand("left"),
            head_rotation=head,
            right_flexion=flex("right"),
            left_flexion=flex("left"),
            valid=valid,
        )
