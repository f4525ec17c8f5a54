"""Generate ``recordings/sample_all_strategies.bvh``: a synthetic operator for every strategy.

Usage::

    python recordings/make_sample_clip.py [--out recordings/sample_all_strategies.bvh]

A standing operator (Perception Neuron legacy skeleton of
:mod:`mocap_adapters.bvh_writer`, 50 Hz): hips still at 95 cm with a slight
sway, left arm relaxed in front, right hand in front of the body following the
segment table of :mod:`recordings.sample_clip_timeline`. The arms are posed by
an analytic 2-link IK (shoulder ball joint + elbow hinge about the forearm's
local Y, elbow swivelled towards ``ELBOW_HINT_*``) plus the wrist rotation that gives the commanded hand
orientation. When the right hand is out of reach the torso leans forward just
enough (spread over Spine..Spine3 by ``SPINE_LEAN_WEIGHTS``, the shoulders
protract by ``SHOULDER_PROTRACTION`` of it, the neck keeps the head upright).

Hand poses are commanded in the hip frame of :mod:`mocap_adapters.bvh_source`
(x forward, y left, z up, metres; rotations relative to the skeleton's T-pose,
where the right hand's fingers point along -y). Keyframe rotation offsets are
applied in hip-frame axes: ``R = Rz(dyaw) @ Ry(dpitch) @ Rx(droll) @ R_start``.
Offsets are relative to the hand pose at the start of their segment, so a
segment that does not come back (TS2b) moves every later segment forward too.

Finger codes are 5 digits thumb..pinky, 1 = closed. Each digit's joints 1..3
move between an open and a fist posture like those measured on a real Axis
Neuron operator (issue 12; ``FINGER_OPEN_YXZ_DEG`` / ``FINGER_FIST_YXZ_DEG``,
left hand, the right hand mirrored: Y and Z negated), the Euler angles blended
by a smoothstep over ``RAMP_S`` after each segment change. As on the real suit
the open thumb is far from the skeleton's rest pose (and its distal joint
straightens in a fist), and the index/ring/pinky joints 1 keep a constant splay,
so a decoder that measures the angle from the rest pose misreads this clip.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script from anywhere
from mocap_adapters.bvh_writer import (
    PN_LEGACY_JOINT_NAMES,
    PN_LEGACY_SKELETON,
    euler_yxz_deg,
    write_bvh,
)
from recordings.sample_clip_timeline import (  # noqa: F401 (TS2B_DX: read by tests)
    NO_OFFSET,
    SEGMENTS,
    TS2B_DX,
    Segment,
)

_REPO = Path(__file__).resolve().parents[1]

# ----------------------------------------------------------------- constants
FPS = 50
DEFAULT_OUT = _REPO / "recordings" / "sample_all_strategies.bvh"

HIPS_HEIGHT_CM = 95.0
HIPS_SWAY_CM = 1.0  # lateral (left/right) sway amplitude
HIPS_SWAY_PERIOD_S = 7.0
HIPS_YAW_SWAY_DEG = 1.5
HIPS_YAW_PERIOD_S = 11.0

#: Right hand at the start, hip frame (m) and its orientation: fingers forward,
#: palm down, rolled inward by RIGHT_HAND_ROLL_RAD.
RIGHT_HAND_HOME_M = (0.30, -0.20, 0.15)
RIGHT_HAND_ROLL_RAD = 0.4
LEFT_HAND_M = (0.22, 0.20, 0.10)
LEFT_HAND_ROLL_RAD = 0.4
ELBOW_HINT_RIGHT = (-0.2, -0.5, -1.0)  # hip frame: elbow points back, out and down
ELBOW_HINT_LEFT = (-0.2, 0.5, -1.0)
REACH_FRACTION = 0.95  # lean forward rather than stretch the arm beyond this
MAX_LEAN_RAD = np.deg2rad(45.0)
SPINE_LEAN_WEIGHTS = (0.4, 0.3, 0.2, 0.1)  # share of the lean taken by Spine, Spine1, Spine2, Spine3
SHOULDER_PROTRACTION = 0.5  # shoulders turn forward (about local Y) by this fraction of the lean

#: Left hand, per digit, joints 1..3: (Y, X, Z) degrees. Thumb, index and pinky as measured
#: (issue 12); middle and ring between them; a constant splay (Y) on joint 1 and slightly
#: different open angles per finger, as in the real recordings.
FINGER_OPEN_YXZ_DEG: dict[str, tuple[tuple[float, float, float], ...]] = {
    "Thumb": ((-52.3, 0.0, -34.6), (-13.4, 0.0, 9.8), (74.6, 0.0, 0.0)),
    "Index": ((-10.0, 0.0, 2.0), (0.0, 0.0, 4.0), (0.0, 0.0, 2.0)),
    "Middle": ((0.0, 0.0, 6.0), (0.0, 0.0, 4.0), (0.0, 0.0, 3.0)),
    "Ring": ((10.0, 0.0, 8.0), (0.0, 0.0, 5.0), (0.0, 0.0, 4.0)),
    "Pinky": ((18.0, 0.0, 10.0), (0.0, 0.0, 6.0), (0.0, 0.0, 4.0)),
}
FINGER_FIST_YXZ_DEG: dict[str, tuple[tuple[float, float, float], ...]] = {
    "Thumb": ((-35.7, 0.0, -31.4), (19.9, 0.0, 13.0), (47.3, 0.0, 0.0)),
    "Index": ((-10.0, 0.0, -63.0), (0.0, 0.0, -63.0), (0.0, 0.0, -60.0)),
    "Middle": ((0.0, 0.0, -78.0), (0.0, 0.0, -82.0), (0.0, 0.0, -75.0)),
    "Ring": ((10.0, 0.0, -95.0), (0.0, 0.0, -98.0), (0.0, 0.0, -90.0)),
    "Pinky": ((18.0, 0.0, -113.0), (0.0, 0.0, -110.0), (0.0, 0.0, -100.0)),
}
RAMP_S = 0.3

#: robot hip axes <- BVH hips-local axes for this skeleton (+Y up, faces +Z, left +X)
R_ROBOT_BVH = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
_DIGITS = ("Thumb", "Index", "Middle", "Ring", "Pinky")


@dataclass(frozen=True)
class SampleClip:
    """The generated motion and what was commanded (hip frame, metres / radians)."""

    t: np.ndarray  # (F,) s
    segment_starts: np.ndarray  # (S,) s
    right_position: np.ndarray  # (F, 3)
    right_rotation: np.ndarray  # (F, 3, 3)
    left_position: np.ndarray  # (F, 3)
    left_rotation: np.ndarray  # (F, 3, 3)
    right_closure: np.ndarray  # (F, 5) 0 = open posture .. 1 = fist posture, per digit
    left_closure: np.ndarray  # (F, 5)
    lean_rad: np.ndarray  # (F,) forward torso lean
    root_position_cm: np.ndarray  # (F, 3)
    rotations_yxz_deg: np.ndarray  # (F, 59, 3)


# ------------------------------------------------------------------ helpers
def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _rot(axis: str, angle: np.ndarray | float) -> np.ndarray:
    return Rotation.from_euler(axis, np.reshape(angle, (-1, 1))).as_matrix()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _segment_offsets(seg: Segment, tau: np.ndarray) -> np.ndarray:
    """(N, 6) offsets at times ``tau`` within the segment."""
    times = np.array([0.0] + [k[0] for k in seg.keys])
    vals = np.array([NO_OFFSET] + [k[1] for k in seg.keys], dtype=np.float64)
    out = np.repeat(vals[-1:], tau.size, axis=0)
    for a in range(len(times) - 1):
        m = (tau >= times[a]) & (tau < times[a + 1])
        x = (tau[m] - times[a]) / (times[a + 1] - times[a])
        s = _smoothstep(x) if seg.interp == "smooth" else x
        out[m] = vals[a] + s[:, None] * (vals[a + 1] - vals[a])
    return out


def _code_ramp(t: np.ndarray, starts: np.ndarray, codes: list[str]) -> np.ndarray:
    """(F, 5) in [0, 1]: 1 = closed, ramped over RAMP_S after each segment start."""
    c = np.array([[int(ch) for ch in code] for code in codes], dtype=np.float64)
    out = np.repeat(c[:1], t.size, axis=0)
    for k in range(1, len(codes)):
        out += _smoothstep((t - starts[k]) / RAMP_S)[:, None] * (c[k] - c[k - 1])
    return out


def _offset(name: str) -> np.ndarray:
    return np.array(PN_LEGACY_SKELETON[PN_LEGACY_JOINT_NAMES.index(name)].offset_cm)


def _shoulder(side: str, lean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (N, 3) of the ``side``Arm joint and world rotation of ``side``Shoulder, hips-local cm."""
    p = np.zeros((lean.size, 3))
    R = np.broadcast_to(np.eye(3), (lean.size, 3, 3))
    for name, weight in zip(("Spine", "Spine1", "Spine2", "Spine3"), SPINE_LEAN_WEIGHTS, strict=True):
        p = p + np.einsum("nab,b->na", R, _offset(name))
        R = R @ _rot("x", weight * lean)
    p = p + np.einsum("nab,b->na", R, _offset(f"{side}Shoulder"))
    R = R @ _rot("y", _protraction(side, lean))
    p = p + np.einsum("nab,b->na", R, _offset(f"{side}Arm"))
    return p, R


