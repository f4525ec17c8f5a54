"""The sample clip's timeline: one :class:`Segment` per strategy, in order, with its finger codes
and the right hand's offset keyframes (hip frame of :mod:`mocap_adapters.bvh_source`: x forward,
y left, z up, metres; roll/pitch/yaw in radians about hip-frame axes).

Read by ``recordings/make_sample_clip.py``, which turns it into BVH; the segment table is the
clip's score, kept apart from the skeleton posing so that either can be read on its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise
from typing import Literal

# segment amplitudes (m, rad)
# TS1a reaches TS1A_DX forward: past the Z1's own workspace from the home pose, so the
# whole body has to help (thesis Fig. 3.4) and the EE-only baseline meets the arm's
# singularity (Fig. 3.5).
TS1A_DX, TS1A_DZ, TS1A_DY, TS1A_DYAW = 0.22, 0.05, -0.06, 0.2
TS1B_DROLL, TS1B_DPITCH, TS1B_DYAW = 0.3, 0.25, -0.3
TS1C_DY, TS1C_DZ = 0.06, -0.05
TS2A_DZ, TS2A_DX = -0.05, 0.04
TS2B_DX = 0.20
TS3_DX, TS3_DZ = 0.04, 0.04
TS4_DX = 0.10

Offset = tuple[float, float, float, float, float, float]  # dx, dy, dz (m), droll, dpitch, dyaw (rad)
NO_OFFSET: Offset = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _o(
    dx: float = 0, dy: float = 0, dz: float = 0, roll: float = 0, pitch: float = 0, yaw: float = 0
) -> Offset:
    """An offset keyframe value: position (m) and hip-frame roll/pitch/yaw (rad)."""
    return (dx, dy, dz, roll, pitch, yaw)


@dataclass(frozen=True)
class Segment:
    """One row of the timeline.

    keys: (time in the segment s, offset from the segment's start pose); an
    implicit (0, zeros) key comes first, the last key is held to the end.
    """

    name: str
    duration_s: float
    left_code: str
    right_code: str
    keys: tuple[tuple[float, Offset], ...] = ()
    interp: Literal["smooth", "linear"] = "smooth"

    def __post_init__(self) -> None:
        for code in (self.left_code, self.right_code):
            if len(code) != 5 or set(code) - {"0", "1"}:
                raise ValueError(
                    f"segment {self.name}: finger code {code!r} must be 5 digits 0/1 (thumb..pinky)"
                )
        times = [0.0] + [k[0] for k in self.keys]
        if any(b <= a for a, b in pairwise(times)) or times[-1] > self.duration_s:
            raise ValueError(
                f"segment {self.name}: key times {times[1:]} must increase within 0..{self.duration_s} s"
            )
        if self.interp not in ("smooth", "linear"):
            raise ValueError(f"segment {self.name}: interp {self.interp!r} must be 'smooth' or 'linear'")


_TS3_KEYS = ((2.5, _o(TS3_DX, 0, TS3_DZ)), (5.0, NO_OFFSET))

# fmt: off
SEGMENTS: tuple[Segment, ...] = (
    Segment("TS0", 2.0, "00000", "00000"),
    Segment("TS1a", 6.0, "00000", "11111", (
        (1.5, _o(TS1A_DX, 0, TS1A_DZ)),
        (3.0, _o(TS1A_DX, TS1A_DY, TS1A_DZ, yaw=TS1A_DYAW)),
        (5.5, NO_OFFSET),
    )),
    Segment("TS1b", 5.0, "00000", "00111", (
        (1.0, _o(roll=TS1B_DROLL)),
        (2.0, _o(roll=TS1B_DROLL, pitch=TS1B_DPITCH)),
        (3.0, _o(roll=TS1B_DROLL, pitch=TS1B_DPITCH, yaw=TS1B_DYAW)),
        (4.5, NO_OFFSET),
    )),
    Segment("TS1c", 5.0, "00000", "01111", (
        (1.5, _o(dy=TS1C_DY)),
        (3.0, _o(dy=TS1C_DY, dz=TS1C_DZ)),
        (4.5, NO_OFFSET),
    )),
    Segment("TS0", 2.0, "00000", "00000"),
    Segment("TS2a", 5.0, "11111", "01111", (
        (1.25, _o(dz=TS2A_DZ)),
        (2.5, _o(TS2A_DX, 0, TS2A_DZ)),
        (4.25, NO_OFFSET),
    )),
    Segment("TS2b", 8.0, "11111", "00111", ((4.0, _o(TS2B_DX)),)),
    Segment("TS0", 2.0, "00000", "00000", ((1.5, _o(-TS2B_DX)),)),  # hand back while nothing is sent
    Segment("TS3a", 6.0, "01111", "00111", _TS3_KEYS),
    Segment("TS0", 2.0, "00000", "00000"),
    Segment("TS3b", 6.0, "00001", "00111", _TS3_KEYS),
    Segment("TS0", 2.0, "00000", "00000"),
    Segment("TS3c", 6.0, "00111", "00111", _TS3_KEYS),
    Segment("TS0", 2.0, "00000", "00000"),
    Segment("TS3d", 6.0, "00011", "00111", _TS3_KEYS),
    Segment("TS0", 2.0, "00000", "00000"),
    Segment("TS4", 10.0, "11111", "10110", ((2.0, _o(TS4_DX)), (8.0, _o(TS4_DX)), (10.0, NO_OFFSET))),
    Segment("TS5", 4.0, "11111", "11111"),
    Segment("TS0", 2.0, "00000", "00000"),
)
# fmt: on
