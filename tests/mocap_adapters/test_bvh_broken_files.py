"""Broken BVH files: truncated headers, bad channel lists and garbage raise with path and
line; bad or missing motion lines are counted and skipped, on a small hand-written file with
the quirks of real ones (``bvh_test_helpers.mini_bvh``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bvh_test_helpers import PN_LEGACY, assert_same_frames, mini_bvh, mini_row

from mocap_adapters.bvh import BvhError, load_bvh
from mocap_adapters.bvh_source import BvhReplaySource, rotation_angle
from mocap_adapters.skeleton import check_drivable


def _line_of(text: str, needle: str) -> int:
    return next(i for i, ln in enumerate(text.split("\n"), start=1) if needle in ln)


def test_mini_file_with_all_quirks_parses(tmp_path: Path) -> None:
    text = mini_bvh().replace("\n", "\r\n")
    path = tmp_path / "quirks.bvh"
    path.write_bytes(text.encode())
    clip = load_bvh(path)
    assert (clip.n_frames, clip.n_channels, len(clip.joints)) == (5, 27, 8)
    src = BvhReplaySource(clip)
    assert check_drivable(clip) is None and src.skeleton.unit_name == "cm"
    f = src.frame(0)
    np.testing.assert_allclose(f.right_hand.position, [0.0, -0.7, 0.45], atol=1e-12)  # T-pose, metres
    np.testing.assert_allclose(f.right_hand.rotation, np.eye(3), atol=1e-12)  # identity at rest


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_truncated_header_raises_with_path_and_line(tmp_path: Path) -> None:
    text = "\n".join(mini_bvh().split("\n")[:20]) + "\n"
    path = _write(tmp_path, "truncated.bvh", text)
    with pytest.raises(BvhError) as e:
        load_bvh(path)
    assert str(e.value).startswith(f"{path}:20: ") and "end of file" in str(e.value)
    pn_head = "\n".join(PN_LEGACY.read_text().split("\n")[:100])
    path2 = _write(tmp_path, "pn_truncated.bvh", pn_head)
    with pytest.raises(BvhError, match=r"^" + str(path2).replace("\\", "\\\\") + r":100: "):
        load_bvh(path2)


def test_bad_channels_count_raises_with_path_and_line(tmp_path: Path) -> None:
    good = mini_bvh()
    text = good.replace(
        "CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT RightHand",
        "CHANNELS 3 Zrotation Xrotation\n    JOINT RightHand",
    )
    line = _line_of(good, "JOINT RightHand") - 1
    path = _write(tmp_path, "channels.bvh", text)
    with pytest.raises(BvhError) as e:
        load_bvh(path)
    assert str(e.value).startswith(f"{path}:{line}: ") and "declares 3 channels but lists 2" in str(e.value)
    text = good.replace(
        "CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation Wrotation", 1
    )
    path = _write(tmp_path, "channel_name.bvh", text)
    with pytest.raises(BvhError, match="unknown channel 'Wrotation'; valid: Xposition"):
        load_bvh(path)


@pytest.mark.parametrize(
    "garbage",
    ["hello world\nthis is not a bvh\n", "\n\n{ JOINT x }\n", "", "\x00\x01\x02binary"],
    ids=["text", "braces", "empty", "binary"],
)
def test_garbage_raises(tmp_path: Path, garbage: str) -> None:
    path = _write(tmp_path, "garbage.bvh", garbage)
    with pytest.raises(BvhError) as e:
        load_bvh(path)
    assert str(e.value).startswith(f"{path}:")
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize(
    "bad",
    ["missing", "text", "nan", "inf", "extra"],
    ids=["missing", "non-numeric", "nan", "inf", "extra-value"],
)
def test_bad_motion_line_is_counted_and_skipped(tmp_path: Path, bad: str) -> None:
    rows = [mini_row(k) for k in range(5)]
    vals = rows[2].split()
    if bad == "missing":
        vals = vals[:-1]
    elif bad == "extra":
        vals = [*vals, "1.0"]
    else:
        vals[10] = {"text": "abc", "nan": "nan", "inf": "inf"}[bad]
    rows[2] = " ".join(vals)
    text = mini_bvh(rows)
    path = _write(tmp_path, "bad_line.bvh", text)
    clip = load_bvh(path)
    bad_line = _line_of(text, "Frame Time") + 3
    assert clip.invalid_lines == (bad_line,)
    assert clip.n_frames == 5 and clip.valid.tolist() == [True, True, False, True, True]
    assert np.isnan(clip.values[2]).all() and np.isfinite(clip.values[[0, 1, 3, 4]]).all()
    src = BvhReplaySource(clip)
    dt = clip.frame_time
    assert src.frame(1).valid and not src.frame(2).valid and src.frame(3).valid
    assert (
        not src.frame_at(1.5 * dt).valid and not src.frame_at(2.5 * dt).valid and src.frame_at(0.5 * dt).valid
    )
    # the invalid frame is bridged by its valid neighbours: right hand angle 10 deg/frame
    times = np.arange(0.0, 4.0, 0.125) * dt  # across the gap: the slow path of frames_at
    assert_same_frames(src.frames_at(times), [src.frame_at(t) for t in times])
    f2 = src.frame(2)
    assert np.isfinite(f2.right_hand.position).all()
    assert rotation_angle(f2.right_hand.rotation) == pytest.approx(np.deg2rad(20.0), abs=1e-9)


def test_all_motion_lines_invalid_raises(tmp_path: Path) -> None:
    text = mini_bvh(["1 2 3"] * 3)
    path = _write(tmp_path, "all_bad.bvh", text)
    with pytest.raises(BvhError) as e:
        load_bvh(path)
    assert str(e.value).startswith(f"{path}:{_line_of(text, 'Frame Time') + 1}: ") and "all 3" in str(e.value)


def test_missing_frames_are_recorded(tmp_path: Path) -> None:
    path = _write(tmp_path, "short.bvh", mini_bvh(declared=8))
    clip = load_bvh(path)
    assert (clip.n_frames, clip.declared_frames, clip.missing_frames) == (5, 8, 3)
    path = _write(tmp_path, "long.bvh", mini_bvh(declared=3))
    clip = load_bvh(path)
    assert (clip.n_frames, clip.extra_lines) == (3, 2)
