"""The loop's dataset sink: samples the 500 Hz loop at the recording rate.

Frame ``k`` (``timestamp = k / fps``) observes the robot at the first tick end at or after
``k / fps`` (at most one control period, 2 ms, later; frame 0 is the state before the
first tick): joints, base and EE pose, and the camera images rendered at that instant.
Its action is what the controller did with that observation, one tick later: the
set-points and feed-forward sent, the EE target, the strategy and hand codes, and the
operator input of that tick. Cameras are rendered in the encoder process from a copy of the
simulation's configuration where the backend offers one (``MujocoSim.render_state``),
else here; encoding always happens in the encoder process (``video_encoder``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from app.backends.base import SimulatedBackend
from app.dataset.features import STRATEGIES
from app.dataset.writer import DatasetWriter, Episode
from app.loop.runner import TickRecord
from lta_control.teleop.tick_record import TeleopTick
from lta_control.types import HandPose, MeasuredState, OperatorFrame


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat()


def _hand(out: np.ndarray, h: HandPose | None) -> float:
    if h is None:
        out[:] = 0.0
        return 0.0
    out[:3] = h.position
    out[3:7] = _quat_xyzw(h.rotation)
    return 1.0


class DatasetSink:
    """Fills ``episode`` from the loop (see module docstring); ends the run when full."""

    def __init__(
        self,
        writer: DatasetWriter,
        episode: Episode,
        backend: SimulatedBackend,
        dt: float,
        ee_body: str,
        cameras: Sequence[str],
        width: int,
        height: int,
    ) -> None:
        self.w, self.ep, self.backend, self.dt = writer, episode, backend, dt
        self.cameras, self.width, self.height = tuple(cameras), width, height
        self.fps = writer.fps
        self._ee = backend.scene().body_names.index(ee_body)
        self._pending = -1  # the frame whose action the next tick gives
        self._next_t = 0.0  # the next frame's time, s (episode time)
        #: Loop time (s) of frame 0: 0 for an episode that starts with its simulation
        #: (``record``), the capture time of frame 0 in a running loop (``serve``).
        self.t0 = 0.0

    def capture(self, state: MeasuredState) -> None:
        """Observe frame ``ep.n`` now (the backend's current state is ``state``)."""
        c, k = self.ep.cols, self.ep.n
        c["observation.state"][k] = state.q
        c["observation.velocity"][k] = state.dq
        c["observation.base_pose"][k, :3] = state.base_pos
        c["observation.base_pose"][k, 3:] = state.base_quat
        poses = self.backend.body_poses()
        c["observation.ee_pose"][k, :3] = poses.pos[self._ee]
        c["observation.ee_pose"][k, 3:] = poses.quat_wxyz[self._ee, [1, 2, 3, 0]]
        if self.w.renders and self.cameras:
            self.w.frame_state(self.backend.render_state())  # type: ignore[attr-defined]
        else:
            for cam in self.cameras:
                self.w.frame(cam, self.backend.render(cam, self.width, self.height))
        self._pending = k
        self.ep.n = k + 1
        self._next_t = (k + 1) / self.fps

    def _act(self, rec: TickRecord) -> None:
        c, k = self.ep.cols, self._pending
        c["action"][k] = rec.sent.q
        c["action.effort_ff"][k] = rec.sent.tau_ff
        tick = rec.info
        ee = c["observation.ee_pose"][k, :3]
        codes = c["teleop.hand_codes"][k]
        if isinstance(tick, TeleopTick):
            c["action.ee_target"][k] = ee if tick.ee_target is None else tick.ee_target
            c["teleop.strategy"][k] = STRATEGIES.index(tick.strategy) if tick.strategy in STRATEGIES else -1
            codes[0] = -1 if tick.left_code is None else tick.left_code
            codes[1] = -1 if tick.right_code is None else tick.right_code
        else:
            c["action.ee_target"][k] = ee
            c["teleop.strategy"][k] = -1
            codes[:] = -1
        hands = c["teleop.operator_hands"][k]
        f = rec.command
        if isinstance(f, OperatorFrame):
            hands[24] = _hand(hands[0:7], f.right_hand)
            hands[25] = _hand(hands[7:14], f.left_hand)
            hands[14:19] = 0.0 if f.right_flexion is None else f.right_flexion
            hands[19:24] = 0.0 if f.left_flexion is None else f.left_flexion
            hands[26] = float(f.valid)
        else:
            hands[:] = 0.0
        self._pending = -1

    def complete(self, rec: TickRecord) -> None:
        """The episode ends with this tick: the last frame gets its action, nothing new is
        observed."""
        if self._pending >= 0:
            self._act(rec)

    def on_tick(self, rec: TickRecord) -> bool:
        if self._pending >= 0:
            self._act(rec)
        if self.ep.n >= self.ep.capacity:
            return self._pending < 0  # full: end once the last frame has its action
        if rec.t - self.t0 + self.dt >= self._next_t - 1e-9:
            self.capture(rec.after)
        return False
