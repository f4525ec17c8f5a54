"""One BVH channel row -> one :class:`OperatorFrame`, fast enough for a live stream.

A live suit sends the MOTION line of its avatar, one frame at a time, at
100-125 Hz. :class:`~mocap_adapters.bvh_source.BvhReplaySource` computes the same
quantities vectorised over a whole clip; built for a single row it costs ~5 ms
(per-joint loops, skeleton mapping). Here the skeleton is mapped once and a row
costs ~0.2 ms: the local rotations of every joint that matters (the chains
hips -> wrists and hips -> head, and the finger joints) are built in one
vectorised Euler conversion, then chained.

The conventions are BvhReplaySource's exactly (tested frame by frame against
it): hand pose of the wrist joint relative to the hips in robot axes, finger
flexion by the same :class:`~mocap_adapters.digit_flexion.FlexionModel` (defaults
or an operator's calibration), ``mirror`` swaps and reflects the hands.
"""

from __future__ import annotations

import numpy as np

from lta_control.types import HandPose, OperatorFrame
from mocap_adapters.bvh import BvhClip
from mocap_adapters.digit_flexion import FlexionModel, HandReference, default_references
from mocap_adapters.skeleton import Side, SkeletonMap, map_skeleton

__all__ = ["FrameConverter"]

_M = np.diag([1.0, -1.0, 1.0])
_AX = {"X": 0, "Y": 1, "Z": 2}


def _euler(order: str, deg: np.ndarray) -> np.ndarray:
    """(K, 3, 3) rotations R = R_a(θ0) R_b(θ1) R_c(θ2) for axes ``order`` (e.g. "YXZ"), degrees."""
    th = np.deg2rad(deg)
    c, s = np.cos(th), np.sin(th)
    k = deg.shape[0]
    R = None
    for i, axis in enumerate(order):
        a = _AX[axis]
        b, d = (a + 1) % 3, (a + 2) % 3
        Ri = np.zeros((k, 3, 3))
        Ri[:, a, a] = 1.0
        Ri[:, b, b] = c[:, i]
        Ri[:, d, d] = c[:, i]
        Ri[:, b, d] = -s[:, i]
        Ri[:, d, b] = s[:, i]
        R = Ri if R is None else R @ Ri
    return R if R is not None else np.broadcast_to(np.eye(3), (k, 3, 3)).copy()


