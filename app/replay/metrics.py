"""Replay measurements: what the report JSON and the trace CSV contain.

Everything "simulated" is computed by pinocchio forward kinematics of the
*MuJoCo* state (joint positions and base pose by name), in the world frame,
metres/radians; targets come from the controller's IK world (the two share the
origin: the simulation starts at the IK's home configuration).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np
import pinocchio as pin

from lta_control.model.robot_frames import RobotFrames
from lta_control.teleop.tick_record import TeleopTick
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.support_polygon import signed_margin
from robots.description import FOOT_ORDER, RobotDescription

TRACE_COLUMNS = (
    [
        "t",
        "strategy",
        "ee_x",
        "ee_y",
        "ee_z",
        "base_x",
        "base_y",
        "base_z",
        "base_roll",
        "base_pitch",
        "base_yaw",
    ]
    + [f"{k.lower()}_{a}" for k in FOOT_ORDER for a in "xyz"]
    + ["com_x", "com_y", "com_z"]
)

#: A latched reference is taken this long after a frame becomes locked, so the
#: few-millisecond settling of a landing foot is not counted as drift.
SETTLE_S = 0.05


def _stats(values: list[float]) -> dict[str, float]:
    if not values:
        return {"median": float("nan"), "p99": float("nan"), "max": float("nan")}
    a = np.asarray(values)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


@dataclass
class SimFrames:
    """World poses of the simulated robot's frames at one tick (m, rad).

    feet: (4, 3) sphere centres in FOOT_ORDER; feet_rot: (4, 3, 3) world <- foot (shank).
    """

    ee: np.ndarray
    base_pos: np.ndarray
    base_rpy: np.ndarray
    feet: np.ndarray
    com: np.ndarray
    feet_rot: np.ndarray


class SimKinematics:
    """Forward kinematics of the simulated state with the robot's pinocchio model (own data)."""

    def __init__(self, desc: RobotDescription) -> None:
        kin = KinematicModel(desc.urdf_xml)
        f = RobotFrames(desc, kin)
        self.model = kin.model
        self.data = self.model.createData()
        self.q = pin.neutral(self.model)
        self._ee, self._base = f.ee, f.base
        self._feet = [f.feet[k] for k in FOOT_ORDER]
        self._iq = f.iq
        self._arm_iv = f.arm_iv

    def arm_manipulability(self) -> float:
        """sqrt(det(J Jᵀ)) of the EE over the arm joints at the last :meth:`frames` configuration."""
        J = pin.computeFrameJacobian(self.model, self.data, self.q, self._ee, pin.LOCAL_WORLD_ALIGNED)[
            :, self._arm_iv
        ]
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def frames(self, q_desc: np.ndarray) -> SimFrames:
        """q_desc = [base xyz, quat xyzw, joints in desc.joints order]."""
        q, model, data = self.q, self.model, self.data
        q[:7] = q_desc[:7]
        q[self._iq] = q_desc[7:]
        com = pin.centerOfMass(model, data, q, False).copy()  # runs the forward kinematics
        # Only the six frames the report needs (the model has ~80).
        ee = pin.updateFramePlacement(model, data, self._ee).translation.copy()
        base = pin.updateFramePlacement(model, data, self._base)
        feet = [pin.updateFramePlacement(model, data, fid) for fid in self._feet]
        return SimFrames(
            ee=ee,
            base_pos=base.translation.copy(),
            base_rpy=pin.rpy.matrixToRpy(base.rotation),
            feet=np.array([M.translation for M in feet]),
            com=com,
            feet_rot=np.array([M.rotation for M in feet]),
        )


def sphere_slip(dp: np.ndarray, R0: np.ndarray, R1: np.ndarray, radius: float) -> np.ndarray:
    """Part of a sphere foot's centre displacement ``dp`` (m, world) that rolling does not explain.

    A sphere of ``radius`` (m) that rolls without slipping on level ground while its
    body turns from ``R0`` to ``R1`` (world <- foot) by the rotation vector θ moves
    its centre by θ × (r ẑ) (ω × r ẑ integrated; exact for a fixed axis, first order
    otherwise, and stance rotations stay below ~0.3 rad). The remainder is sliding
    on the ground, or the foot leaving it.
    """
    th = pin.log3(R1 @ R0.T)
    return dp - radius * np.array([th[1], -th[0], 0.0])


def _slip_sq(dp: np.ndarray, R0: np.ndarray, R1: np.ndarray, radius: float) -> float:
    """Largest squared norm of :func:`sphere_slip` over k feet: dp (k, 3), R0/R1 (k, 3, 3)."""
    worst = 0.0
    for (dx, dy, dz), a, b in zip(dp.tolist(), R0, R1, strict=True):
        tx, ty, _ = pin.log3(b @ a.T).tolist()
        sx, sy = dx - radius * ty, dy + radius * tx
        worst = max(worst, sx * sx + sy * sy + dz * dz)
    return worst


