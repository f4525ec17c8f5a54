"""A parsed BVH clip: its joints (hierarchy, offsets, channels) and motion rows, with the
per-joint local rotations and translations (errors name the file and line: BvhError)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lta_control.errors import LtaError

#: Valid channel names (matched case-insensitively, stored in this spelling).
CHANNEL_NAMES: tuple[str, ...] = (
    "Xposition",
    "Yposition",
    "Zposition",
    "Xrotation",
    "Yrotation",
    "Zrotation",
)
_CHANNEL_BY_LOWER = {c.lower(): c for c in CHANNEL_NAMES}
_AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}
_HEADER_KEYWORDS = "ROOT, JOINT, End Site, OFFSET, CHANNELS, '{', '}', MOTION"


class BvhError(LtaError, ValueError):
    """A BVH file could not be read. The message starts with ``"<path>:<line>: "``."""

    def __init__(self, path: str, line: int, message: str) -> None:
        super().__init__(f"{path}:{line}: {message}")
        self.path = path
        self.line = line


@dataclass(frozen=True, eq=False)
class BvhJoint:
    """One ROOT/JOINT of the hierarchy (End Sites are folded into their parent).

    Attributes:
        name: joint name as written (namespace prefixes such as ``mixamorig:`` kept).
        parent: index of the parent joint in :attr:`BvhClip.joints`, -1 for the root.
        offset: (3,) OFFSET in file units, in the parent's frame.
        channels: channel names in file order, e.g. ``("Yrotation", "Xrotation", "Zrotation")``.
        first_channel: column of this joint's first channel in :attr:`BvhClip.values`.
        end_site: (3,) OFFSET of the joint's End Site, or None.
        line: 1-based line of the ROOT/JOINT keyword.
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[str, ...]
    first_channel: int
    end_site: np.ndarray | None
    line: int

    @property
    def rotation_order(self) -> str:
        """Axes of the rotation channels in composition order, e.g. ``"YXZ"`` ('' if none)."""
        return "".join(c[0] for c in self.channels if c.endswith("rotation"))

    @property
    def has_translation(self) -> bool:
        return any(c.endswith("position") for c in self.channels)