def _protraction(side: str, lean: np.ndarray) -> np.ndarray:
    """Local Y angle (rad) of the ``side``Shoulder joint that moves the shoulder forward."""
    return (1.0 if side == "Right" else -1.0) * SHOULDER_PROTRACTION * lean


def _reach(side: str) -> tuple[float, float]:
    return float(np.linalg.norm(_offset(f"{side}ForeArm"))), float(np.linalg.norm(_offset(f"{side}Hand")))


def _solve_lean(target_cm: np.ndarray) -> np.ndarray:
    """Smallest forward lean (rad) that brings the right hand target within REACH_FRACTION."""
    l1, l2 = _reach("Right")
    r_max = REACH_FRACTION * (l1 + l2)

    def dist(lean: np.ndarray) -> np.ndarray:
        return np.linalg.norm(target_cm - _shoulder("Right", lean)[0], axis=1)

    lo = np.zeros(len(target_cm))
    hi = np.full(len(target_cm), MAX_LEAN_RAD)
    need = dist(lo) > r_max
    if np.any(need & (dist(hi) > r_max)):
        raise ValueError("right hand target out of reach even at MAX_LEAN_RAD; reduce the offsets")
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        far = dist(mid) > r_max
        lo = np.where(far, mid, lo)
        hi = np.where(far, hi, mid)
    return np.where(need, hi, 0.0)


