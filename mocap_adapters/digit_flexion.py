"""Signed per-digit flexion: where each digit sits between its open and closed postures.

A digit (thumb..pinky) has joints j = 1..J (proximal -> distal, metacarpals
excluded) with local rotations ``R_j``. Given an open reference ``O_j`` and a
closed (fist) reference ``C_j`` per joint, in rotation vectors (rad, the joint's
parent frame, the BVH local rotation)::

    d_j = log(O_j^T R_j)          where the joint is, seen from its open posture
    e_j = log(O_j^T C_j)          the open -> closed step of that joint
    flexion = sum_j d_j . e_j / sum_j |e_j|^2

i.e. the position of the stacked joint rotations along the open -> closed
direction: 0 at the open posture, 1 at the closed one, negative when more open
than the reference, above 1 past it. Motion orthogonal to that direction
(abduction, the constant splay offsets of the PN index/ring/pinky joint 1)
does not count, and a joint that moves the other way when the hand closes (the
PN thumb's distal joint straightens in a fist) counts with its own sign.

Defaults (no calibration), :func:`default_references`:

* **Perception Neuron, Axis Neuron legacy skeleton** (59 joints, ``Spine3``,
  ``*InHand*`` metacarpals; the skeleton of ``pn_axisneuron_*`` files and of the
  project's sample clip): the measured open and fist rotations of a real operator
  quoted in issue 12 (left hand, YXZ degrees; the right hand is the mirror image,
  Y and Z change sign): thumb open Thumb1 (-52.3, 0, -34.6), Thumb2 (-13.4, 0, 9.8),
  Thumb3 (74.6, 0, 0), fist (-35.7, 0, -31.4), (19.9, 0, 13.0), (47.3, 0, 0); the
  fingers' joints 1..3 Z = +4 open and -63 (index), -80, -97, -113 (pinky) closed
  (middle and ring interpolated between the measured index and pinky).
* **Any other skeleton** (Axis Studio, Mixamo, ...): no posture is known, so the
  flexion is the mean rotation angle of the digit's joints from the skeleton's rest
  pose divided by :data:`REST_SCALE_RAD` (unsigned; 1 at 1.5 rad for the fingers,
  1.0 rad for the thumb). Calibrate (``lta-console calibrate``) for these.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lta_control.types import DIGITS
from mocap_adapters.bvh import BvhClip
from mocap_adapters.skeleton import Side, SkeletonMap
from mocap_adapters.so3 import so3_log

__all__ = [
    "PN_LEGACY_CLOSED_DEG",
    "PN_LEGACY_OPEN_DEG",
    "REST_SCALE_RAD",
    "DigitReference",
    "FlexionModel",
    "HandReference",
    "default_references",
    "is_pn_legacy",
]

#: Rest-pose fallback: the joint angle (rad) that reads as flexion 1, thumb..pinky.
REST_SCALE_RAD = (1.0, 1.5, 1.5, 1.5, 1.5)

# Left hand, per digit, per joint 1..3: (Y, X, Z) degrees of the YXZ channels.
_F_OPEN = ((0.0, 0.0, 4.0),) * 3
PN_LEGACY_OPEN_DEG: dict[str, tuple[tuple[float, float, float], ...]] = {
    "thumb": ((-52.3, 0.0, -34.6), (-13.4, 0.0, 9.8), (74.6, 0.0, 0.0)),
    "index": _F_OPEN,
    "middle": _F_OPEN,
    "ring": _F_OPEN,
    "pinky": _F_OPEN,
}
PN_LEGACY_CLOSED_DEG: dict[str, tuple[tuple[float, float, float], ...]] = {
    "thumb": ((-35.7, 0.0, -31.4), (19.9, 0.0, 13.0), (47.3, 0.0, 0.0)),
    "index": ((0.0, 0.0, -63.0),) * 3,
    "middle": ((0.0, 0.0, -80.0),) * 3,
    "ring": ((0.0, 0.0, -97.0),) * 3,
    "pinky": ((0.0, 0.0, -113.0),) * 3,
}


def _rotvec_yxz(deg: np.ndarray, side: Side) -> np.ndarray:
    """(J, 3) YXZ degrees of the LEFT hand -> rotation vectors (rad) of ``side`` (mirrored: Y, Z negated)."""
    d = np.array(deg, dtype=float)
    if side == "right":
        d = d * np.array([-1.0, 1.0, -1.0])
    return Rotation.from_euler("YXZ", d, degrees=True).as_rotvec()


@dataclass(frozen=True)
class DigitReference:
    """One digit's references: joint names and, per joint, the open and closed local
    rotation vectors (rad, (J, 3)). ``closed_rotvec`` None: the rest-pose fallback
    (unsigned angle from the rest pose / ``rest_scale_rad``)."""

    joints: tuple[str, ...]
    open_rotvec: np.ndarray
    closed_rotvec: np.ndarray | None
    rest_scale_rad: float = 1.5

    @property
    def travel_rad(self) -> float:
        """Length of the open -> closed step, sqrt(sum_j |e_j|^2) (rad); nan for the fallback."""
        if self.closed_rotvec is None:
            return float("nan")
        return float(np.sqrt(np.sum(self._steps() ** 2)))

    def _steps(self) -> np.ndarray:
        assert self.closed_rotvec is not None
        open_ = Rotation.from_rotvec(self.open_rotvec)
        return (open_.inv() * Rotation.from_rotvec(self.closed_rotvec)).as_rotvec()


@dataclass(frozen=True)
class HandReference:
    """Per digit (thumb..pinky) the references of one hand; None where the skeleton lacks
    the digit. ``source``: where they come from (shown by the console)."""

    side: Side
    digits: tuple[DigitReference | None, ...]
    source: str


def is_pn_legacy(clip: BvhClip) -> bool:
    """An Axis Neuron (legacy Perception Neuron) hierarchy: Spine3 parent of both shoulders,
    metacarpal ``*InHand*`` joints and three thumb joints per hand."""
    names = set(clip.joint_names)
    need = {"Spine3", "LeftShoulder", "RightShoulder", "LeftInHandIndex", "RightInHandIndex"}
    need |= {f"{s}HandThumb{k}" for s in ("Left", "Right") for k in (1, 2, 3)}
    if not need <= names:
        return False
    spine3 = clip.index("Spine3")
    return all(clip.joints[clip.index(f"{s}Shoulder")].parent == spine3 for s in ("Left", "Right"))


def default_references(clip: BvhClip, skeleton: SkeletonMap) -> dict[Side, HandReference | None]:
    """The references used without a calibration (see the module docstring)."""
    pn = is_pn_legacy(clip)
    out: dict[Side, HandReference | None] = {}
    for side in ("right", "left"):
        digits = skeleton.digits(side)
        if digits is None:
            out[side] = None
            continue
        refs: list[DigitReference | None] = []
        for d, joints in enumerate(digits):
            if not joints:
                refs.append(None)
            elif pn and len(joints) == 3:
                name = DIGITS[d]
                refs.append(
                    DigitReference(
                        joints,
                        _rotvec_yxz(PN_LEGACY_OPEN_DEG[name], side),
                        _rotvec_yxz(PN_LEGACY_CLOSED_DEG[name], side),
                    )
                )
            else:
                refs.append(DigitReference(joints, np.zeros((len(joints), 3)), None, REST_SCALE_RAD[d]))
        source = "Perception Neuron legacy defaults" if pn else "rest pose (uncalibrated)"
        out[side] = HandReference(side, tuple(refs), source)
    return out


class FlexionModel:
    """Per-digit flexion of both hands from the local rotations of a fixed list of joints.

    Args:
        joints: the joint names whose local rotations are passed to :meth:`__call__`, in order.
        references: per side the hand's references (None: the hand has no finger data);
            every reference joint must be in ``joints``.

    Raises:
        ValueError: a reference names a joint not in ``joints``.
    """

    def __init__(self, joints: Sequence[str], references: dict[Side, HandReference | None]) -> None:
        self.joints = tuple(joints)
        self.references = references
        slot = {n: k for k, n in enumerate(self.joints)}
        k = len(self.joints)
        self._open_T = np.broadcast_to(np.eye(3), (k, 3, 3)).copy()
        self._step = np.zeros((k, 3))
        self._signed = np.zeros(k, dtype=bool)
        self._A: dict[Side, np.ndarray | None] = {}
        for side in ("right", "left"):
            ref = references.get(side)
            if ref is None:
                self._A[side] = None
                continue
            A = np.zeros((len(ref.digits), k))
            for d, dr in enumerate(ref.digits):
                if dr is None:
                    A[d, :] = np.nan
                    continue
                missing = [j for j in dr.joints if j not in slot]
                if missing:
                    raise ValueError(f"{side} {DIGITS[d]} flexion reference: unknown joints {missing}")
                idx = [slot[j] for j in dr.joints]
                self._open_T[idx] = np.swapaxes(Rotation.from_rotvec(dr.open_rotvec).as_matrix(), -1, -2)
                if dr.closed_rotvec is None:
                    A[d, idx] = 1.0 / (len(idx) * dr.rest_scale_rad)
                else:
                    e = dr._steps()
                    self._step[idx] = e
                    self._signed[idx] = True
                    A[d, idx] = 1.0 / max(float(np.sum(e**2)), 1e-12)
            self._A[side] = A

    def __call__(self, R_local: np.ndarray) -> dict[Side, np.ndarray | None]:
        """Flexion per side, (..., 5), from local rotations (..., K, 3, 3) of :attr:`joints`.
        A non-finite rotation gives NaN for its digit."""
        R = np.asarray(R_local, dtype=float)
        d = so3_log(self._open_T @ R)
        v = np.where(self._signed, np.einsum("...kc,kc->...k", d, self._step), np.linalg.norm(d, axis=-1))
        return {side: None if A is None else v @ A.T for side, A in self._A.items()}
