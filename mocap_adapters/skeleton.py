"""Find the joints that drive the robot in a BVH skeleton, and its units and axes.

Roles: hips, head, right/left hand (the *wrist* joint) and, per hand, the finger
joints of each digit (thumb..pinky, proximal -> distal; metacarpal joints such
as Perception Neuron's ``RightInHandIndex`` are excluded because they do not
flex). Names handled (namespace prefixes like ``mixamorig:`` are stripped,
matching is case-insensitive and ignores ``_ . -``):

========================  ==================================================
Perception Neuron (Axis   ``Hips``, ``Head``, ``RightHand``,
Neuron legacy / Studio)   ``RightHandThumb1..3``, ``RightHandIndex1..3`` ...
Mixamo                    ``mixamorig:RightHand``, ``mixamorig:RightHandIndex1``
Bandai Namco              ``Hips``, ``Head``, ``Hand_R`` / ``Hand_L``
MotionBuilder/mocapbank   ``RightWrist`` (used when there is no ``RightHand``)
ManipNet hand-only        root ``WRIST``, no hips: ``hand_only=True``, no hands
========================  ==================================================

Units (metres per file unit) are chosen among m, dm, cm and mm as the one that
makes the hip-to-ankle chain closest to 0.85 m (else hips-to-head 0.6 m, else
for hand-only skeletons wrist-to-fingertip 0.19 m).

Axes: ``R_robot_bvh`` maps vectors in the *hips joint's local frame* to robot
axes (x forward, y left, z up). Up is the hips -> head direction, left the mean
right -> left direction of mirrored joint pairs, forward = left x up, each
snapped to the nearest signed axis. They come from the rest pose (OFFSETs with
zero rotations) when that pose is a consistent standing pose (head above the
hips, feet below), which is the case for Perception Neuron, Mixamo and
mocapbank files (+Y up, facing +Z). Skeletons whose rest pose is not a pose
(Bandai Namco: every bone along its own local +X) are measured in the hips'
frame over the motion instead (there: up +X, forward +Y of the hips frame).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lta_control.types import DIGITS
from mocap_adapters.bvh import BvhClip

__all__ = ["SkeletonMap", "check_drivable", "map_skeleton"]

Side = Literal["right", "left"]
_UNITS: tuple[tuple[str, float], ...] = (("m", 1.0), ("dm", 0.1), ("cm", 0.01), ("mm", 0.001))
_LEG_M, _TORSO_M, _HAND_M = 0.85, 0.60, 0.19
_DIGIT_ALIASES = {**{d: d for d in DIGITS}, "little": "pinky"}
_FINGER_RE = re.compile(r"^(?:hand)?(thumb|index|middle|ring|pinky|little)([1-3])$")
_AXES = ("X", "Y", "Z")


@dataclass(frozen=True, eq=False)
class SkeletonMap:
    """Roles, units and axes of a BVH skeleton.

    Attributes:
        hips, head, right_hand, left_hand: joint names, or None when absent.
        right_digits, left_digits: per digit (thumb..pinky) the joint names
            proximal -> distal (joints 1..3, metacarpals excluded); a digit the
            skeleton lacks is ``()``; None when the hand has no finger joints.
        hand_only: no hips but finger joints (e.g. ManipNet): cannot drive the robot.
        unit_scale: metres per file unit; unit_name: "m", "dm", "cm" or "mm".
        R_robot_bvh: (3, 3) robot axes <- hips-local axes (rows: forward, left, up).
        up_axis, forward_axis: e.g. "+Y", "+Z" (in the hips' local frame).
        axes_source: "rest" (rest pose), "motion" (measured over frames) or
            "default" (could not tell: +Y up, facing +Z assumed).
    """

    hips: str | None
    head: str | None
    right_hand: str | None
    left_hand: str | None
    right_digits: tuple[tuple[str, ...], ...] | None
    left_digits: tuple[tuple[str, ...], ...] | None
    hand_only: bool
    unit_scale: float
    unit_name: str
    R_robot_bvh: np.ndarray
    up_axis: str
    forward_axis: str
    axes_source: str

    def hand(self, side: Side) -> str | None:
        return self.right_hand if side == "right" else self.left_hand

    def digits(self, side: Side) -> tuple[tuple[str, ...], ...] | None:
        return self.right_digits if side == "right" else self.left_digits


def _strip_ns(name: str) -> str:
    return re.split(r"[:|]", name)[-1].lower()


def _alnum(s: str) -> str:
    return re.sub(r"[^a-z0-9]", "", s)


def _side_base(name: str) -> tuple[Side | None, str]:
    """('right'|'left'|None, normalised base name without the side)."""
    s = _strip_ns(name)
    prefixes: tuple[tuple[str, Side], ...] = (("left", "left"), ("right", "right"))
    for prefix, side in prefixes:
        if s.startswith(prefix):
            return side, _alnum(s[len(prefix) :])
    m = re.match(r"^([lr])[_.\-](.+)$", s)
    if m:
        return ("left" if m.group(1) == "l" else "right"), _alnum(m.group(2))
    m = re.match(r"^(.+)[_.\-]([lr])$", s)
    if m:
        return ("left" if m.group(2) == "l" else "right"), _alnum(m.group(1))
    return None, _alnum(s)


def _find_unsided(clip: BvhClip, bases: tuple[str, ...]) -> str | None:
    keys = [(_side_base(j.name), j.name) for j in clip.joints]
    for base in bases:  # in order of preference
        for (side, b), name in keys:
            if side is None and b == base:
                return name
    return None


def _find_hand(clip: BvhClip, side: Side) -> str | None:
    for base in ("hand", "wrist"):
        for j in clip.joints:
            if _side_base(j.name) == (side, base):
                return j.name
    return None


def _is_descendant(clip: BvhClip, joint: int, ancestor: int) -> bool:
    return ancestor in clip.ancestors(joint)


def _find_digits(clip: BvhClip, side: Side, wrist: str | None) -> tuple[tuple[str, ...], ...] | None:
    if wrist is None:
        return None
    w = clip.index(wrist)
    found: dict[str, list[tuple[int, str]]] = {d: [] for d in DIGITS}
    for i, j in enumerate(clip.joints):
        s, base = _side_base(j.name)
        m = _FINGER_RE.match(base) if s == side else None
        if m and _is_descendant(clip, i, w):
            found[_DIGIT_ALIASES[m.group(1)]].append((int(m.group(2)), j.name))
    if not any(found.values()):
        return None
    return tuple(tuple(n for _, n in sorted(found[d])) for d in DIGITS)


def _chain_length(clip: BvhClip, joint: int, ancestor: int) -> float:
    """Sum of OFFSET lengths from ``ancestor`` (exclusive) down to ``joint``."""
    total, i = 0.0, joint
    while i != ancestor and i >= 0:
        total += float(np.linalg.norm(clip.joints[i].offset))
        i = clip.joints[i].parent
    return total


def _pick_unit(length: float, expected_m: float) -> tuple[str, float]:
    if not np.isfinite(length) or length <= 0:
        return "cm", 0.01
    return min(_UNITS, key=lambda u: abs(np.log(length * u[1] / expected_m)))


def _snap(v: np.ndarray, min_share: float = 0.6) -> np.ndarray | None:
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < 1e-9:
        return None
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) / n < min_share:
        return None
    out = np.zeros(3)
    out[k] = np.sign(v[k])
    return out


def _axis_name(v: np.ndarray) -> str:
    k = int(np.argmax(np.abs(v)))
    return ("+" if v[k] > 0 else "-") + _AXES[k]


def _pairs(clip: BvhClip) -> list[tuple[int, int]]:
    by_key: dict[tuple[str, str], int] = {}
    for i, j in enumerate(clip.joints):
        side, base = _side_base(j.name)
        if side is not None:
            by_key.setdefault((side, base), i)
    return [
        (li, by_key[("right", b)]) for (s, b), li in by_key.items() if s == "left" and ("right", b) in by_key
    ]


def _axes_from(up_v: np.ndarray | None, left_v: np.ndarray | None) -> tuple[np.ndarray, np.ndarray] | None:
    if up_v is None or left_v is None:
        return None
    up = _snap(up_v)
    if up is None:
        return None
    left = _snap(left_v - np.dot(left_v, up) * up)
    if left is None or abs(np.dot(left, up)) > 0.5:
        return None
    return up, left


def _detect_axes(
    clip: BvhClip, hips: str | None, head: str | None, feet: list[int]
) -> tuple[np.ndarray, np.ndarray, str]:
    pairs = _pairs(clip)
    if hips is not None and head is not None and pairs:
        h, hd = clip.index(hips), clip.index(head)
        rest = clip.rest_positions()
        up_v = rest[hd] - rest[h]
        left_v = sum((rest[a] - rest[b] for a, b in pairs), np.zeros(3))
        axes = _axes_from(up_v, left_v)
        feet_below = all(np.dot(rest[f] - rest[h], up_v) < 0 for f in feet)
        if axes is not None and feet_below:
            return axes[0], axes[1], "rest"
        # measure in the hips' local frame over (a subsample of) the valid frames
        frames = np.flatnonzero(clip.valid)
        if frames.size:
            frames = frames[:: max(1, frames.size // 200)]
            names = [hips, head] + [clip.joints[i].name for ab in pairs for i in ab]
            P, R = clip.forward_kinematics(names, frames)
            R_h = R[:, 0]

            def local(k: int) -> np.ndarray:
                return np.einsum("nba,nb->na", R_h, P[:, k] - P[:, 0])

            up_v = np.median(local(1), axis=0)
            left_v = sum(
                (np.median(local(2 + 2 * k) - local(3 + 2 * k), axis=0) for k in range(len(pairs))),
                np.zeros(3),
            )
            axes = _axes_from(up_v, left_v)
            if axes is not None:
                return axes[0], axes[1], "motion"
    return np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), "default"


def map_skeleton(clip: BvhClip) -> SkeletonMap:
    """Assign roles, units and axes to ``clip``'s skeleton (see the module docstring)."""
    hips = _find_unsided(clip, ("hips", "hip", "pelvis"))
    head = _find_unsided(clip, ("head",))
    has_fingers = any(re.search(r"thumb|index|pinky", _strip_ns(j.name)) for j in clip.joints)
    hand_only = hips is None and has_fingers
    right = left = None
    if hips is not None:
        right, left = _find_hand(clip, "right"), _find_hand(clip, "left")
    right_digits = _find_digits(clip, "right", right)
    left_digits = _find_digits(clip, "left", left)

    feet: list[int] = []
    if hips is not None:
        h = clip.index(hips)
        feet = [
            i
            for i, j in enumerate(clip.joints)
            if _side_base(j.name)[1] in ("foot", "ankle") and _is_descendant(clip, i, h)
        ]
    if hips is not None and feet:
        leg = float(np.mean([_chain_length(clip, f, clip.index(hips)) for f in feet]))
        unit_name, scale = _pick_unit(leg, _LEG_M)
    elif hips is not None and head is not None:
        unit_name, scale = _pick_unit(_chain_length(clip, clip.index(head), clip.index(hips)), _TORSO_M)
    else:  # hand-only (or unknown): longest root -> fingertip chain
        tips = [
            _chain_length(clip, i, -1) + (0.0 if j.end_site is None else float(np.linalg.norm(j.end_site)))
            for i, j in enumerate(clip.joints)
            if j.parent >= 0
        ]
        root_off = float(np.linalg.norm(clip.joints[0].offset))
        unit_name, scale = _pick_unit(max(tips, default=0.0) - root_off, _HAND_M)

    up, left_ax, source = _detect_axes(clip, hips, head, feet)
    forward = np.cross(left_ax, up)
    R = np.vstack([forward, left_ax, up])
    R.setflags(write=False)
    return SkeletonMap(
        hips=hips,
        head=head,
        right_hand=right,
        left_hand=left,
        right_digits=right_digits,
        left_digits=left_digits,
        hand_only=hand_only,
        unit_scale=scale,
        unit_name=unit_name,
        R_robot_bvh=R,
        up_axis=_axis_name(up),
        forward_axis=_axis_name(forward),
        axes_source=source,
    )


def check_drivable(clip: BvhClip, *, mirror: bool = False, skeleton: SkeletonMap | None = None) -> str | None:
    """Why ``clip`` cannot drive the robot, or None if it can.

    Driving needs a hips joint (hand poses are relative to it), the control
    hand's wrist (the right hand, or the left one with ``mirror=True``) and at
    least one valid motion frame.
    """
    sk = skeleton if skeleton is not None else map_skeleton(clip)
    root = clip.joints[0].name if clip.joints else "?"
    if sk.hips is None:
        kind = "a hand-only skeleton" if sk.hand_only else "no body skeleton"
        return (
            f"{clip.path}: no hips joint (root is {root!r}, {kind}); hand poses are taken relative "
            "to the hips, so this clip cannot drive the robot (looked for Hips, Hip, Pelvis)"
        )
    side: Side = "left" if mirror else "right"
    if sk.hand(side) is None:
        other = "right" if mirror else "left"
        hint = f"; it has a {other} hand: try mirror={not mirror}" if sk.hand(other) is not None else ""
        names = "LeftHand, Hand_L, LeftWrist" if mirror else "RightHand, Hand_R, RightWrist"
        return f"{clip.path}: no {side} hand (wrist) joint to drive the arm (looked for {names}){hint}"
    if clip.n_frames == 0:
        return f"{clip.path}: the clip has 0 motion frames (skeleton only)"
    if not np.any(clip.valid):
        return f"{clip.path}: none of the {clip.n_frames} motion frames is valid"
    return None
