"""Shared by the BVH tests (``test_bvh*.py``, ``test_sample_clip.py``): where the real
recordings and the sample clip are, a small hand-written body BVH, and frame-by-frame equality.

The real recordings live in the read-only shared folder next to the repo
(``../shared/mocap``); they are read in place, never copied.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
MOCAP = REPO.parent / "shared" / "mocap"
PN_LEGACY = MOCAP / "pn_axisneuron_leftarm_fingers_part1_f0000-1099.bvh"
PN_DISPLACEMENT = MOCAP / "pn_axisneuron_fullbody_displacement_2frames_axis-streamer.bvh"
AXIS_STUDIO = MOCAP / "pn_axisstudio_PNS_skeleton_0frames.bvh"
AXIS_STUDIO_THUMB_OPEN = MOCAP / "pn_axisstudio_PNS_thumb_open_skeleton_0frames.bvh"
MIXAMO = MOCAP / "mixamo_rig_fingers_freebvh.bvh"
MANIPNET = MOCAP / "manipnet_teapot3_rightHand.bvh"
BANDAI = MOCAP / "bandainamco_dataset-1_bye_normal_001.bvh"
MOCAPBANK = MOCAP / "mocapbank_test_nofingers.bvh"
SAMPLE = REPO / "recordings" / "sample_all_strategies.bvh"


def assert_same_frames(a: list, b: list) -> None:
    assert len(a) == len(b)
    for fa, fb in zip(a, b, strict=True):
        assert fa.t == fb.t and fa.valid == fb.valid
        for attr in ("right_flexion", "left_flexion", "head_rotation"):
            x, y = getattr(fa, attr), getattr(fb, attr)
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_allclose(x, y, atol=1e-12, equal_nan=True)
        for attr in ("right_hand", "left_hand"):
            x, y = getattr(fa, attr), getattr(fb, attr)
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_allclose(x.position, y.position, atol=1e-12)
                np.testing.assert_allclose(x.rotation, y.rotation, atol=1e-12)


def mini_bvh(frames: list[str] | None = None, declared: int | None = None) -> str:
    """A small body BVH with quirks of real files: blank line after MOTION, tabs, trailing spaces."""
    rows = frames if frames is not None else [mini_row(k) for k in range(5)]
    lines = [
        "HIERARCHY",
        "ROOT Hips",
        "{",
        "  OFFSET 0 90 0",
        "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
        "  JOINT Head",
        "  {",
        "    OFFSET 0 60 0",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    End Site",
        "    {",
        "      OFFSET 0 15 0",
        "    }",
        "  }",
        "  JOINT RightArm",
        "  {",
        "    OFFSET -20 45 0",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    JOINT RightHand",
        "    {",
        "      OFFSET -50 0 0",
        "      CHANNELS 3 Zrotation Xrotation Yrotation",
        "      End Site",
        "      {",
        "        OFFSET -10 0 0",
        "      }",
        "    }",
        "  }",
        "  JOINT LeftArm",
        "  {",
        "    OFFSET 20 45 0",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    JOINT LeftHand",
        "    {",
        "      OFFSET 50 0 0",
        "      CHANNELS 3 Zrotation Xrotation Yrotation",
        "      End Site",
        "      {",
        "        OFFSET 10 0 0",
        "      }",
        "    }",
        "  }",
        "  JOINT LeftUpLeg",
        "  {",
        "    OFFSET 10 0 0",
        "    CHANNELS 3 Zrotation Xrotation Yrotation",
        "    JOINT LeftFoot",
        "    {",
        "      OFFSET 0 -85 0",
        "      CHANNELS 3 Zrotation Xrotation Yrotation",
        "    }",
        "  }",
        "}",
        "MOTION",
        "",
        f"Frames:\t{len(rows) if declared is None else declared}",
        "Frame Time:\t0.01",
    ]
    return "\n".join(lines + [r + " " for r in rows]) + "\n"


def mini_row(k: int) -> str:
    # Hips (6), Head, RightArm (Zrotation 10 deg per frame), RightHand, LeftArm, LeftHand, LeftUpLeg, LeftFoot
    vals = [0.0, 90.0, 0.0, 0.0, 0.0, 0.0] + [0.0] * 3 + [10.0 * k, 0.0, 0.0] + [0.0] * 15
    return " ".join(f"{v:g}" for v in vals)
