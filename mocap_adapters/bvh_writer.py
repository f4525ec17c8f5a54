"""Write Perception-Neuron-legacy-style BVH files (for generated test clips).

The skeleton :data:`PN_LEGACY_SKELETON` has the joint names and hierarchy of
an Axis Neuron (legacy Perception Neuron) export -- 59 joints, Spine..Spine3,
shoulders under Spine3, 19 finger joints per hand -- with our own offsets for
a plausible adult (hips 95 cm above the floor, upper arm 29 cm, forearm
25.5 cm). Like Axis Neuron: centimetres, +Y up, the character faces +Z (its left
is +X), T-pose with palms down and thumbs forward; the root ``Hips`` has the 6
channels ``Xposition Yposition Zposition Yrotation Xrotation Zrotation``, every
other joint ``Yrotation Xrotation Zrotation`` (``R = Ry @ Rx @ Rz``).

Numbers are written with 2 decimals (0.01 deg, 0.1 mm) and trailing zeros
dropped, to keep files small.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "JOINT_CHANNELS",
    "PN_LEGACY_JOINT_NAMES",
    "PN_LEGACY_SKELETON",
    "ROOT_CHANNELS",
    "SkeletonJointSpec",
    "euler_yxz_deg",
    "write_bvh",
]

ROOT_CHANNELS: tuple[str, ...] = (
    "Xposition",
    "Yposition",
    "Zposition",
    "Yrotation",
    "Xrotation",
    "Zrotation",
)
JOINT_CHANNELS: tuple[str, ...] = ("Yrotation", "Xrotation", "Zrotation")


@dataclass(frozen=True)
class SkeletonJointSpec:
    """One joint of a skeleton to write: offset (cm) in the parent's frame."""

    name: str
    parent: str | None
    offset_cm: tuple[float, float, float]
    end_site_cm: tuple[float, float, float] | None = None


def _arm(side: str) -> list[SkeletonJointSpec]:
    """Shoulder, arm and hand of one side; the right side is the left mirrored in X."""
    sx = 1.0 if side == "Left" else -1.0

    def j(
        name: str, parent: str, x: float, y: float, z: float, end: tuple[float, float, float] | None = None
    ):
        e = None if end is None else (sx * end[0], end[1], end[2])
        return SkeletonJointSpec(
            f"{side}{name}", f"{side}{parent}" if parent != "Spine3" else parent, (sx * x, y, z), e
        )

    out = [
        j("Shoulder", "Spine3", 3.0, 8.0, 0.0),
        j("Arm", "Shoulder", 14.0, 0.0, 0.0),
        j("ForeArm", "Arm", 29.0, 0.0, 0.0),
        j("Hand", "ForeArm", 25.5, 0.0, 0.0),
        j("HandThumb1", "Hand", 2.5, -0.5, 3.0),
        j("HandThumb2", "HandThumb1", 3.5, 0.0, 0.0),
        j("HandThumb3", "HandThumb2", 2.7, 0.0, 0.0, (2.2, 0.0, 0.0)),
    ]
    # digit: (metacarpal offset, joint-1 offset, phalanx 2, phalanx 3, tip)
    fingers = {
        "Index": ((3.0, 0.4, 2.0), (5.5, 0.0, 0.9), 3.8, 2.2, 1.9),
        "Middle": ((3.2, 0.4, 0.7), (5.4, 0.0, 0.3), 4.1, 2.6, 2.0),
        "Ring": ((3.1, 0.4, -0.3), (4.9, 0.0, -0.5), 3.6, 2.4, 1.9),
        "Pinky": ((2.9, 0.3, -1.3), (4.3, 0.0, -1.0), 2.9, 1.9, 1.7),
    }
    for digit, (meta, first, l2, l3, tip) in fingers.items():
        out += [
            j(f"InHand{digit}", "Hand", *meta),
            j(f"Hand{digit}1", f"InHand{digit}", *first),
            j(f"Hand{digit}2", f"Hand{digit}1", l2, 0.0, 0.0),
            j(f"Hand{digit}3", f"Hand{digit}2", l3, 0.0, 0.0, (tip, 0.0, 0.0)),
        ]
    return out


def _leg(side: str) -> list[SkeletonJointSpec]:
    sx = 1.0 if side == "Left" else -1.0
    return [
        SkeletonJointSpec(f"{side}UpLeg", "Hips", (sx * 9.0, -2.0, 0.0)),
        SkeletonJointSpec(f"{side}Leg", f"{side}UpLeg", (0.0, -43.0, 0.0)),
        SkeletonJointSpec(f"{side}Foot", f"{side}Leg", (0.0, -43.0, 0.0), (0.0, -7.0, 15.0)),
    ]


