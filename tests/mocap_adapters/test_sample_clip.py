"""The generated sample clip (``recordings/make_sample_clip.py``): it round-trips the commanded
hand poses, its finger codes decode, its thumbs move like the real suit's, and the committed
``recordings/sample_all_strategies.bvh`` is up to date.
"""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest
from bvh_test_helpers import REPO, SAMPLE

from mocap_adapters.bvh import load_bvh
from mocap_adapters.bvh_source import BvhReplaySource, rotation_angle
from mocap_adapters.skeleton import check_drivable


def _load_generator():
    path = REPO / "recordings" / "make_sample_clip.py"
    spec = importlib.util.spec_from_file_location("make_sample_clip", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------- sample clip
@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory):
    gen = _load_generator()
    path = tmp_path_factory.mktemp("sample") / "sample.bvh"
    clip, size = gen.write_sample_clip(path)
    return gen, clip, size, BvhReplaySource(path)


def test_sample_clip_round_trips_the_commanded_hand_pose(generated) -> None:
    gen, clip, size, src = generated
    assert size < 4_000_000
    assert src.frames == clip.t.size == 4151 and src.duration == pytest.approx(83.0)
    assert check_drivable(src.clip) is None and src.frame_time == pytest.approx(0.02)
    frames = list(src)
    for side in ("right", "left"):
        p = np.array([getattr(f, f"{side}_hand").position for f in frames])
        R = np.array([getattr(f, f"{side}_hand").rotation for f in frames])
        p_cmd, R_cmd = getattr(clip, f"{side}_position"), getattr(clip, f"{side}_rotation")
        assert np.linalg.norm(p - p_cmd, axis=1).max() < 0.002
        assert np.rad2deg(rotation_angle(np.swapaxes(R, 1, 2) @ R_cmd)).max() < 1.0
    # the timeline really moves the hand: TS2b pushes it 0.20 m forward
    starts = dict(zip([s.name for s in gen.SEGMENTS], clip.segment_starts, strict=True))
    before = src.frame_at(starts["TS2b"]).right_hand.position
    after = src.frame_at(starts["TS2b"] + 6.0).right_hand.position
    np.testing.assert_allclose(after - before, [gen.TS2B_DX, 0.0, 0.0], atol=0.002)
    np.testing.assert_allclose(clip.right_position[0], gen.RIGHT_HAND_HOME_M)
    assert np.rad2deg(rotation_angle(np.array([f.head_rotation for f in frames]))).max() < 0.5


def test_sample_clip_finger_codes_decode_mid_segment(generated) -> None:
    gen, clip, _, src = generated
    for seg, start in zip(gen.SEGMENTS, clip.segment_starts, strict=True):
        f = src.frame_at(start + seg.duration_s / 2)
        for code, flex in ((seg.right_code, f.right_flexion), (seg.left_code, f.left_flexion)):
            closed = np.array([c == "1" for c in code])
            assert np.all(flex[closed] > 0.8), (seg.name, code, flex)
            assert np.all(flex[~closed] < 0.2), (seg.name, code, flex)


def test_sample_clip_thumb_is_far_from_the_rest_pose_like_the_real_suit(generated) -> None:
    """The clip's fingers move like the measured ones, not away from the rest pose: the
    rest-pose angle of the left thumb is larger open (TS0) than closed (TS2a)."""
    gen, clip, _, src = generated
    starts = dict(zip([s.name for s in gen.SEGMENTS], clip.segment_starts, strict=True))
    k_open, k_fist = (round((starts[n] + 1.0) / src.frame_time) for n in ("TS1a", "TS2a"))
    names = [f"LeftHandThumb{k}" for k in (1, 2, 3)]
    rest = [rotation_angle(src.clip.local_rotations(j)) for j in names]
    angle = [np.mean([a[k] for a in rest]) for k in (k_open, k_fist)]
    assert angle[0] > angle[1] > 0.5


def test_committed_sample_clip_is_up_to_date(generated) -> None:
    _, _, _, src = generated
    committed = load_bvh(SAMPLE)
    assert committed.values.shape == src.clip.values.shape, "run: python recordings/make_sample_clip.py"
    assert np.abs(committed.values - src.clip.values).max() <= 0.011, (
        "run: python recordings/make_sample_clip.py"
    )