@dataclass(frozen=True, eq=False)
class BvhClip:
    """A parsed BVH file.

    Attributes:
        path: the path (or label) the clip was read from; used in messages.
        joints: joints in file (depth-first) order; a parent always precedes its children.
        frame_time: seconds per frame.
        values: (F, C) float64 channel values as in the file (degrees, file units);
            rows of invalid frames are NaN. F counts the motion lines present.
        valid: (F,) bool, False where the motion line was malformed.
        declared_frames: the ``Frames:`` count.
        invalid_lines: 1-based line numbers of the malformed motion lines.
        missing_frames: how many frames ``Frames:`` declared but the file lacks.
        extra_lines: motion lines after the declared count (ignored).
        frame_lines: (F,) 1-based line number of each frame.
    """

    path: str
    joints: tuple[BvhJoint, ...]
    frame_time: float
    values: np.ndarray
    valid: np.ndarray
    declared_frames: int
    invalid_lines: tuple[int, ...] = ()
    missing_frames: int = 0
    extra_lines: int = 0
    frame_lines: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    # ------------------------------------------------------------------ basics
    @property
    def n_frames(self) -> int:
        return int(self.values.shape[0])

    @property
    def n_channels(self) -> int:
        return int(self.values.shape[1])

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def index(self, name: str) -> int:
        """Index of the joint called ``name``; KeyError listing the joints if absent."""
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(f"{self.path}: no joint {name!r}; joints: {', '.join(self.joint_names)}")

    def children(self, joint: int) -> tuple[int, ...]:
        return tuple(i for i, j in enumerate(self.joints) if j.parent == joint)

    def ancestors(self, joint: int) -> tuple[int, ...]:
        """Indices from ``joint``'s parent up to the root."""
        out = []
        p = self.joints[joint].parent
        while p >= 0:
            out.append(p)
            p = self.joints[p].parent
        return tuple(out)

    def rest_positions(self) -> np.ndarray:
        """(J, 3) joint positions in the rest pose (all rotations zero, OFFSETs only),
        relative to the root joint, file units and axes."""
        pos = np.zeros((len(self.joints), 3))
        for i, j in enumerate(self.joints):
            if j.parent >= 0:
                pos[i] = pos[j.parent] + j.offset
        return pos

    # ------------------------------------------------------------- kinematics
    def _rows(self, frames: int | slice | Sequence[int] | np.ndarray | None) -> np.ndarray:
        if frames is None:
            return self.values
        if isinstance(frames, (int, np.integer)):
            return self.values[[int(frames)]]
        return self.values[frames]

    def local_rotations(
        self, joint: str | int, frames: int | slice | Sequence[int] | np.ndarray | None = None
    ) -> np.ndarray:
        """(N, 3, 3) local rotation matrices parent <- joint (identity if the joint has no
        rotation channels). ``frames`` selects rows of :attr:`values` (None = all)."""
        j = self.joints[joint if isinstance(joint, int) else self.index(joint)]
        return _local_rotation(j, self._rows(frames))

    def local_translations(
        self, joint: str | int, frames: int | slice | Sequence[int] | np.ndarray | None = None
    ) -> np.ndarray:
        """(N, 3) local translations (OFFSET with translation channels substituted)."""
        j = self.joints[joint if isinstance(joint, int) else self.index(joint)]
        return _local_translation(j, self._rows(frames))

    def forward_kinematics(
        self,
        joints: Sequence[str] | None = None,
        frames: int | slice | Sequence[int] | np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """World positions and rotations of the named joints (default: all joints).

        Args:
            joints: joint names; only these and their ancestors are computed.
            frames: None for all frames, an int for one frame, or a slice / index array.

        Returns:
            ``(p_world, R_world)``: (N, K, 3) positions in file units and (N, K, 3, 3)
            rotation matrices world <- joint, K = len(joints); for an int ``frames``
            the leading N axis is dropped. Invalid frames give NaN.
        """
        idx = list(range(len(self.joints))) if joints is None else [self.index(n) for n in joints]
        needed = set(idx)
        for i in idx:
            needed.update(self.ancestors(i))
        rows = self._rows(frames)
        n = rows.shape[0]
        p_world: dict[int, np.ndarray] = {}
        R_world: dict[int, np.ndarray] = {}
        for i in sorted(needed):
            j = self.joints[i]
            t = _local_translation(j, rows)
            R = _local_rotation(j, rows)
            if j.parent < 0:
                p_world[i], R_world[i] = t, R
            else:
                Rp = R_world[j.parent]
                p_world[i] = p_world[j.parent] + np.einsum("nab,nb->na", Rp, t)
                R_world[i] = Rp @ R
        P = np.stack([p_world[i] for i in idx], axis=1) if idx else np.zeros((n, 0, 3))
        Q = np.stack([R_world[i] for i in idx], axis=1) if idx else np.zeros((n, 0, 3, 3))
        if isinstance(frames, (int, np.integer)):
            return P[0], Q[0]
        return P, Q


def _axis_rotation(axis: str, angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    R = np.zeros((angle_rad.shape[0], 3, 3))
    a = _AXIS_INDEX[axis]
    b, d = (a + 1) % 3, (a + 2) % 3
    R[:, a, a] = 1.0
    R[:, b, b] = c
    R[:, d, d] = c
    R[:, b, d] = -s
    R[:, d, b] = s
    return R


def _local_rotation(j: BvhJoint, rows: np.ndarray) -> np.ndarray:
    R = np.broadcast_to(np.eye(3), (rows.shape[0], 3, 3)).copy()
    for k, ch in enumerate(j.channels):
        if ch.endswith("rotation"):
            R = R @ _axis_rotation(ch[0], np.deg2rad(rows[:, j.first_channel + k]))
    return R


def _local_translation(j: BvhJoint, rows: np.ndarray) -> np.ndarray:
    t = np.broadcast_to(j.offset, (rows.shape[0], 3)).copy()
    for k, ch in enumerate(j.channels):
        if ch.endswith("position"):
            t[:, _AXIS_INDEX[ch[0]]] = rows[:, j.first_channel + k]
    return t


# ---------------------------------------------------------------------- parsing