@dataclass(frozen=True)
class TickInfo:
    """What the report needs of the controller's :class:`TeleopTick` (plain data, packed
    into arrays to cross to the metrics worker).

    strategy: active strategy name; finishing: it is running its exit phase.
    ee_target: (3,) EE target (m, world) or None; stance: locked feet;
    ee_halted: the EE is halted in the world (``halt:ee``); tick_us, qp_us: timings.
    """

    strategy: str
    finishing: bool
    ee_target: np.ndarray | None
    stance: tuple[str, ...]
    ee_halted: bool
    tick_us: float
    qp_us: float

    @staticmethod
    def of(tick: TeleopTick) -> TickInfo:
        """The report's part of the controller's tick record."""
        return TickInfo(
            strategy=tick.strategy,
            finishing=tick.finishing,
            ee_target=tick.ee_target,
            stance=tick.stance,
            ee_halted=tick.ee_halted,
            tick_us=tick.tick_us,
            qp_us=tick.qp_us,
        )


@dataclass
class ReplayMetrics:
    """Collects the report figures tick by tick (fed by :class:`TickInfo`, no controller access)."""

    desc: RobotDescription
    wbc: bool
    trace: IO[str] | None = None
    ticks: int = 0
    fell: bool = False
    fell_at: float | None = None
    position_violations: int = 0
    velocity_violations: int = 0
    #: A joint counts as beyond its position limit only past this (rad or m): a joint held on
    #: its limit (the simulator overshoots by ~1e-9) is not a violation.
    position_tolerance: float = 1e-4
    position_max_excess: float = 0.0
    ee_err: list[float] = field(default_factory=list)
    tick_us: list[float] = field(default_factory=list)
    qp_us: list[float] = field(default_factory=list)
    deadline_misses: int = 0
    stance_drift_max: float = 0.0
    stance_drift_by_strategy: dict[str, float] = field(default_factory=dict)
    stance_slip_max: float = 0.0
    stance_slip_by_strategy: dict[str, float] = field(default_factory=dict)
    halted_ee_drift_max: float = 0.0
    halted_ee_by_strategy: dict[str, float] = field(default_factory=dict)
    com_margin_min: float = float("inf")
    min_manipulability: float = float("inf")
    _strategy: str = ""

    def __post_init__(self) -> None:
        desc = self.desc
        self.kin = SimKinematics(desc)
        self.home_height = desc.home_base_height
        self.lower = np.array([j.lower for j in desc.joints])
        self.upper = np.array([j.upper for j in desc.joints])
        self.velocity = np.array([j.velocity for j in desc.joints])
        self.foot_radius = desc.foot_radius
        self._writer = csv.writer(self.trace) if self.trace is not None else None
        if self._writer is not None:
            self._writer.writerow(TRACE_COLUMNS)
        # Stance-foot latches, per foot in FOOT_ORDER: time it became locked (None: not
        # locked), and the latched centre and shank orientation once SETTLE_S has passed.
        # Python lists: four feet, every tick; numpy only for the batched geometry.
        self._foot_t0: list[float | None] = [None] * 4
        self._foot_latched = [False] * 4
        self._foot_p0 = np.zeros((4, 3))
        self._foot_R0 = np.zeros((4, 3, 3))
        self._stance_masks: dict[tuple[str, ...], np.ndarray] = {}
        self._ee_latch: tuple[float, np.ndarray | None] | None = None

    def update(
        self, t: float, q_desc: np.ndarray, dq_joints: np.ndarray, period_s: float, info: TickInfo
    ) -> SimFrames:
        """One tick: simulated configuration q_desc = [base xyz, quat xyzw, joints in desc order]."""
        fr = self.kin.frames(q_desc)
        self.ticks += 1
        name = info.strategy
        if name != self._strategy:  # re-latch locked frames on every strategy entry
            self._strategy = name
            self._foot_t0 = [None] * 4
            self._foot_latched = [False] * 4
            self._ee_latch = None
        # falls: base below half its home height or tipped past 60 degrees
        if not self.fell and (
            fr.base_pos[2] < 0.5 * self.home_height or max(abs(fr.base_rpy[0]), abs(fr.base_rpy[1])) > 1.05
        ):
            self.fell, self.fell_at = True, t
        qj = q_desc[7:]
        excess = max(float(np.max(self.lower - qj)), float(np.max(qj - self.upper)))
        if excess > self.position_max_excess:
            self.position_max_excess = excess
        if excess > self.position_tolerance:
            tol = self.position_tolerance
            beyond = (qj < self.lower - tol) | (qj > self.upper + tol)
            self.position_violations += int(np.count_nonzero(beyond))
        self.velocity_violations += int(np.count_nonzero(np.abs(dq_joints) > self.velocity))
        self.tick_us.append(info.tick_us)
        if info.qp_us > 0:
            self.qp_us.append(info.qp_us)
        if info.tick_us > period_s * 1e6:
            self.deadline_misses += 1
        if name.startswith("TS1") and info.ee_target is not None and not info.finishing:
            e = info.ee_target - fr.ee
            self.ee_err.append(math.sqrt(float(e @ e)) * 1e3)
        if self.wbc and name != "TS0":
            self._drift(t, name, fr, info)
        if name.startswith("TS3") and self.wbc and len(info.stance) >= 3:
            pts = fr.feet[self._stance_mask(info.stance), :2]
            self.com_margin_min = min(self.com_margin_min, signed_margin(fr.com[:2], pts) * 1e3)
        if name.startswith("TS1"):
            self.min_manipulability = min(self.min_manipulability, self.kin.arm_manipulability())
        if self._writer is not None:
            self._writer.writerow(
                [f"{t:.4f}", name]
                + [f"{v:.5f}" for v in (*fr.ee, *fr.base_pos, *fr.base_rpy)]
                + [f"{v:.5f}" for v in fr.feet.ravel()]
                + [f"{v:.5f}" for v in fr.com]
            )
        return fr

    def _stance_mask(self, stance: tuple[str, ...]) -> np.ndarray:
        mask = self._stance_masks.get(stance)
        if mask is None:
            mask = self._stance_masks[stance] = np.array([k in stance for k in FOOT_ORDER])
        return mask

    def _drift(self, t: float, name: str, fr: SimFrames, info: TickInfo) -> None:
        stance = info.stance
        t0, latched = self._foot_t0, self._foot_latched
        live: list[int] = []
        for i, k in enumerate(FOOT_ORDER):
            if k not in stance:
                t0[i], latched[i] = None, False
            elif t0[i] is None:
                t0[i] = t
            elif latched[i]:
                live.append(i)
            elif t - t0[i] >= SETTLE_S:  # latch now; measured from the next tick
                self._foot_p0[i] = fr.feet[i]
                self._foot_R0[i] = fr.feet_rot[i]
                latched[i] = True
        if live:
            dp = fr.feet[live] - self._foot_p0[live]
            d = math.sqrt(float(np.max(np.einsum("ij,ij->i", dp, dp)))) * 1e3
            sl = math.sqrt(_slip_sq(dp, self._foot_R0[live], fr.feet_rot[live], self.foot_radius)) * 1e3
            if d > self.stance_drift_max:
                self.stance_drift_max = d
            if d > self.stance_drift_by_strategy.get(name, 0.0):
                self.stance_drift_by_strategy[name] = d
            if sl > self.stance_slip_max:
                self.stance_slip_max = sl
            if sl > self.stance_slip_by_strategy.get(name, 0.0):
                self.stance_slip_by_strategy[name] = sl
        if info.ee_halted:
            if self._ee_latch is None:
                self._ee_latch = (t, None)
            t_ee, p0 = self._ee_latch
            if p0 is None:
                if t - t_ee >= SETTLE_S:
                    self._ee_latch = (t_ee, fr.ee.copy())
            else:
                e = fr.ee - p0
                d = math.sqrt(float(e @ e)) * 1e3
                self.halted_ee_drift_max = max(self.halted_ee_drift_max, d)
                self.halted_ee_by_strategy[name] = max(self.halted_ee_by_strategy.get(name, 0.0), d)
        # Not re-latched while the strategy lasts: a halt that is re-planned (TS2b's steps
        # begin and end) is measured against where the EE was first held, in the world.

    def summary(self) -> dict:
        tick = _stats(self.tick_us)
        qp = _stats(self.qp_us)
        ee = _stats(self.ee_err)
        return {
            "ticks": self.ticks,
            "fell": self.fell,
            "fell_at_s": self.fell_at,
            "joint_limit_violations": self.position_violations + self.velocity_violations,
            "joint_position_limit_violations": self.position_violations,
            "joint_velocity_limit_violations": self.velocity_violations,
            "joint_position_limit_tolerance": self.position_tolerance,
            "joint_position_limit_max_excess": self.position_max_excess,
            "ee_tracking_error_mm": {"median": ee["median"], "max": ee["max"]},
            "stance_foot_drift_mm": {
                "max": self.stance_drift_max,
                "by_strategy": dict(sorted(self.stance_drift_by_strategy.items())),
            },
            # centre displacement less the rolling of the sphere foot (see _drift)
            "stance_foot_slip_mm": {
                "max": self.stance_slip_max,
                "by_strategy": dict(sorted(self.stance_slip_by_strategy.items())),
            },
            "halted_ee_drift_mm": {
                "max": self.halted_ee_drift_max,
                "by_strategy": dict(sorted(self.halted_ee_by_strategy.items())),
            },
            "com_margin_mm": {"min": self.com_margin_min if np.isfinite(self.com_margin_min) else None},
            "tick_us": {"median": tick["median"], "p99": tick["p99"]},
            "qp_solve_us": {"median": qp["median"], "p99": qp["p99"]},
            "deadline_misses": self.deadline_misses,
            # sqrt(det(J Jᵀ)) of the simulated arm (EE Jacobian over the arm joints) during TS1
            "arm_manipulability_min": self.min_manipulability
            if np.isfinite(self.min_manipulability)
            else None,
        }


def open_trace(path: Path) -> IO[str]:
    path.parent.mkdir(parents=True, exist_ok=True)
    return open(path, "w", newline="")
