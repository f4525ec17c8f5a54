"""BVH parsing, skeleton mapping, replay and the generated sample clip, on real files.

The real recordings live in the read-only shared folder next to the repo
(``../shared/mocap``); they are read in place, never copied.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mocap_adapters.bvh import BvhClip, BvhError, load_bvh, parse_bvh
from mocap_adapters.bvh_source import BvhReplaySource, rotation_angle
from mocap_adapters.bvh_writer import PN_LEGACY_SKELETON, write_bvh
from mocap_adapters.skeleton import check_drivable, map_skeleton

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
M = np.diag([1.0, -1.0, 1.0])

# file: (joints, end sites, frames, channels, frame time s) as stated in MANIFEST.md
MANIFEST = {
    PN_LEGACY.name: (59, 13, 1100, 180, 0.008),
    PN_DISPLACEMENT.name: (59, 13, 2, 354, 0.008),
    AXIS_STUDIO.name: (59, 13, 0, 354, 0.010),
    AXIS_STUDIO_THUMB_OPEN.name: (59, 13, 0, 354, 0.010),
    MIXAMO.name: (55, 15, 69, 168, 0.0333333),
    MANIPNET.name: (17, 5, 4000, 54, 0.008333334),
    BANDAI.name: (22, 5, 111, 132, 0.0333333),
    MOCAPBANK.name: (19, 5, 455, 60, 0.033333),
}


@pytest.fixture(scope="module")
def pn_legacy() -> BvhClip:
    return load_bvh(PN_LEGACY)


@pytest.fixture(scope="module")
def pn_source(pn_legacy: BvhClip) -> BvhReplaySource:
    return BvhReplaySource(pn_legacy)


def _load_generator():
    path = REPO / "recordings" / "make_sample_clip.py"
    spec = importlib.util.spec_from_file_location("make_sample_clip", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


# ---------------------------------------------------------------- real files
def test_manifest_lists_every_shared_bvh() -> None:
    assert sorted(p.name for p in MOCAP.glob("*.bvh")) == sorted(MANIFEST)


@pytest.mark.parametrize("name", sorted(MANIFEST))
def test_real_file_parses_as_manifest_states(name: str) -> None:
    joints, end_sites, frames, channels, frame_time = MANIFEST[name]
    clip = load_bvh(MOCAP / name)
    assert len(clip.joints) == joints
    assert sum(j.end_site is not None for j in clip.joints) == end_sites
    assert clip.n_frames == clip.declared_frames == frames
    assert clip.n_channels == channels
    assert clip.values.shape == (frames, channels)
    assert clip.frame_time == pytest.approx(frame_time)
    assert clip.valid.all() and clip.invalid_lines == () and clip.missing_frames == 0
    assert np.isfinite(clip.values).all()


def test_channel_layouts() -> None:
    pn = load_bvh(PN_LEGACY)
    assert pn.joints[0].channels == (
        "Xposition",
        "Yposition",
        "Zposition",
        "Yrotation",
        "Xrotation",
        "Zrotation",
    )
    assert all(j.channels == ("Yrotation", "Xrotation", "Zrotation") for j in pn.joints[1:])
    disp = load_bvh(PN_DISPLACEMENT)
    assert all(len(j.channels) == 6 and j.has_translation for j in disp.joints)
    assert {j.rotation_order for j in load_bvh(MIXAMO).joints} == {"ZYX"}
    assert {j.rotation_order for j in load_bvh(BANDAI).joints} == {"ZXY"}


def test_local_rotation_matches_intrinsic_euler_of_the_channel_order() -> None:
    for path, joint in ((BANDAI, "Hand_R"), (MIXAMO, "mixamorig:RightForeArm"), (PN_LEGACY, "LeftForeArm")):
        clip = load_bvh(path)
        j = clip.joints[clip.index(joint)]
        cols = [j.first_channel + k for k, c in enumerate(j.channels) if c.endswith("rotation")]
        expected = Rotation.from_euler(j.rotation_order, clip.values[:, cols], degrees=True).as_matrix()
        np.testing.assert_allclose(clip.local_rotations(joint), expected, atol=1e-12)


def test_fk_preserves_bone_lengths(pn_legacy: BvhClip) -> None:
    P, R = pn_legacy.forward_kinematics()
    for i, j in enumerate(pn_legacy.joints[1:], start=1):
        bone = np.linalg.norm(P[:, i] - P[:, j.parent], axis=1)
        np.testing.assert_allclose(bone, np.linalg.norm(j.offset), atol=1e-9)
    assert np.allclose(np.swapaxes(R, -1, -2) @ R, np.eye(3), atol=1e-12)
    p1, R1 = pn_legacy.forward_kinematics(["LeftHand"], frames=500)
    np.testing.assert_allclose(p1[0], P[500, pn_legacy.index("LeftHand")])
    np.testing.assert_allclose(R1[0], R[500, pn_legacy.index("LeftHand")])


def test_pn_hips_height_and_static_right_hand(pn_source: BvhReplaySource, pn_legacy: BvhClip) -> None:
    sk = pn_source.skeleton
    assert (sk.unit_name, sk.up_axis, sk.forward_axis, sk.axes_source) == ("cm", "+Y", "+Z", "rest")
    p_hips = pn_legacy.forward_kinematics(["Hips"])[0][:, 0] * sk.unit_scale
    np.testing.assert_allclose(p_hips[:, 1], 0.9302, atol=1e-3)  # measured 0.93020 m, locked
    right = np.array([f.right_hand.position for f in pn_source])
    left = np.array([f.left_hand.position for f in pn_source])
    assert np.ptp(right, axis=0).max() < 1e-9  # right arm static
    assert np.ptp(left, axis=0).max() > 0.1  # left arm moves
    assert right[0, 1] < -0.3 and left[:, 1].mean() > 0.0  # right hand on the right, left on the left


@pytest.mark.parametrize("path", [MOCAPBANK, BANDAI, MIXAMO, PN_DISPLACEMENT], ids=lambda p: p.stem)
def test_hand_positions_are_finite_and_near_the_hips(path: Path) -> None:
    src = BvhReplaySource(path)
    assert check_drivable(src.clip) is None
    right = np.array([f.right_hand.position for f in src])
    left = np.array([f.left_hand.position for f in src])
    for p in (right, left):
        assert np.isfinite(p).all()
        assert np.linalg.norm(p, axis=1).max() < 1.2
    assert right[:, 1].mean() < 0.0  # on the right of the hips (robot y is left)
    if path != PN_DISPLACEMENT:  # there the left hand crosses in front of the body
        assert left[:, 1].mean() > 0.0


def test_roles_of_each_skeleton() -> None:
    mix = map_skeleton(load_bvh(MIXAMO))
    assert (mix.hips, mix.right_hand, mix.head) == ("mixamorig:Hips", "mixamorig:RightHand", "mixamorig:Head")
    assert mix.right_digits is not None and mix.right_digits[2] == tuple(
        f"mixamorig:RightHandMiddle{k}" for k in (1, 2, 3)
    )
    bandai = map_skeleton(load_bvh(BANDAI))
    assert (bandai.hips, bandai.right_hand, bandai.left_hand, bandai.right_digits) == (
        "Hips",
        "Hand_R",
        "Hand_L",
        None,
    )
    assert (bandai.unit_name, bandai.axes_source) == ("cm", "motion")  # rest pose is not a pose
    bank = map_skeleton(load_bvh(MOCAPBANK))
    assert (bank.right_hand, bank.left_hand, bank.head, bank.unit_name) == (
        "RightWrist",
        "LeftWrist",
        "Head",
        "cm",
    )
    pn = map_skeleton(load_bvh(PN_LEGACY))
    digits = ("Thumb", "Index", "Middle", "Ring", "Pinky")
    assert pn.right_digits == tuple(tuple(f"RightHand{d}{k}" for k in (1, 2, 3)) for d in digits)
    assert all("InHand" not in n for digit in pn.left_digits or () for n in digit)


def test_axis_studio_zero_frame_skeletons() -> None:
    for path in (AXIS_STUDIO, AXIS_STUDIO_THUMB_OPEN):
        clip = load_bvh(path)
        assert clip.n_frames == 0 and clip.values.shape == (0, 354)
        sk = map_skeleton(clip)
        assert (sk.hips, sk.head, sk.right_hand, sk.left_hand) == ("Hips", "Head", "RightHand", "LeftHand")
        assert sk.right_digits is not None and sk.left_digits is not None
        assert (sk.unit_name, sk.up_axis, sk.forward_axis) == ("cm", "+Y", "+Z")
        assert "0 motion frames" in (check_drivable(clip) or "")
        with pytest.raises(ValueError, match="0 motion frames"):
            BvhReplaySource(clip)


def test_flexion_is_independent_of_the_thumb_rest_pose(tmp_path: Path) -> None:
    """Same motion on both Axis Studio skeletons (whose thumb offsets differ): same flexion."""
    rng = np.random.default_rng(7)
    line = " ".join(f"{x:.3f}" for x in rng.uniform(-40, 40, 354))
    flex = []
    for path in (AXIS_STUDIO, AXIS_STUDIO_THUMB_OPEN):
        text = path.read_text().replace("Frames: 0", "Frames: 1").rstrip() + "\n" + line + "\n"
        (tmp_path / path.name).write_text(text)
        f = BvhReplaySource(tmp_path / path.name).frame(0)
        flex.append((f.right_flexion, f.left_flexion))
    np.testing.assert_allclose(flex[0][0], flex[1][0], atol=1e-12)
    np.testing.assert_allclose(flex[0][1], flex[1][1], atol=1e-12)
    assert np.all(flex[0][0] > 0.1)


def test_pn_finger_flexion_ring_pinky_vs_index_middle(pn_source: BvhReplaySource) -> None:
    flex = np.array([f.left_flexion for f in pn_source])  # (F, 5) thumb..pinky, 0 open .. 1 fist
    seg = flex[450:650]
    ring_pinky, index_middle = seg[:, 3:5].mean(axis=1), seg[:, 1:3].mean(axis=1)
    # measured: ring 0.78, pinky 0.67, index 0.53, middle 0.03 (mean); per-frame gap >= 0.07
    assert ring_pinky.mean() > 0.65 and index_middle.mean() < 0.35
    assert np.all(ring_pinky - index_middle > 0.05)
    mid = flex[750:880]  # middle + ring curled (measured 0.97, 0.91 vs index -0.32, pinky 0.23)
    assert mid[:, 2:4].mean() > mid[:, [1, 4]].mean() + 0.8
    right = np.array([f.right_flexion for f in pn_source])
    assert np.ptp(right, axis=0).max() < 1e-12  # static right hand


def test_manipnet_hand_only_clip_is_refused_with_a_reason() -> None:
    clip = load_bvh(MANIPNET)
    sk = map_skeleton(clip)
    assert sk.hand_only and sk.hips is None and sk.right_hand is None and sk.unit_name == "dm"
    reason = check_drivable(clip)
    assert reason is not None and "hips" in reason.lower() and "WRIST" in reason
    f = BvhReplaySource(clip).frame_at(1.0)
    assert (
        f.right_hand is None and f.left_hand is None and f.right_flexion is None and f.head_rotation is None
    )


def test_check_drivable_names_the_missing_hand() -> None:
    clip = load_bvh(PN_LEGACY)
    assert check_drivable(clip) is None and check_drivable(clip, mirror=True) is None
    text = _mini_bvh().replace("RightHand", "RightPaw")
    reason = check_drivable(parse_bvh(text, path="mini.bvh"))
    assert reason is not None and "right hand" in reason and "mirror=True" in reason


# ------------------------------------------------------------------- mirror
def test_mirror_swaps_hands_and_reflects_across_the_sagittal_plane(pn_source: BvhReplaySource) -> None:
    mirrored = BvhReplaySource(pn_source.clip, mirror=True)
    for k in (0, 300, 555, 1099):
        a, b = pn_source.frame(k), mirrored.frame(k)
        assert a.left_hand is not None and b.right_hand is not None and a.right_hand is not None
        np.testing.assert_allclose(b.right_hand.position, M @ a.left_hand.position, atol=1e-12)
        np.testing.assert_allclose(b.right_hand.rotation, M @ a.left_hand.rotation @ M, atol=1e-9)
        np.testing.assert_allclose(b.left_hand.position, M @ a.right_hand.position, atol=1e-12)
        np.testing.assert_allclose(b.right_flexion, a.left_flexion)
        assert np.linalg.det(b.right_hand.rotation) == pytest.approx(1.0)
    assert mirrored.frame(0).right_hand.position[1] < 0 < mirrored.frame(0).left_hand.position[1]


# ---------------------------------------------------------- interpolation
def test_frame_at_interpolates_between_frames(pn_source: BvhReplaySource) -> None:
    dt = pn_source.frame_time
    assert pn_source.frames == 1100 and pn_source.duration == pytest.approx(1099 * dt)
    a, b = pn_source.frame(600), pn_source.frame(601)
    mid = pn_source.frame_at(600.25 * dt)
    assert mid.valid and mid.t == pytest.approx(600.25 * dt)
    p = 0.75 * a.left_hand.position + 0.25 * b.left_hand.position
    np.testing.assert_allclose(mid.left_hand.position, p, atol=1e-12)
    np.testing.assert_allclose(mid.left_flexion, 0.75 * a.left_flexion + 0.25 * b.left_flexion)
    to_mid = rotation_angle(a.left_hand.rotation.T @ mid.left_hand.rotation)
    total = rotation_angle(a.left_hand.rotation.T @ b.left_hand.rotation)
    assert to_mid == pytest.approx(0.25 * total, rel=1e-6)
    end = pn_source.frame_at(1e6)  # clamped to the last frame
    np.testing.assert_allclose(end.left_hand.position, pn_source.frame(1099).left_hand.position)


def _assert_same_frames(a: list, b: list) -> None:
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


@pytest.mark.parametrize("mirror", [False, True], ids=["right", "mirror"])
def test_frames_at_equals_frame_at(pn_source: BvhReplaySource, mirror: bool) -> None:
    """The replay loop's vectorised block sampling gives frame_at's values, clamping included."""
    src = BvhReplaySource(pn_source.clip, mirror=mirror) if mirror else pn_source
    rng = np.random.default_rng(3)
    times = np.concatenate(
        [
            [-1.0, 0.0, src.duration, src.duration + 5.0],
            np.arange(0.0, 0.5, 0.002),
            rng.uniform(0, src.duration, 300),
        ]
    )
    times = np.concatenate([times, np.arange(0, 40) * src.frame_time])  # exact frame times (w = 0)
    _assert_same_frames(src.frames_at(times), [src.frame_at(t) for t in times])
    with pytest.raises(ValueError, match="finite"):
        src.frames_at(np.array([0.0, np.nan]))


# ------------------------------------------------------------ broken files
def _mini_bvh(frames: list[str] | None = None, declared: int | None = None) -> str:
    """A small body BVH with quirks of real files: blank line after MOTION, tabs, trailing spaces."""
    rows = frames if frames is not None else [_mini_row(k) for k in range(5)]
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


def _mini_row(k: int) -> str:
    # Hips (6), Head, RightArm (Zrotation 10 deg per frame), RightHand, LeftArm, LeftHand, LeftUpLeg, LeftFoot
    vals = [0.0, 90.0, 0.0, 0.0, 0.0, 0.0] + [0.0] * 3 + [10.0 * k, 0.0, 0.0] + [0.0] * 15
    return " ".join(f"{v:g}" for v in vals)


def _line_of(text: str, needle: str) -> int:
    return next(i for i, ln in enumerate(text.split("\n"), start=1) if needle in ln)


def test_mini_file_with_all_quirks_parses(tmp_path: Path) -> None:
    text = _mini_bvh().replace("\n", "\r\n")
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
    text = "\n".join(_mini_bvh().split("\n")[:20]) + "\n"
    path = _write(tmp_path, "truncated.bvh", text)
    with pytest.raises(BvhError) as e:
        load_bvh(path)
    assert str(e.value).startswith(f"{path}:20: ") and "end of file" in str(e.value)
    pn_head = "\n".join(PN_LEGACY.read_text().split("\n")[:100])
    path2 = _write(tmp_path, "pn_truncated.bvh", pn_head)
    with pytest.raises(BvhError, match=r"^" + str(path2).replace("\\", "\\\\") + r":100: "):
        load_bvh(path2)


def test_bad_channels_count_raises_with_path_and_line(tmp_path: Path) -> None:
    good = _mini_bvh()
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
    rows = [_mini_row(k) for k in range(5)]
    vals = rows[2].split()
    if bad == "missing":
        vals = vals[:-1]
    elif bad == "extra":
        vals = [*vals, "1.0"]
    else:
        vals[10] = {"text": "abc", "nan": "nan", "inf": "inf"}[bad]
    rows[2] = " ".join(vals)
    text = _mini_bvh(rows)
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
    _assert_same_frames(src.frames_at(times), [src.frame_at(t) for t in times])
    f2 = src.frame(2)
    assert np.isfinite(f2.right_hand.position).all()
    assert rotation_angle(f2.right_hand.rotation) == pytest.approx(np.deg2rad(20.0), abs=1e-9)


def test_all_motion_lines_invalid_raises(tmp_path: Path) -> None:
    text = _mini_bvh(["1 2 3"] * 3)
    path = _write(tmp_path, "all_bad.bvh", text)
    with pytest.raises(BvhError) as e:
        load_bvh(path)
    assert str(e.value).startswith(f"{path}:{_line_of(text, 'Frame Time') + 1}: ") and "all 3" in str(e.value)


def test_missing_frames_are_recorded(tmp_path: Path) -> None:
    path = _write(tmp_path, "short.bvh", _mini_bvh(declared=8))
    clip = load_bvh(path)
    assert (clip.n_frames, clip.declared_frames, clip.missing_frames) == (5, 8, 3)
    path = _write(tmp_path, "long.bvh", _mini_bvh(declared=3))
    clip = load_bvh(path)
    assert (clip.n_frames, clip.extra_lines) == (3, 2)


# ------------------------------------------------------------- sample clip
@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory):
    gen = _load_generator()
    path = tmp_path_factory.mktemp("sample") / "sample.bvh"
    clip, size = gen.write_sample_clip(path)
    return gen, clip, size, BvhReplaySource(path)


def test_writer_skeleton_matches_the_axis_neuron_legacy_hierarchy(pn_legacy: BvhClip, tmp_path: Path) -> None:
    n = len(PN_LEGACY_SKELETON)
    path = tmp_path / "zero.bvh"
    write_bvh(path, frame_time=0.02, root_position_cm=np.zeros((2, 3)), rotations_yxz_deg=np.zeros((2, n, 3)))
    clip = load_bvh(path)
    assert clip.joint_names == pn_legacy.joint_names
    assert [j.parent for j in clip.joints] == [j.parent for j in pn_legacy.joints]
    assert [j.channels for j in clip.joints] == [j.channels for j in pn_legacy.joints]
    pairs = zip(clip.joints[1:], pn_legacy.joints[1:], strict=True)
    assert not any(np.allclose(a.offset, b.offset) for a, b in pairs if np.linalg.norm(b.offset) > 3.0)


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