class FrameConverter:
    """Convert channel rows of a fixed skeleton (the *template*) to operator frames.

    Args:
        template: a BVH clip whose HIERARCHY matches the stream (its frames are not used).
        mirror: the left hand is the control hand (as ``BvhReplaySource(mirror=True)``).
        references: the digits' open/closed references per physical side (a calibration);
            None: :func:`~mocap_adapters.digit_flexion.default_references`.

    Raises:
        ValueError: a joint has rotation channels that are not three Euler angles.
    """

    def __init__(
        self,
        template: BvhClip,
        *,
        mirror: bool = False,
        references: dict[Side, HandReference | None] | None = None,
    ) -> None:
        self.template = template
        self.mirror = mirror
        sk: SkeletonMap = map_skeleton(template)
        self.skeleton = sk
        self.n_channels = template.n_channels
        names = template.joint_names
        if references is None:
            references = default_references(template, sk)
        self.references = references
        targets = [x for x in (sk.hips, sk.right_hand, sk.left_hand, sk.head) if x is not None]
        fingers = [j for r in references.values() if r is not None for d in r.digits if d for j in d.joints]
        unknown = sorted(set(fingers) - set(names))
        if unknown:
            raise ValueError(f"{template.path}: the flexion references name joints it lacks: {unknown}")
        chain: set[int] = set()  # joints whose world pose is needed
        for n in targets:
            i = names.index(n)
            chain.add(i)
            chain.update(template.ancestors(i))
        needed = chain | {names.index(j) for j in fingers}  # fingers: local rotations only
        self._order = sorted(needed)  # parents before children (file order)
        slot = {j: k for k, j in enumerate(self._order)}
        # Rotation channels, grouped by Euler order for one vectorised conversion each.
        groups: dict[str, list[tuple[int, list[int]]]] = {}
        self._trans: list[tuple[int, list[tuple[int, int]]]] = []  # (slot, [(axis, channel)])
        for j in self._order:
            jt = template.joints[j]
            rot = [
                (ch[0], jt.first_channel + k) for k, ch in enumerate(jt.channels) if ch.endswith("rotation")
            ]
            if rot:
                if len(rot) != 3:
                    raise ValueError(f"{template.path}: joint {jt.name} has {len(rot)} rotation channels")
                groups.setdefault("".join(a for a, _ in rot), []).append((slot[j], [c for _, c in rot]))
            pos = [
                (_AX[ch[0]], jt.first_channel + k)
                for k, ch in enumerate(jt.channels)
                if ch.endswith("position")
            ]
            if pos:
                self._trans.append((slot[j], pos))
        self._groups = [
            (order, np.array([s for s, _ in g]), np.array([c for _, c in g])) for order, g in groups.items()
        ]
        self._offsets = np.array([template.joints[j].offset for j in self._order], dtype=float)
        self._fk = [(slot[j], slot.get(template.joints[j].parent, -1)) for j in self._order if j in chain]
        self._slot = {names[j]: k for k, j in enumerate(self._order)}
        # Flexion: every finger joint's local rotation into one FlexionModel call.
        self._finger_slots = np.array([self._slot[j] for j in fingers], dtype=int)
        self._flexion = FlexionModel(fingers, references)

    def convert(self, row: np.ndarray, t: float, valid: bool = True) -> OperatorFrame:
        """The operator frame of one channel row (length :attr:`n_channels`, file units, degrees)."""
        k = len(self._order)
        R_loc = np.broadcast_to(np.eye(3), (k, 3, 3)).copy()
        for order, slots, cols in self._groups:
            R_loc[slots] = _euler(order, row[cols])
        t_loc = self._offsets.copy()
        for s, pos in self._trans:
            for axis, c in pos:
                t_loc[s, axis] = row[c]
        P = np.empty((k, 3))
        R = np.empty((k, 3, 3))
        for s, p in self._fk:
            if p < 0:
                P[s], R[s] = t_loc[s], R_loc[s]
            else:
                P[s] = P[p] + R[p] @ t_loc[s]
                R[s] = R[p] @ R_loc[s]
        sk = self.skeleton
        hands: dict[str, HandPose | None] = {"right": None, "left": None}
        head = None
        if sk.hips is not None:
            h = self._slot[sk.hips]
            C, RhT = sk.R_robot_bvh, R[h].T
            for side in ("right", "left"):
                name = sk.hand(side)
                if name is not None:
                    i = self._slot[name]
                    p = C @ (RhT @ (P[i] - P[h])) * sk.unit_scale
                    hands[side] = HandPose(position=p, rotation=C @ RhT @ R[i] @ C.T)
            if sk.head is not None:
                head = C @ RhT @ R[self._slot[sk.head]] @ C.T
        if self._finger_slots.size:
            flex = self._flexion(R_loc[self._finger_slots])
        else:
            flex = {s: None for s in ("right", "left")}
        if self.mirror:
            hands = {
                "right": None if hands["left"] is None else _mirror(hands["left"]),
                "left": None if hands["right"] is None else _mirror(hands["right"]),
            }
            flex = {"right": flex["left"], "left": flex["right"]}
            head = None if head is None else _M @ head @ _M
        return OperatorFrame(
            t=t,
            right_hand=hands["right"],
            left_hand=hands["left"],
            head_rotation=head,
            right_flexion=flex["right"],
            left_flexion=flex["left"],
            valid=valid,
        )


def _mirror(h: HandPose) -> HandPose:
    return HandPose(position=_M @ h.position, rotation=_M @ h.rotation @ _M)