def _arm_ik(side: str, lean: np.ndarray, p_target: np.ndarray, R_target: np.ndarray, hint: np.ndarray):
    """Local rotations (N, 3, 3) of ``side``Arm, ``side``ForeArm, ``side``Hand, hips-local frame, cm."""
    l1, l2 = _reach(side)
    s, R_sh = _shoulder(side, lean)
    v = p_target - s
    d = np.linalg.norm(v, axis=1)
    if np.any(d >= l1 + l2) or np.any(d <= abs(l1 - l2)):
        raise ValueError(f"{side} hand target out of the arm's reach")
    u = v / d[:, None]
    a = (l1**2 - l2**2 + d**2) / (2.0 * d)
    r = np.sqrt(l1**2 - a**2)
    e = _unit(hint - np.sum(hint * u, axis=1, keepdims=True) * u)
    elbow = s + a[:, None] * u + r[:, None] * e
    b1 = (elbow - s) / l1
    b2 = (p_target - elbow) / l2
    cos_phi = np.clip(np.sum(b1 * b2, axis=1), -1.0, 1.0)
    phi = np.arccos(cos_phi)
    z_img = _unit(b2 - cos_phi[:, None] * b1)
    x_img = -b1 if side == "Right" else b1  # the bone runs along local -X (right) / +X (left)
    y_img = np.cross(z_img, x_img)
    R_arm_w = np.stack([x_img, y_img, z_img], axis=-1)
    R_elbow = _rot("y", phi if side == "Right" else -phi)
    R_fore_w = R_arm_w @ R_elbow
    return np.swapaxes(R_sh, 1, 2) @ R_arm_w, R_elbow, np.swapaxes(R_fore_w, 1, 2) @ R_target


