"""BVH parsing, skeleton mapping, mirroring, interpolation and the writer's skeleton, on real
files. Broken files: ``test_bvh_broken_files.py``; the sample clip: ``test_sample_clip.py``.

The real recordings live in the read-only shared folder next to the repo
(``../shared/mocap``); they are read in place, never copied.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bvh_test_helpers import (
    AXIS_STUDIO,
    AXIS_STUDIO_THUMB_OPEN,
    BANDAI,
    MANIPNET,
    MIXAMO,
    MOCAP,
    MOCAPBANK,
    PN_DISPLACEMENT,
    PN_LEGACY,
    assert_same_frames,
    mini_bvh,
)
from scipy.spatial.transform import Rotation

from mocap_adapters.bvh import BvhClip, load_bvh, parse_bvh
from mocap_adapters.bvh_source import BvhReplaySource, rotation_angle
from mocap_adapters.bvh_writer import PN_LEGACY_SKELETON, write_bvh
from mocap_adapters.skeleton import check_drivable, map_skeleton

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
    text = mini_bvh().replace("RightHand", "RightPaw")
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
    assert_same_frames(src.frames_at(times), [src.frame_at(t) for t in times])
    with pytest.raises(ValueError, match="finite"):
        src.frames_at(np.array([0.0, np.nan]))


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
