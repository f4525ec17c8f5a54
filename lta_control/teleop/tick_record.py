"""What the teleoperation controller did in one tick, as plain data.

The controller emits one :class:`TeleopTick` per tick (``TeleopController.last_tick``);
the loop puts it in its ``TickRecord.info`` and sinks read it there (the replay report
metrics, the console's snapshots, telemetry), never the controller's internals. Plain
data, built fresh every tick and never changed after (not frozen only because a
frozen dataclass costs ~1.5 µs more to build per tick).
Frames: world, metres; codes thumb..pinky, 1 = closed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lta_control.types import Code


@dataclass(slots=True)
class TeleopTick:
    """One controller tick.

    strategy: the active strategy ("TS0".."TS5"); phase: its phase name ("" where it has
    none); finishing: it is running its exit phase; waiting: what it waits on ("" when
    nothing), gave_up: why it stopped trying (None while it tries). left_code, right_code: the decoded
    hands (None: no finger data). ee_target: (3,) EE target position, or None;
    ee_halted: the EE is held fixed in the world. stance: the feet locked on the ground.
    ee_measured, com_measured: (3,) by forward kinematics of the measured robot;
    feet_measured: foot name -> (3,) centre (None without a measurement).
    qp_failed: this tick's QP had no solution (the last safe command was held).
    tick_us, qp_us: the controller's own timings, µs.
    """

    t: float
    strategy: str
    phase: str
    finishing: bool
    waiting: str
    gave_up: str | None
    left_code: Code | None
    right_code: Code | None
    ee_target: np.ndarray | None
    ee_halted: bool
    stance: tuple[str, ...]
    ee_measured: np.ndarray | None
    com_measured: np.ndarray | None
    feet_measured: dict[str, np.ndarray] | None
    qp_failed: bool
    tick_us: float
    qp_us: float

    def support_polygon(self) -> np.ndarray | None:
        """(k, 2) ground positions of the measured stance feet, or None."""
        if self.feet_measured is None or not self.stance:
            return None
        return np.array([self.feet_measured[k][:2] for k in self.stance])
