"""The dataset's columns (LeRobot ``features``) and its ``meta/info.json``.

Per frame, at the recording rate (``fps``, integer; ``timestamp = frame_index / fps``):

- ``observation.state`` (nj,): every actuated joint's position (legs, arm, gripper), rad;
- ``observation.velocity`` (nj,): their velocities, rad/s;
- ``observation.base_pose`` (7,): base position (world, m) and quaternion x-y-z-w;
- ``observation.ee_pose`` (7,): end-effector position (world, m) and quaternion x-y-z-w;
- ``action`` (nj,): the joint position set-points the robot was sent (clipped), rad;
- ``action.effort_ff`` (nj,): the feed-forward torques sent with them, N m (so the
  actions can be replayed into the PD drives: ``lta-console dataset replay``);
- ``action.ee_target`` (3,): the WBC's EE target (world, m); the measured EE where the
  strategy sets none;
- ``teleop.strategy`` (1,) int64: index into the feature's ``labels`` in info.json
  (TS0, TS1a, ...);
- ``teleop.hand_codes`` (2, 5) int64: row 0 the left hand, row 1 the right, thumb..pinky,
  1 = closed, -1 = no finger data;
- ``teleop.operator_hands`` (27,): the operator's raw input (hip frame, m; rotation
  x-y-z-w): right hand position + quaternion, left likewise, right then left flexion per
  digit (rad), valid flags (right, left, frame); zeros where absent;
- ``observation.images.<camera>`` video (H, W, 3);
- plus LeRobot's ``timestamp``, ``frame_index``, ``episode_index``, ``index``, ``task_index``.
"""

from __future__ import annotations

from collections.abc import Sequence

from app.dataset import layout
from lta_control.teleop.strategy_id import StrategyId

STRATEGIES = tuple(s.value for s in StrategyId)
DIGITS = ("thumb", "index", "middle", "ring", "pinky")
POSE_NAMES = ("x", "y", "z", "qx", "qy", "qz", "qw")
HANDS_NAMES = (
    *(f"right.{n}" for n in POSE_NAMES),
    *(f"left.{n}" for n in POSE_NAMES),
    *(f"right.flexion.{d}" for d in DIGITS),
    *(f"left.flexion.{d}" for d in DIGITS),
    "right.valid",
    "left.valid",
    "frame.valid",
)
DEFAULT_FEATURES = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}


def _vec(names: Sequence[str], dtype: str = "float32") -> dict:
    return {"dtype": dtype, "shape": [len(names)], "names": list(names)}


def features(joints: Sequence[str], cameras: Sequence[str], height: int, width: int) -> dict:
    """The ``features`` block of info.json (without the videos' ``info``, added once the
    first episode's videos exist)."""
    feats = {
        "observation.state": _vec(joints),
        "observation.velocity": _vec(joints),
        "observation.base_pose": _vec(POSE_NAMES),
        "observation.ee_pose": _vec(POSE_NAMES),
        "action": _vec(joints),
        "action.effort_ff": _vec(joints),
        "action.ee_target": _vec(("x", "y", "z")),
        "teleop.strategy": {"dtype": "int64", "shape": [1], "names": None, "labels": list(STRATEGIES)},
        "teleop.hand_codes": {"dtype": "int64", "shape": [2, 5], "names": ["hand", "digit"]},
        "teleop.operator_hands": _vec(HANDS_NAMES),
    }
    for cam in cameras:
        feats[f"observation.images.{cam}"] = {
            "dtype": "video",
            "shape": [height, width, 3],
            "names": ["height", "width", "channels"],
        }
    return {**feats, **DEFAULT_FEATURES}


def video_keys(feats: dict) -> list[str]:
    return [k for k, f in feats.items() if f["dtype"] == "video"]


def new_info(robot: str, fps: int, feats: dict) -> dict:
    """info.json of an empty dataset (totals zero)."""
    return {
        "codebase_version": layout.CODEBASE_VERSION,
        "robot_type": robot,
        "total_episodes": 0,
        "total_frames": 0,
        "total_tasks": 0,
        "chunks_size": layout.CHUNK_SIZE,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": int(fps),
        "splits": {},
        "data_path": layout.DATA_PATH,
        "video_path": layout.VIDEO_PATH if video_keys(feats) else None,
        "features": feats,
    }
