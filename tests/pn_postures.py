"""Operator hand postures on the real Perception Neuron legacy hierarchy, for tests.

The rotations are the ones measured on a real Axis Neuron recording and quoted in
issue 12 (left hand; the right hand is the mirror image, Y and Z change sign).
Rows are written on the HIERARCHY of a shared real recording, so the joint order,
channel layout and offsets are the suit's own.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mocap_adapters.bvh import BvhClip, parse_bvh

MOCAP = Path(__file__).resolve().parents[2] / "shared" / "mocap"
PN_PART1 = MOCAP / "pn_axisneuron_leftarm_fingers_part1_f0000-1099.bvh"

#: (Y, X, Z) degrees per joint 1..3, left hand, as measured (issue 12).
OPEN = {
    "Thumb": ((-52.3, 0, -34.6), (-13.4, 0, 9.8), (74.6, 0, 0)),
    **{d: ((0, 0, 4.0),) * 3 for d in ("Index", "Middle", "Ring", "Pinky")},
}
FIST = {
    "Thumb": ((-35.7, 0, -31.4), (19.9, 0, 13.0), (47.3, 0, 0)),
    "Index": ((0, 0, -63.0),) * 3,
    "Middle": ((0, 0, -85.0),) * 3,
    "Ring": ((0, 0, -100.0),) * 3,
    "Pinky": ((0, 0, -113.0),) * 3,
}
DIGIT_NAMES = ("Thumb", "Index", "Middle", "Ring", "Pinky")


def hierarchy_text(path: Path = PN_PART1) -> str:
    """The file's text up to (not including) its MOTION section."""
    text = path.read_text()
    return text[: text.index("MOTION")]


def pn_clip(rows: np.ndarray, frame_time: float = 0.008, path: Path = PN_PART1) -> BvhClip:
    """A clip of ``rows`` (F, channels) on the hierarchy of ``path``."""
    body = "\n".join(" ".join(f"{v:.4f}" for v in r) for r in rows)
    text = f"{hierarchy_text(path)}MOTION\nFrames: {len(rows)}\nFrame Time: {frame_time}\n{body}\n"
    return parse_bvh(text, f"<synthesised on {path.name}>")


def set_digit(row: np.ndarray, clip: BvhClip, side: str, digit: str, yxz_deg) -> None:
    """Write one digit's joint 1..3 rotations (left-hand YXZ degrees; mirrored for the right)."""
    sign = np.array([1.0, 1.0, 1.0]) if side == "Left" else np.array([-1.0, 1.0, -1.0])
    for k, angles in enumerate(yxz_deg, start=1):
        j = clip.joints[clip.index(f"{side}Hand{digit}{k}")]
        values = dict(zip("YXZ", np.asarray(angles, dtype=float) * sign, strict=True))
        for c, ch in enumerate(j.channels):
            if ch.endswith("rotation"):
                row[j.first_channel + c] = values[ch[0]]


def posture_row(template: BvhClip, left: str, right: str, jitter_deg: float = 0.0, rng=None) -> np.ndarray:
    """One row with the hips at 93 cm, both arms at rest and each digit open (0) or in the fist
    (1) posture of the codes ``left`` / ``right`` (thumb..pinky), plus uniform ``jitter_deg``."""
    row = np.zeros(template.n_channels)
    row[1] = 93.0
    for side, c in (("Left", left), ("Right", right)):
        for digit, bit in zip(DIGIT_NAMES, c, strict=True):
            pose = np.array(FIST[digit] if bit == "1" else OPEN[digit], dtype=float)
            if jitter_deg and rng is not None:
                pose = pose + rng.uniform(-jitter_deg, jitter_deg, pose.shape) * (pose != 0)
            set_digit(row, template, side, digit, pose)
    return row
