"""The one frame type every mocap source yields (BVH replay, live suit, virtual hands).

Robot convention throughout: x forward, y left, z up, metres, radians.
Hand poses are expressed in the operator's *hip* frame (origin at the hips joint,
axes turned with the pelvis' heading so that x points where the operator faces).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Digit order used everywhere: thumb, index, middle, ring, pinky.
DIGITS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")


@dataclass(frozen=True)
class HandPose:
    """A hand (wrist) pose in the hip frame.

    Attributes:
        position: (3,) metres, hip frame.
        rotation: (3, 3) rotation matrix hip-frame <- hand-frame. The hand frame
            is x along the fingers (wrist -> middle knuckle), z out of the back of
            the hand for the right hand (palm normal points -z), y completing.
    """

    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class OperatorFrame:
    """One sample of operator input.

    Attributes:
        t: seconds since the start of the source.
        right_hand, left_hand: hand poses in the hip frame, or None if the
            source has no such hand (or no hips to refer it to).
        head_rotation: (3, 3) hip-frame <- head-frame rotation, or None.
        right_flexion, left_flexion: (5,) mean flexion angle per digit in
            radians (thumb..pinky), 0 = straight as in the skeleton's rest
            pose, or None when the source has no finger data ("unknown").
        valid: False when the source flagged the sample as malformed; the
            consumer must treat it as missing (hold / TS0 after a timeout).
    """

    t: float
    right_hand: HandPose | None
    left_hand: HandPose | None
    head_rotation: np.ndarray | None = None
    right_flexion: np.ndarray | None = None
    left_flexion: np.ndarray | None = None
    valid: bool = True
