"""Replay measurements: what the report JSON and the trace CSV contain.

Everything "simulated" is computed by pinocchio forward kinematics of the
*MuJoCo* state (joint positions and base pose by name), in the world frame,
metres/radians; targets come from the controller's IK world (the two share the
origin: the simulation starts at the IK's home configuration).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np
import pinocchio as pin

from lta_control.teleop.controller import TeleopController
from lta_control.wbc.constraints import signed_margin
from robots.description import FOOT_ORDER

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
    """World poses of the simulated robot's frames at one tick."""

    ee: np.ndarray
    base_pos: np.ndarray
    base_rpy: np.ndarray
    feet: dict[str, np.ndarray]
    com: np.ndarray
    feet_rot: dict[str, np.ndarray]  # world <- foot (shank) frame


class SimKinematics:
    """Forward kinematics of the simulated state with the controller's pinocchio model."""

    def __init__(self, ctl: TeleopController) -> None:
        self.ctl = ctl
        self.model = ctl.kin.model
        self.data = self.model.createData()
        self.q = pin.neutral(self.model)

    def arm_manipulability(self) -> float:
        """sqrt(det(J Jᵀ)) of the EE over the arm joints at the last :meth:`frames` configuration."""
        f = self.ctl.frames
        J = pin.computeFrameJacobian(self.model, self.data, self.q, f.ee, pin.LOCAL_WORLD_ALIGNED)[
            :, f.arm_iv
        ]
        return float(np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))

    def frames(self, q_desc: np.ndarray) -> SimFrames:
        """q_desc = [base xyz, quat xyzw, joints in desc.joints order]."""
        q = self.q
        q[:7] = q_desc[:7]
        q[self.ctl.frames.iq] = q_desc[7:]
        pin.framesForwardKinematics(self.model, self.data, q)
        com = pin.centerOfMass(self.model, self.data, q, False)
        f = self.ctl.frames
        Rb = self.data.oMf[f.base].rotation
        return SimFrames(
            ee=self.data.oMf[f.ee].translation.copy(),
            base_pos=self.data.oMf[f.base].translation.copy(),
            base_rpy=pin.rpy.matrixToRpy(Rb),
            feet={k: self.data.oMf[f.feet[k]].translation.copy() for k in FOOT_ORDER},
            com=np.array(com),
            feet_rot={k: self.data.oMf[f.feet[k]].rotation.copy() for k in FOOT_ORDER},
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


@dataclass
class ReplayMetrics:
    """Collects the report figures tick by tick."""

    ctl: TeleopController
    home_height: float
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    trace: IO[str] | None = None
    ticks: int = 0
    fell: bool = False
    fell_at: float | None = None
    position_violations: int = 0
    velocity_violations: int = 0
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
    _foot_latch: dict[str, tuple[float, tuple[np.ndarray, np.ndarray] | None]] = field(default_factory=dict)
    _ee_latch: tuple[float, np.ndarray | None] | None = None
    _strategy: str = ""

    def __post_init__(self) -> None:
        self.kin = SimKinematics(self.ctl)
        self._writer = csv.writer(self.trace) if self.trace is not None else None
        if self._writer is not None:
            self._writer.writerow(TRACE_COLUMNS)

    def update(self, t: float, q_desc: np.ndarray, dq_joints: np.ndarray, period_s: float) -> SimFrames:
        ctl = self.ctl
        fr = self.kin.frames(q_desc)
        self.ticks += 1
        name = ctl.strategy_name
        if name != self._strategy:  # re-latch locked frames on every strategy entry
            self._strategy = name
            self._foot_latch.clear()
            self._ee_latch = None
        # falls: base below half its home height or tipped past 60 degrees
        if not self.fell and (
            fr.base_pos[2] < 0.5 * self.home_height or np.max(np.abs(fr.base_rpy[:2])) > 1.05
        ):
            self.fell, self.fell_at = True, t
        qj = q_desc[7:]
        self.position_violations += int(np.count_nonzero((qj < self.lower) | (qj > self.upper)))
        self.velocity_violations += int(np.count_nonzero(np.abs(dq_joints) > self.velocity))
        self.tick_us.append(ctl.tick_us)
        if ctl.qp_solve_us > 0:
            self.qp_us.append(ctl.qp_solve_us)
        if ctl.tick_us > period_s * 1e6:
            self.deadline_misses += 1
        if name.startswith("TS1") and "ee" in ctl.targets and not ctl.strategy.finishing:
            self.ee_err.append(float(np.linalg.norm(ctl.targets["ee"][0] - fr.ee)) * 1e3)
        if ctl.wbc and name != "TS0":
            self._drift(t, name, fr)
        if name.startswith("TS3") and ctl.wbc:
            pts = np.array([fr.feet[k][:2] for k in ctl.stance])
            if len(pts) >= 3:
                self.com_margin_min = min(self.com_margin_min, signed_margin(fr.com[:2], pts) * 1e3)
        if name.startswith("TS1"):
            self.min_manipulability = min(self.min_manipulability, self.kin.arm_manipulability())
        if self._writer is not None:
            self._writer.writerow(
                [f"{t:.4f}", name]
                + [f"{v:.5f}" for v in (*fr.ee, *fr.base_pos, *fr.base_rpy)]
                + [f"{v:.5f}" for k in FOOT_ORDER for v in fr.feet[k]]
                + [f"{v:.5f}" for v in fr.com]
            )
        return fr

    def _drift(self, t: float, name: str, fr: SimFrames) -> None:
        ctl = self.ctl
        for k in list(self._foot_latch):
            if k not in ctl.stance:
                del self._foot_latch[k]
        r = ctl.desc.foot_radius
        for k in ctl.stance:
            t0, latch = self._foot_latch.setdefault(k, (t, None))
            if latch is None:
                if t - t0 >= SETTLE_S:
                    self._foot_latch[k] = (t0, (fr.feet[k].copy(), fr.feet_rot[k].copy()))
                continue
            p0, R0 = latch
            dp = fr.feet[k] - p0
            d = float(np.linalg.norm(dp)) * 1e3
            self.stance_drift_max = max(self.stance_drift_max, d)
            self.stance_drift_by_strategy[name] = max(self.stance_drift_by_strategy.get(name, 0.0), d)
            sl = float(np.linalg.norm(sphere_slip(dp, R0, fr.feet_rot[k], r))) * 1e3
            self.stance_slip_max = max(self.stance_slip_max, sl)
            self.stance_slip_by_strategy[name] = max(self.stance_slip_by_strategy.get(name, 0.0), sl)
        if "halt:ee" in ctl.ik.constraints:
            if self._ee_latch is None:
                self._ee_latch = (t, None)
            t0, p0 = self._ee_latch
            if p0 is None:
                if t - t0 >= SETTLE_S:
                    self._ee_latch = (t0, fr.ee.copy())
            else:
                d = float(np.linalg.norm(fr.ee - p0)) * 1e3
                self.halted_ee_drift_max = max(self.halted_ee_drift_max, d)
                self.halted_ee_by_strategy[name] = max(self.halted_ee_by_strategy.get(name, 0.0), d)
        else:
            self._ee_latch = None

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
