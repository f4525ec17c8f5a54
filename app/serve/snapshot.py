"""What the serve loop publishes for the console and the status endpoint: one immutable
:class:`Snapshot` every few ticks, readers take the latest without blocking the loop."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Snapshot:
    """What the loop last published. Positions in the world frame, metres."""

    t: float
    strategy: str
    phase: str
    left_code: tuple[int, ...] | None
    right_code: tuple[int, ...] | None
    estop: bool
    paused: bool
    ee: np.ndarray
    ee_target: np.ndarray | None
    base_pos: np.ndarray
    base_quat_wxyz: np.ndarray
    feet: dict[str, np.ndarray]
    stance: tuple[str, ...]
    contacts: tuple[bool, ...]
    com: np.ndarray
    com_margin_mm: float | None
    cop: np.ndarray | None  # centre of pressure on the ground (x, y), m; None in the air
    body_pos: np.ndarray  # (nbody, 3) world positions of the backend's scene bodies
    body_quat_wxyz: np.ndarray  # (nbody, 4) their orientations, w x y z
    tick_us: float
    qp_us: float
    loop_hz: float
    ticks: int
    deadline_misses: int
    qp_failures: int
    last_error: str | None
    mocap_age_s: float
    ee_error_mm: float | None
    replay_t: float | None
    replay_name: str | None = None
    hand: np.ndarray | None = None  # virtual right hand, hip frame (m)
    timing: dict = field(default_factory=dict)  # ControlService.timing(), refreshed ~1 Hz
    mocap_source: str = "virtual"  # "virtual" | "replay" | "live"
    live: dict | None = None  # LiveStatus fields of a live source
    loop_replay: bool = True
    #: Live flexion per hand (0 open .. 1 closed), the decoder's thresholds, the active
    #: calibration and a calibration prompt (ControlService._hands).
    hands: dict | None = None
    #: The console's dataset recorder (ConsoleRecorder.status); None without ``--dataset``.
    recording: dict | None = None
    #: what the strategy waits on ("" when nothing) and why it gave up (None while it tries)
    waiting: str = ""
    gave_up: str | None = None

    def to_json(self) -> dict:
        """JSON-friendly summary (no geometry)."""
        return {
            "t": self.t,
            "strategy": self.strategy,
            "phase": self.phase,
            "waiting": self.waiting,
            "gave_up": self.gave_up,
            "left_code": "".join(map(str, self.left_code)) if self.left_code else None,
            "right_code": "".join(map(str, self.right_code)) if self.right_code else None,
            "estop": self.estop,
            "paused": self.paused,
            "ee": self.ee.tolist(),
            "ee_target": None if self.ee_target is None else self.ee_target.tolist(),
            "base_pos": self.base_pos.tolist(),
            "feet": {k: v.tolist() for k, v in self.feet.items()},
            "stance": list(self.stance),
            "contacts": list(self.contacts),
            "com": self.com.tolist(),
            "com_margin_mm": self.com_margin_mm,
            "cop": None if self.cop is None else self.cop.tolist(),
            "tick_us": self.tick_us,
            "qp_us": self.qp_us,
            "loop_hz": self.loop_hz,
            "ticks": self.ticks,
            "deadline_misses": self.deadline_misses,
            "qp_failures": self.qp_failures,
            "last_error": self.last_error,
            "mocap_age_s": self.mocap_age_s,
            "ee_error_mm": self.ee_error_mm,
            "replay_t": self.replay_t,
            "hand": None if self.hand is None else self.hand.tolist(),
            "timing": self.timing,
            "mocap_source": self.mocap_source,
            "live": self.live,
            "loop_replay": self.loop_replay,
            "hands": self.hands,
            "recording": self.recording,
        }
