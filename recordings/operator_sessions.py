"""Random operator sessions: Table 3.1 gestures in any order, as a real operator runs them.

A session is a timeline of :class:`~recordings.sample_clip_timeline.Segment` rows, like the
sample clip's, drawn from a seeded generator: gestures in random order, each held for a
random time, TS0 pauses between some of them, the right hand translated and turned within
the ranges of :data:`HAND_RANGES` (the hand does not come back between gestures, so each
strategy starts from the pose the last one left: "drift"), and a tremor on the hand
(``TREMOR_M`` at 6-10 Hz). :func:`write_session` turns it into a BVH file of the same
Axis Neuron skeleton and finger postures as the sample clip (``make_sample_clip.py``), which
``lta-console replay`` and ``bench/session_fuzz.py`` drive. Hip frame: x forward, y left,
z up; metres, radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recordings.make_sample_clip import FPS, write_sample_clip
from recordings.sample_clip_timeline import SEGMENTS, Offset, Segment

#: finger codes (left, right) of each gesture, as the sample clip makes them
CODES: dict[str, tuple[str, str]] = {s.name: (s.left_code, s.right_code) for s in SEGMENTS}
GESTURES = ("TS1a", "TS1b", "TS1c", "TS2a", "TS2b", "TS3a", "TS3b", "TS3c", "TS3d", "TS4", "TS5")

#: per gesture: (low, high) of (dx, dy, dz) m and (droll, dpitch, dyaw) rad of the hand's
#: motion while it is held; a real hand also turns a little when it translates.
HAND_RANGES: dict[str, tuple[tuple[float, float], ...]] = {
    "TS1a": ((-0.06, 0.15), (-0.08, 0.08), (-0.06, 0.06), (-0.2, 0.2), (-0.2, 0.2), (-0.25, 0.25)),
    "TS1b": ((-0.01, 0.01), (-0.01, 0.01), (-0.01, 0.01), (-0.3, 0.3), (-0.25, 0.25), (-0.3, 0.3)),
    "TS1c": ((-0.06, 0.1), (-0.08, 0.08), (-0.06, 0.06), (-0.08, 0.08), (-0.08, 0.08), (-0.1, 0.1)),
    "TS2a": ((-0.04, 0.04), (-0.03, 0.03), (-0.06, 0.04), (-0.1, 0.1), (-0.12, 0.12), (-0.1, 0.1)),
    "TS2b": ((-0.1, 0.2), (-0.05, 0.05), (-0.04, 0.02), (-0.1, 0.1), (-0.1, 0.1), (-0.1, 0.1)),
    "TS3a": ((-0.04, 0.04), (-0.03, 0.03), (0.0, 0.05), (-0.05, 0.05), (-0.05, 0.05), (-0.05, 0.05)),
    "TS4": ((-0.03, 0.12), (-0.05, 0.05), (-0.02, 0.02), (-0.05, 0.05), (-0.05, 0.05), (-0.2, 0.2)),
    "TS5": ((-0.01, 0.01), (-0.01, 0.01), (-0.01, 0.01), (-0.03, 0.03), (-0.03, 0.03), (-0.03, 0.03)),
}
for _k in ("TS3b", "TS3c", "TS3d"):
    HAND_RANGES[_k] = HAND_RANGES["TS3a"]
TREMOR_M = 0.002  # hand tremor amplitude, m


@dataclass(frozen=True)
class SessionConfig:
    """How sessions are drawn: gestures per session, hold times (s) per gesture, TS0 pauses."""

    gestures: tuple[int, int] = (4, 7)
    hold_s: tuple[float, float] = (2.0, 6.0)
    ts3_hold_s: tuple[float, float] = (5.0, 8.0)  # long enough for a shift and a lift
    ts5_hold_s: tuple[float, float] = (5.0, 7.0)  # long enough to get home
    pause_probability: float = 0.5  # a TS0 pause before a gesture
    pause_s: tuple[float, float] = (0.5, 2.5)
    lead_in_s: float = 1.5  # TS0 at the start
    tail_s: float = 2.0  # TS0 at the end


def _offset(rng: np.random.Generator, name: str, scale: float = 1.0) -> Offset:
    lo_hi = HAND_RANGES[name]
    v = [scale * rng.uniform(lo, hi) for lo, hi in lo_hi]
    return (v[0], v[1], v[2], v[3], v[4], v[5])


def _o6(v: np.ndarray) -> Offset:
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]), float(v[4]), float(v[5]))


def random_session(seed: int, config: SessionConfig | None = None) -> tuple[Segment, ...]:
    """The session drawn with ``seed``: a TS0 lead-in, then gestures (none twice in a row),
    some after a TS0 pause, then a TS0 tail. Deterministic in ``seed``."""
    cfg = config or SessionConfig()
    rng = np.random.default_rng(seed)
    rows = [Segment("TS0", cfg.lead_in_s, *CODES["TS0"])]
    last = "TS0"
    away = np.zeros(6)  # the hand's offset from where the session began (offsets accumulate)
    for _ in range(int(rng.integers(cfg.gestures[0], cfg.gestures[1] + 1))):
        name = str(rng.choice([g for g in GESTURES if g != last]))
        if rng.random() < cfg.pause_probability:
            # while nothing is sent the hand drifts most of the way back, not all of it
            d = float(rng.uniform(*cfg.pause_s))
            back = -0.8 * away + np.array(_offset(rng, "TS5", 2.0))
            rows.append(Segment("TS0", round(d, 2), *CODES["TS0"], ((round(0.8 * d, 2), _o6(back)),)))
            away = away + back
        span = cfg.ts3_hold_s if name.startswith("TS3") else cfg.ts5_hold_s if name == "TS5" else cfg.hold_s
        d = round(float(rng.uniform(*span)), 2)
        # the hand moves after the strategy has started (TS3: after its shift), then holds
        t_move = round(float(rng.uniform(0.3, 0.5)) * d, 2)
        move = _offset(rng, name)
        rows.append(Segment(name, d, *CODES[name], ((t_move, move),)))
        away = away + np.array(move)
        last = name
    rows.append(Segment("TS0", cfg.tail_s, *CODES["TS0"]))
    return tuple(rows)


def tremor(seed: int, frames: int) -> np.ndarray:
    """(frames, 3) hand tremor, m: a sum of two sines per axis at 6-10 Hz, random phases."""
    rng = np.random.default_rng(seed + 7919)
    t = np.arange(frames)[:, None] / FPS
    out = np.zeros((frames, 3))
    for _ in range(2):
        f = rng.uniform(6.0, 10.0, size=3)
        ph = rng.uniform(0.0, 2 * np.pi, size=3)
        out += 0.5 * TREMOR_M * np.sin(2 * np.pi * f * t + ph)
    return out


def session_frames(segments: tuple[Segment, ...]) -> int:
    """Frames of the BVH a timeline makes (as ``make_sample_clip`` counts them)."""
    return round(sum(s.duration_s for s in segments) * FPS) + 1


def write_session(path: str | Path, seed: int, config: SessionConfig | None = None) -> tuple[Segment, ...]:
    """Draw session ``seed`` and write it as a BVH file at ``path``; returns its timeline."""
    segments = random_session(seed, config)
    write_sample_clip(path, segments, tremor(seed, session_frames(segments)))
    return segments


def describe(segments: tuple[Segment, ...]) -> str:
    """One line per session: "TS2a 3.1s, TS0 1.2s, ..." (what a failing session did)."""
    return ", ".join(f"{s.name} {s.duration_s:.1f}s" for s in segments)
