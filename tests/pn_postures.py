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


def operator(thumb_reach: float = 1.0, finger_reach: float = 1.0, offset_deg: float = 0.0, seed: int = 0):
    """(open, fist) postures of a synthetic operator: the measured ones, the fist reached only
    ``thumb_reach`` / ``finger_reach`` of the way, every angle shifted by up to ``offset_deg``."""
    rng = np.random.default_rng(seed)
    open_, fist = {}, {}
    for d in DIGIT_NAMES:
        o, f = np.array(OPEN[d], dtype=float), np.array(FIST[d], dtype=float)
        reach = thumb_reach if d == "Thumb" else finger_reach
        shift = rng.uniform(-offset_deg, offset_deg, o.shape) * (o != 0)
        open_[d], fist[d] = o + shift, o + reach * (f - o) + shift
    return open_, fist


def session_rows(
    template: BvhClip,
    segments: list[tuple[str, str, float]],
    postures=None,
    fps: float = 125.0,
    ramp_s: float = 0.12,
    noise_deg: float = 0.5,
    seed: int = 0,
) -> np.ndarray:
    """Rows of an operator holding each (left code, right code, seconds) in turn, each digit
    moving between its open and fist posture over ``ramp_s`` (linear in the angles), with
    per-frame noise; arms at rest, hips at 93 cm."""
    open_, fist = postures if postures is not None else (OPEN, FIST)
    rng = np.random.default_rng(seed)
    target = {"Left": [], "Right": []}
    for left, right, dur in segments:
        n = round(dur * fps)
        for side, c in (("Left", left), ("Right", right)):
            target[side] += [[float(b) for b in c]] * n
    rows = np.zeros((len(target["Left"]), template.n_channels))
    rows[:, 1] = 93.0
    k = max(1, round(ramp_s * fps))
    kernel = np.ones(k) / k
    for side in ("Left", "Right"):
        code = np.array(target[side])  # (F, 5) 0/1
        pad = np.vstack([np.repeat(code[:1], k - 1, axis=0), code])
        closure = np.stack([np.convolve(pad[:, d], kernel, mode="valid") for d in range(5)], 1)
        for d, digit in enumerate(DIGIT_NAMES):
            o, f = np.array(open_[digit]), np.array(fist[digit])
            for i in range(len(rows)):
                pose = o + closure[i, d] * (f - o) + rng.normal(0.0, noise_deg, o.shape) * (o != 0)
                set_digit(rows[i], template, side, digit, pose)
    return rows