#: 59 joints in file (depth-first) order: Hips, right leg, left leg, spine, neck/head, right arm, left arm.
PN_LEGACY_SKELETON: tuple[SkeletonJointSpec, ...] = (
    SkeletonJointSpec("Hips", None, (0.0, 95.0, 0.0)),
    *_leg("Right"),
    *_leg("Left"),
    SkeletonJointSpec("Spine", "Hips", (0.0, 12.0, 0.0)),
    SkeletonJointSpec("Spine1", "Spine", (0.0, 10.0, 0.0)),
    SkeletonJointSpec("Spine2", "Spine1", (0.0, 10.0, 0.0)),
    SkeletonJointSpec("Spine3", "Spine2", (0.0, 10.0, 0.0)),
    SkeletonJointSpec("Neck", "Spine3", (0.0, 11.0, 0.0)),
    SkeletonJointSpec("Head", "Neck", (0.0, 9.5, 0.0), (0.0, 17.0, 0.0)),
    *_arm("Right"),
    *_arm("Left"),
)
PN_LEGACY_JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in PN_LEGACY_SKELETON)


def euler_yxz_deg(R: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) -> BVH ``Yrotation Xrotation Zrotation`` angles (..., 3), degrees."""
    R = np.asarray(R, dtype=np.float64)
    flat = R.reshape(-1, 3, 3)
    out = Rotation.from_matrix(flat).as_euler("YXZ", degrees=True)
    return out.reshape((*R.shape[:-2], 3))


def _validate(skeleton: Sequence[SkeletonJointSpec]) -> dict[str, list[int]]:
    children: dict[str, list[int]] = {j.name: [] for j in skeleton}
    if len(children) != len(skeleton):
        raise ValueError("skeleton has duplicate joint names")
    if not skeleton or skeleton[0].parent is not None:
        raise ValueError("the first joint of the skeleton must be the root (parent None)")
    seen: set[str] = set()
    for i, j in enumerate(skeleton):
        if i > 0:
            if j.parent not in seen:
                raise ValueError(f"joint {j.name!r}: parent {j.parent!r} must be listed before it")
            children[j.parent].append(i)
        seen.add(j.name)
    return children


def write_bvh(
    path: str | Path,
    *,
    frame_time: float,
    root_position_cm: np.ndarray,
    rotations_yxz_deg: np.ndarray,
    skeleton: Sequence[SkeletonJointSpec] = PN_LEGACY_SKELETON,
) -> int:
    """Write a BVH file; returns its size in bytes.

    Args:
        path: output file (LF line endings).
        frame_time: seconds per frame.
        root_position_cm: (F, 3) root translation (replaces the root OFFSET), cm.
        rotations_yxz_deg: (F, J, 3) local rotation of every joint of ``skeleton``
            (in its order) as (Yrotation, Xrotation, Zrotation) degrees, ``R = Ry @ Rx @ Rz``.
        skeleton: joints in depth-first order, children in the order listed.
    """
    children = _validate(skeleton)
    pos = np.asarray(root_position_cm, dtype=np.float64)
    rot = np.asarray(rotations_yxz_deg, dtype=np.float64)
    n = pos.shape[0]
    if pos.shape != (n, 3) or rot.shape != (n, len(skeleton), 3):
        raise ValueError(
            f"expected root_position_cm (F, 3) and rotations_yxz_deg (F, {len(skeleton)}, 3), "
            f"got {pos.shape} and {rot.shape}"
        )
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rot))):
        raise ValueError("root positions and rotations must be finite")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise ValueError(f"frame_time must be > 0 s, got {frame_time!r}")

    out: list[str] = ["HIERARCHY"]

    def fmt3(v: tuple[float, float, float]) -> str:
        return " ".join(f"{x:.3f}" for x in v)

    def emit(i: int, depth: int) -> None:
        j, ind = skeleton[i], "    " * depth
        out.append(f"{ind}{'ROOT' if i == 0 else 'JOINT'} {j.name}")
        out.append(f"{ind}{{")
        out.append(f"{ind}    OFFSET {fmt3(j.offset_cm)}")
        ch = ROOT_CHANNELS if i == 0 else JOINT_CHANNELS
        out.append(f"{ind}    CHANNELS {len(ch)} {' '.join(ch)}")
        for c in children[j.name]:
            emit(c, depth + 1)
        if j.end_site_cm is not None:
            out.extend(
                [
                    f"{ind}    End Site",
                    f"{ind}    {{",
                    f"{ind}        OFFSET {fmt3(j.end_site_cm)}",
                    f"{ind}    }}",
                ]
            )
        out.append(f"{ind}}}")

    emit(0, 0)
    out += ["MOTION", f"Frames: {n}", f"Frame Time: {frame_time:.6f}"]
    table = np.concatenate([pos, rot.reshape(n, -1)], axis=1)
    table = np.round(table, 2) + 0.0  # + 0.0 turns -0.0 into 0.0
    row_fmt = " ".join(["%.2f"] * table.shape[1])
    body = "\n".join(row_fmt % tuple(r) for r in table.tolist())
    body = re.sub(r"\.00(?= |$)", "", body, flags=re.MULTILINE)
    body = re.sub(r"(\.\d)0(?= |$)", r"\1", body, flags=re.MULTILINE)
    text = "\n".join(out) + "\n" + body + ("\n" if n else "")
    data = text.encode("ascii")
    Path(path).write_bytes(data)
    return len(data)
