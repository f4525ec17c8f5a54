"""Signed per-digit flexion on the real Perception Neuron legacy hierarchy (issue 12).

Postures are the open/fist rotations measured on a real Axis Neuron recording
(``tests/pn_postures.py``), written on the hierarchy of a shared real file; the
decoder is the teleop's own (:class:`DigitDecoder` with its default thresholds).
"""

from __future__ import annotations

import numpy as np
import pytest
from pn_postures import PN_PART1, pn_clip, posture_row

from lta_control.teleop.hand_code import DigitDecoder
from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource, rotation_angle
from mocap_adapters.digit_flexion import default_references, is_pn_legacy
from mocap_adapters.frame_converter import FrameConverter
from mocap_adapters.skeleton import map_skeleton

DIGITS = ("thumb", "index", "middle", "ring", "pinky")


@pytest.fixture(scope="module")
def part1():
    return load_bvh(PN_PART1)


def _decode(flexion: np.ndarray) -> str:
    return "".join(str(b) for b in DigitDecoder().update(flexion))


def one_closed(d: int) -> str:
    return "".join("1" if k == d else "0" for k in range(5))


@pytest.mark.parametrize("digit", range(5), ids=DIGITS)
@pytest.mark.parametrize("side", ["left", "right"])
def test_each_digit_decodes_alone_with_the_defaults(part1, side: str, digit: int) -> None:
    """Only ``digit`` of ``side`` in its measured fist posture; the other hand in a fist too
    except that digit, so a digit read from the wrong joints or hand would show."""
    closed = one_closed(digit)
    other = "".join("1" if k != digit else "0" for k in range(5))
    left, right = (closed, other) if side == "left" else (other, closed)
    rows = [posture_row(part1, "00000", "00000"), posture_row(part1, left, right)]
    src = BvhReplaySource(pn_clip(np.array(rows)))
    assert src.references["left"].source == "Perception Neuron legacy defaults"
    for k, (lc, rc) in enumerate((("00000", "00000"), (left, right))):
        f = src.frame(k)
        assert _decode(f.left_flexion) == lc and _decode(f.right_flexion) == rc, (k, f.left_flexion)


def test_measured_open_and_fist_read_0_and_about_1_and_the_thumb_is_no_longer_inverted(part1) -> None:
    rows = np.array([posture_row(part1, "00000", "00000"), posture_row(part1, "11111", "11111")])
    clip = pn_clip(rows)
    src = BvhReplaySource(clip)
    for side in ("left", "right"):
        open_, fist = (getattr(src.frame(k), f"{side}_flexion") for k in (0, 1))
        assert np.all(np.abs(open_) < 0.1), open_
        assert np.all((fist > 0.9) & (fist < 1.2)), fist
    # the old measure (mean angle from the rest pose) read the open thumb as MORE closed
    names = [f"LeftHandThumb{k}" for k in (1, 2, 3)]
    old = [np.mean([rotation_angle(clip.local_rotations(j))[k] for j in names]) for k in (0, 1)]
    assert old[0] > old[1]


def test_operator_variation_still_decodes(part1) -> None:
    """Every Table 3.1 left/right code, each joint angle jittered by up to ±8° (another operator)."""
    rng = np.random.default_rng(3)
    codes = ["00000", "11111", "00111", "01111", "00001", "00011", "10110", "10000"]
    rows = [posture_row(part1, c, codes[-1 - i], jitter_deg=8.0, rng=rng) for i, c in enumerate(codes)]
    src = BvhReplaySource(pn_clip(np.array(rows)))
    for i, c in enumerate(codes):
        f = src.frame(i)
        assert _decode(f.left_flexion) == c and _decode(f.right_flexion) == codes[-1 - i]


def test_shared_part1_open_hand_decodes_open_and_its_curls_as_curls(part1) -> None:
    """The real recording: mostly open over frames 0-400 (manifest), ring + pinky curled
    around 500-650 and middle + ring around 780-880, read frame by frame by one decoder."""
    src = BvhReplaySource(part1)
    dec = DigitDecoder()
    codes = ["".join(map(str, dec.update(f.left_flexion))) for f in src]
    assert set(codes[:400]) == {"00000"}, sorted(set(codes[:400]))
    assert all(c[3] == c[4] == "1" and c[2] == "0" for c in codes[520:650])
    assert all(c[2] == c[3] == "1" and c[1] == "0" for c in codes[790:870])
    thumb = np.array([f.left_flexion[0] for f in src])[:400]
    assert np.percentile(thumb, 95) < 0.35  # the old measure read 0.6-1.0 rad: "closed"


def test_defaults_hold_only_for_the_legacy_skeleton() -> None:
    studio = load_bvh(PN_PART1.parent / "pn_axisstudio_PNS_skeleton_0frames.bvh")
    assert is_pn_legacy(load_bvh(PN_PART1)) and not is_pn_legacy(studio)
    refs = default_references(studio, map_skeleton(studio))
    assert refs["right"].source.startswith("rest pose")
    assert all(d.closed_rotvec is None for d in refs["right"].digits if d is not None)


def test_live_converter_reads_the_same_flexion(part1) -> None:
    rows = np.array([posture_row(part1, a, b) for a, b in (("00000", "11111"), ("01111", "00111"))])
    clip = pn_clip(rows)
    src, conv = BvhReplaySource(clip), FrameConverter(clip)
    for k in range(2):
        a, b = src.frame(k), conv.convert(clip.values[k], 0.0)
        np.testing.assert_allclose(a.left_flexion, b.left_flexion, atol=1e-9)
        np.testing.assert_allclose(a.right_flexion, b.right_flexion, atol=1e-9)