# ---------------------------------------------------------------- the clip
def build_sample_clip(
    segments: tuple[Segment, ...] = SEGMENTS, right_jitter_m: np.ndarray | None = None
) -> SampleClip:
    """Compute the whole motion (deterministic, no I/O): the sample clip's timeline, or
    ``segments`` (an operator session, ``recordings/operator_sessions.py``) with
    ``right_jitter_m`` (F, 3) added to the right hand's hip-frame position (tremor, m)."""
    SEGMENTS = segments
    total = sum(s.duration_s for s in SEGMENTS)
    n = round(total * FPS) + 1
    t = np.arange(n) / FPS
    starts = np.cumsum([0.0] + [s.duration_s for s in SEGMENTS[:-1]])

    # right hand trajectory, segment by segment, offsets relative to the segment start pose
    p_right = np.zeros((n, 3))
    R_right = np.zeros((n, 3, 3))
    p0 = np.array(RIGHT_HAND_HOME_M)
    R0 = _rot("x", RIGHT_HAND_ROLL_RAD)[0] @ _rot("z", np.pi / 2)[0]
    for k, seg in enumerate(SEGMENTS):
        end = starts[k] + seg.duration_s
        m = (t >= starts[k] - 1e-9) & ((t < end - 1e-9) | (k == len(SEGMENTS) - 1))
        off = _segment_offsets(seg, t[m] - starts[k])
        p_right[m] = p0 + off[:, :3]
        R_right[m] = Rotation.from_euler("ZYX", off[:, [5, 4, 3]]).as_matrix() @ R0
        last = _segment_offsets(seg, np.array([seg.duration_s]))[0]
        p0 = p0 + last[:3]
        R0 = Rotation.from_euler("ZYX", last[[5, 4, 3]]).as_matrix() @ R0
    if right_jitter_m is not None:
        p_right = p_right + right_jitter_m
    p_left = np.repeat(np.array([LEFT_HAND_M]), n, axis=0)
    R_left = np.repeat(_rot("x", -LEFT_HAND_ROLL_RAD) @ _rot("z", -np.pi / 2), n, axis=0)

    # to hips-local BVH axes (cm)
    C = R_ROBOT_BVH

    def to_bvh(p: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return p @ C * 100.0, C.T @ R @ C

    pr, Rr = to_bvh(p_right, R_right)
    pl, Rl = to_bvh(p_left, R_left)
    lean = _solve_lean(pr)

    rot = np.zeros((n, len(PN_LEGACY_SKELETON), 3))

    def set_joint(name: str, R: np.ndarray) -> None:
        rot[:, PN_LEGACY_JOINT_NAMES.index(name)] = euler_yxz_deg(R)

    for name, weight in zip(("Spine", "Spine1", "Spine2", "Spine3"), SPINE_LEAN_WEIGHTS, strict=True):
        rot[:, PN_LEGACY_JOINT_NAMES.index(name), 1] = np.rad2deg(weight * lean)
    rot[:, PN_LEGACY_JOINT_NAMES.index("Neck"), 1] = -np.rad2deg(lean)  # head stays upright
    for side in ("Right", "Left"):
        rot[:, PN_LEGACY_JOINT_NAMES.index(f"{side}Shoulder"), 0] = np.rad2deg(_protraction(side, lean))
    for side, p, R, hint in (("Right", pr, Rr, ELBOW_HINT_RIGHT), ("Left", pl, Rl, ELBOW_HINT_LEFT)):
        arm, fore, hand = _arm_ik(side, lean, p, R, C.T @ np.array(hint))
        set_joint(f"{side}Arm", arm)
        set_joint(f"{side}ForeArm", fore)
        set_joint(f"{side}Hand", hand)

    # fingers
    flex = {}
    codes_by_side = {"Right": [s.right_code for s in SEGMENTS], "Left": [s.left_code for s in SEGMENTS]}
    for side, codes in codes_by_side.items():
        closure = _code_ramp(t, starts, codes)
        flex[side] = closure
        mirror = np.array([-1.0, 1.0, -1.0]) if side == "Right" else np.ones(3)  # Y, X, Z
        for d, digit in enumerate(_DIGITS):
            for k in (1, 2, 3):
                j = PN_LEGACY_JOINT_NAMES.index(f"{side}Hand{digit}{k}")
                a = np.array(FINGER_OPEN_YXZ_DEG[digit][k - 1]) * mirror
                b = np.array(FINGER_FIST_YXZ_DEG[digit][k - 1]) * mirror
                rot[:, j] = a + closure[:, d, None] * (b - a)

    # hips: still, with a slight sway
    root = np.zeros((n, 3))
    root[:, 0] = HIPS_SWAY_CM * np.sin(2 * np.pi * t / HIPS_SWAY_PERIOD_S)
    root[:, 1] = HIPS_HEIGHT_CM
    rot[:, 0, 0] = HIPS_YAW_SWAY_DEG * np.sin(2 * np.pi * t / HIPS_YAW_PERIOD_S)

    return SampleClip(
        t=t,
        segment_starts=starts,
        right_position=p_right,
        right_rotation=R_right,
        left_position=p_left,
        left_rotation=R_left,
        right_closure=flex["Right"],
        left_closure=flex["Left"],
        lean_rad=lean,
        root_position_cm=root,
        rotations_yxz_deg=rot,
    )


def write_sample_clip(
    path: str | Path = DEFAULT_OUT,
    segments: tuple[Segment, ...] = SEGMENTS,
    right_jitter_m: np.ndarray | None = None,
) -> tuple[SampleClip, int]:
    """Build the clip (see :func:`build_sample_clip`) and write it to ``path``; returns the
    clip and the file size in bytes."""
    clip = build_sample_clip(segments, right_jitter_m)
    size = write_bvh(
        path,
        frame_time=1.0 / FPS,
        root_position_cm=clip.root_position_cm,
        rotations_yxz_deg=clip.rotations_yxz_deg,
    )
    return clip, size


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output BVH (default: %(default)s)")
    args = parser.parse_args(argv)
    clip, size = write_sample_clip(args.out)
    print(
        f"wrote {args.out}: {clip.t.size} frames at {FPS} Hz ({clip.t[-1]:.1f} s), {size / 1e6:.2f} MB, "
        f"max torso lean {np.rad2deg(clip.lean_rad.max()):.1f} deg"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
