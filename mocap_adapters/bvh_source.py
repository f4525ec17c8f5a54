"""Replay a BVH clip as a stream of :class:`~lta_control.types.OperatorFrame`.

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

Finger flexion per digit (thumb..pinky) is the signed position of the digit's
joints 1..3 (metacarpals excluded) between its open (0) and closed (1)
reference postures, :mod:`mocap_adapters.digit_flexion`: the defaults for the
skeleton (measured Perception Neuron legacy postures; the rest pose elsewhere)
or an operator's calibration (``references``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from lta_control.types import HandPose, OperatorFrame
from mocap_adapters.bvh import BvhClip, load_bvh
from mocap_adapters.digit_flexion import FlexionModel, HandReference, default_references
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


def _orthonormal(R: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations re-orthonormalised (BVH channels carry a few decimals); NaN stays NaN."""
    out = np.full_like(R, np.nan)
    ok = np.all(np.isfinite(R), axis=(1, 2))
    if np.any(ok):
        out[ok] = Rotation.from_matrix(R[ok]).as_matrix()
    return out


def _interpolate(Ra: np.ndarray, Rb: np.ndarray, w: float) -> np.ndarray:
    """Rotation at fraction ``w`` in [0, 1] of the geodesic from ``Ra`` to ``Rb`` (= slerp)."""
    if w <= 0.0:
        return Ra.copy()
    if w >= 1.0:
        return Rb.copy()
    return Ra @ pin.exp3(w * pin.log3(Ra.T @ Rb))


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

    def __init__(
        self,
        source: str | Path | BvhClip,
        *,
        mirror: bool = False,
        references: dict[Side, HandReference | None] | None = None,
    ) -> None:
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
        if references is None:
            references = default_references(clip, sk)
        self.references: dict[Side, HandReference | None] = references
        flex = self._flexion(references)
        if mirror:
            hands = {"right": _mirror_hand(hands["left"]), "left": _mirror_hand(hands["right"])}
            flex = {"right": flex["left"], "left": flex["right"]}
            head = None if head is None else _M @ head @ _M
        # Packed for sampling every 2 ms controller tick (~15 µs a sample): positions
        # and flexion side by side in one (N, L) array, lerped in one operation;
        # rotations as matrices, interpolated on the geodesic R_a exp(w log(R_aᵀ R_b))
        # (= slerp), with log(R_kᵀ R_k+1) precomputed for consecutive frames.
        self._lin_slices: dict[str, slice | None] = {}
        cols: list[np.ndarray] = []
        width = 0
        for key, arr in (
            ("right_pos", hands["right"][0] if hands["right"] else None),
            ("left_pos", hands["left"][0] if hands["left"] else None),
            ("right_flex", flex["right"]),
            ("left_flex", flex["left"]),
        ):
            if arr is None:
                self._lin_slices[key] = None
                continue
            self._lin_slices[key] = slice(width, width + arr.shape[1])
            width += arr.shape[1]
            cols.append(arr)
        self._lin = np.concatenate(cols, axis=1) if cols else np.zeros((n, 0))
        rots = {"right": hands["right"][1] if hands["right"] else None}
        rots["left"] = hands["left"][1] if hands["left"] else None
        rots["head"] = head
        self._rot_index = {}
        mats = []
        for key, R in rots.items():
            if R is not None:
                self._rot_index[key] = len(mats)
                mats.append(_orthonormal(R))
        self._rot = np.stack(mats, axis=1) if mats else np.zeros((n, 0, 3, 3))
        rel = np.swapaxes(self._rot[:-1], -1, -2) @ self._rot[1:]  # (N-1, K, 3, 3)
        self._omega = np.full(rel.shape[:-1], np.nan)
        ok = np.all(np.isfinite(rel), axis=(-1, -2))
        if np.any(ok):
            self._omega[ok] = Rotation.from_matrix(rel[ok]).as_rotvec()
        for arr in (self._lin, self._rot, self._omega):
            arr.setflags(write=False)
        # Python lists: scalar look-ups in the per-tick path without numpy scalars.
        self._n = n
        self._duration = (n - 1) * self.frame_time
        self._valid_list = [bool(v) for v in self.valid]
        self._prev_list = [int(v) for v in self._prev_valid]
        self._next_list = [int(v) for v in self._next_valid]

    def _flexion(self, references: dict[Side, HandReference | None]) -> dict[Side, np.ndarray | None]:
        joints = [j for r in references.values() if r is not None for d in r.digits if d for j in d.joints]
        model = FlexionModel(joints, references)
        if not joints:
            return {s: None if references.get(s) is None else np.full((self.clip.n_frames, 5), np.nan)
                    for s in ("right", "left")}  # fmt: skip
        R = np.stack([self.clip.local_rotations(j) for j in joints], axis=1)
        return model(R)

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
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be a finite number of seconds, got {t!r}")
        t = min(max(t, 0.0), self._duration)
        f = t / self.frame_time
        if abs(f - round(f)) < 1e-6:
            f = float(round(f))
        return self._sample(f, t)

    def frames_at(self, times: np.ndarray) -> list[OperatorFrame]:
        """:meth:`frame_at` for many times at once (s), vectorised; same values to ~1e-15.

        The replay loop samples its clip in blocks of ticks with this: one sample costs
        ~1 µs here against ~15-25 µs through :meth:`frame_at` (Python and pinocchio call
        overhead per tick). Frames of one call share arrays: read them, do not write.
        """
        t = np.asarray(times, dtype=float).reshape(-1)
        if not np.all(np.isfinite(t)):
            bad = t[~np.isfinite(t)][0]
            raise ValueError(f"t must be a finite number of seconds, got {bad!r}")
        n = self._n
        t = np.clip(t, 0.0, self._duration)
        f = t / self.frame_time
        r = np.round(f)
        f = np.where(np.abs(f - r) < 1e-6, r, f)
        i0 = np.minimum(np.floor(f).astype(np.intp), n - 1)
        a = f - i0
        i1 = np.where(a > 0.0, np.minimum(i0 + 1, n - 1), i0)
        valid = self.valid[i0] & self.valid[i1]
        fa, fb = self._prev_valid[i0], self._next_valid[i1]
        fa = np.where(fa < 0, fb, fa)
        fb = np.where(fb >= n, fa, fb)
        same = fa == fb
        w = np.where(same, 0.0, np.clip((f - fa) / np.where(same, 1, fb - fa), 0.0, 1.0))
        la, lb = self._lin[fa], self._lin[fb]
        x = la + w[:, None] * (lb - la)
        still = w == 0.0
        x[still] = la[still]  # exact copies (0 · (NaN - NaN) would not be)
        rot = self._rot[fa].copy()  # (T, K, 3, 3); rows with w == 0 are final
        step = ~still & (fb == fa + 1)
        if np.any(step):
            om = w[step, None, None] * self._omega[fa[step]]  # (S, K, 3) rotation vectors
            step_R = Rotation.from_rotvec(om.reshape(-1, 3)).as_matrix()
            rot[step] = rot[step] @ step_R.reshape((*om.shape, 3))
        for j in np.flatnonzero(~still & ~step):  # across a gap of invalid frames: rare
            rot[j] = [
                _interpolate(Ra, Rb, w[j]) for Ra, Rb in zip(self._rot[fa[j]], self._rot[fb[j]], strict=True)
            ]
        sl, ri = self._lin_slices, self._rot_index
        rp, lp = sl["right_pos"], sl["left_pos"]
        rk, lk, kh = ri.get("right"), ri.get("left"), ri.get("head")
        rf, lf = sl["right_flex"], sl["left_flex"]
        out = []
        for j, (tj, vj) in enumerate(zip(t.tolist(), valid.tolist(), strict=True)):
            xj, Rj = x[j], rot[j]
            out.append(
                OperatorFrame(
                    t=tj,
                    right_hand=None if rp is None or rk is None else HandPose(xj[rp], Rj[rk]),
                    left_hand=None if lp is None or lk is None else HandPose(xj[lp], Rj[lk]),
                    head_rotation=None if kh is None else Rj[kh],
                    right_flexion=None if rf is None else xj[rf],
                    left_flexion=None if lf is None else xj[lf],
                    valid=vj,
                )
            )
        return out

    def _sample(self, f: float, t: float) -> OperatorFrame:
        n = self._n
        i0 = min(math.floor(f), n - 1)
        a = f - i0
        i1 = min(i0 + 1, n - 1) if a > 0.0 else i0
        valid = self._valid_list[i0] and self._valid_list[i1]
        fa, fb = self._prev_list[i0], self._next_list[i1]
        if fa < 0:
            fa = fb
        if fb >= n:
            fb = fa
        w = 0.0 if fa == fb else min(max((f - fa) / (fb - fa), 0.0), 1.0)

        x = self._lin[fa].copy() if w == 0.0 else self._lin[fa] + w * (self._lin[fb] - self._lin[fa])
        if w == 0.0:
            rot = list(self._rot[fa].copy())
        elif fb == fa + 1:
            rot = [Ra @ pin.exp3(w * om) for Ra, om in zip(self._rot[fa], self._omega[fa], strict=True)]
        else:  # across a gap of invalid frames
            rot = [_interpolate(Ra, Rb, w) for Ra, Rb in zip(self._rot[fa], self._rot[fb], strict=True)]
        sl, ri = self._lin_slices, self._rot_index

        def hand(side: Side) -> HandPose | None:
            ps, k = sl[f"{side}_pos"], ri.get(side)
            if ps is None or k is None:
                return None
            return HandPose(position=x[ps], rotation=rot[k])

        rf, lf, kh = sl["right_flex"], sl["left_flex"], ri.get("head")
        return OperatorFrame(
            t=t,
            right_hand=hand("right"),
            left_hand=hand("left"),
            head_rotation=None if kh is None else rot[kh],
            right_flexion=None if rf is None else x[rf],
            left_flexion=None if lf is None else x[lf],
            valid=valid,
        )
