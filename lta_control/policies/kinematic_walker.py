"""Model-based walking on the IK-WBC: BGS contact schedule and footholds as foot tasks.

The non-learned stand-in for the locomotion policy π_L of thesis Ch. 5: like π_L it
turns the gait scheduler's references β_L (contact states and foot positions) into
joint set-points q* for the PD loop (eq 5.1); here an IK-WBC solve (eq 3.1) does it.

Per tick (500 Hz):

* the IK model's floating base is pulled toward the *estimated* base pose at a slow
  rate (``base_feedback`` = 0.5 % of the error per tick, τ ≈ 0.4 s); the joints stay
  the IK's own smooth set-points. All plans (footholds, base target, stance holds)
  live in the IK model's world, so they stay consistent with the joint set-points;
* the scheduler (BGS) advances and gives c_ref, swing-foot references and footholds
  (Raibert, velocity feedback from the estimate);
* stance feet (c_ref = 1) are high-weight position tasks held where the IK's foot
  touched down; swing feet are low-weight tasks on the BGS swing trajectory
  (position + velocity feed-forward);
* the base tracks the commanded twist plus a velocity feedback term
  ``k_v (v_cmd − v_est)`` (the PD-driven body otherwise outruns the plan by ~15 %
  at 0.8 m/s): position target integrated on a short leash, height at the nominal
  stance height, roll and pitch level, yaw integrated;
* the base's roll and pitch targets lean against the measured roll and pitch rates
  (``attitude_damping``, see below);
* the arm is welded to the base (6-DoF halt relative to the base frame, eq 3.12):
  it holds its pose while walking;
* a quasi-static gravity feed-forward over the planned stance feet is added to the PD.

Why the slow base feedback (measured on b1_z1, trot 0.5 m/s, 7 s, ground-truth
state): with the IK base reset to the measured one every tick (the teleop
controller's choice) the attitude error is re-commanded every tick and integrates
in the joint set-points — a 1 Hz roll rocking, max roll 0.23 rad, and falls for
base gains ≥ 200 1/s. Pulled in at 0.5 %/tick: max roll 0.046 rad, median speed
error 0.035 m/s; 2 %/tick overshoots the speed by 0.08 m/s; 10 %/tick: max roll 0.071 rad.
The k_v correction is clipped to ±0.15 m/s: unbounded, a body lagging in a gait
transition made it double the demand and the robot surged to 2.6 m/s at a 1.2 m/s
command (bench/gait_transitions.py, 1 m/s² ramps). Feet commanded 1-2 cm
into the ground at touchdown (to land a lagging swing foot on time) made it worse
(max roll 0.23-0.47 rad, one fall), so footholds stay on the ground plane. The BGS
starts each swing from its own touchdown target, not from this walker's hold; feeding
the hold back (so the swing starts at the real foot) looked right but measured worse
(bench/gait_transitions.py, 0.4 m/s²: bio 90 % → 30 % success, fixed trot at 1 m/s²
100 % → 70 %), so it is not done.

Attitude damping (not in the thesis). The base's roll and pitch target is level, and the
slow base pull-in means the real body's tilt only reaches the set-points through the
legs' PD springs. Table 5.1's amble stands on two same-side feet for 40 % of each cycle
(φ ∈ [0.30, 0.50] left, [0.80, 1.0] right); in it the body rolled in a slow (~0.5 Hz)
growing oscillation and fell over in 5-7 s at every speed tried (0.3, 0.75 m/s; seeds
0-3). Tilting the base target by −k·ω (ω: measured roll/pitch rate, body frame) damps
that mode. Measured (8 s ramps, seeds 0-3): with k = 0.05 s no amble falls (max roll
0.80 → 0.09 rad), trot's max roll 0.08 → 0.065 rad with its speed error within
±0.005 m/s and its stride CV 0.11 → 0.09 (0.5 m/s); k = 0.1 s damps more but raised the
trot's stride CV to 0.14. In Table 6.1's runs (legs as pure-PD targets, arm moving),
k = 0.05 kept the falls at 9 of 24 (seeds 0-5) where k = 0.1 raised them to 15. A tilt
against the angle itself (k_p = 1) also held the amble but doubled the bound's error.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import (
    GaitReference,
    GaitScheduler,
    PlanarBaseState,
    SchedulerConfig,
    VelocityCommand,
)
from lta_control.model.robot_frames import RobotFrames
from lta_control.types import BaseState, JointCommand
from lta_control.wbc.constraints import HaltConstraint
from lta_control.wbc.errors import InfeasibleQPError
from lta_control.wbc.feedforward import GravityFeedForward
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.solver import JointLimits, WholeBodyIK
from lta_control.wbc.tasks import FrameTask, JointTask
from robots.description import FOOT_ORDER, RobotDescription

_POS = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class WalkerConfig:
    """Gains (1/s, eq 3.9), weights (eq 3.6) and limits of the walking controller."""

    dt: float = 0.002
    base_gain: float = 150.0
    w_base: float = 1.0
    foot_gain: float = 100.0
    w_stance: float = 100.0
    w_swing: float = 3.0
    w_joint: float = 0.02
    base_leash: float = 0.05  # m: the integrated base target stays this close to the estimate
    # |v_xy| m/s, |ω_z| rad/s command caps: 1.5 m/s trot was measured stable (ramps at
    # 0.4 and 1.0 m/s², 10 seeds each); beyond that nothing was tested.
    max_speed: tuple[float, float] = (1.5, 0.8)
    # Raibert feedback gain as a multiple of the capture-point gain sqrt(h/g): 0.5 from the
    # sweep (0 / 0.5 / 1 / 2 at 0.5 m/s trot: max roll 0.28 / 0.09 / - / 0.65 rad).
    foothold_feedback: float = 0.5
    base_feedback: float = 0.005
    velocity_feedback: float = 1.0
    velocity_feedback_limit: float = 0.15  # m/s (rad/s: twice this)
    #: s: the base target tilts against the measured roll and pitch rates (body frame) by
    #: this times the rate (0: off). See the module docstring ("attitude damping").
    attitude_damping: float = 0.05
    scheduler: dict = field(default_factory=dict)  # SchedulerConfig overrides (method, ...)


class KinematicWalker:
    """Walks a legged manipulator with the IK-WBC following the BGS."""

    def __init__(self, desc: RobotDescription, config: WalkerConfig | None = None, gait: Gait = Gait.stand):
        self.desc = desc
        self.config = cfg = config or WalkerConfig()
        self.kin = KinematicModel(desc.urdf_xml)
        self.frames = f = RobotFrames(desc, self.kin)
        self.ik = WholeBodyIK(self.kin, JointLimits(f.lower, f.upper, f.velocity), cfg.dt)
        self.feedforward = GravityFeedForward(self.kin)
        self.q = f.home_q()
        self.kin.update(self.q)
        self.joint_task = JointTask(self.kin, cfg.w_joint, 0.0, None)
        self.ik.add_task(self.joint_task)
        self.base_task = FrameTask(
            self.kin, desc.base_frame, np.ones(6) * cfg.w_base, cfg.base_gain, name="base"
        )
        self.ik.add_task(self.base_task)
        self.arm_weld: HaltConstraint | None = None
        self._weld_arm()
        self.foot_tasks = [
            FrameTask(self.kin, desc.foot_frames[k], _POS * cfg.w_stance, cfg.foot_gain, name=f"foot:{k}")
            for k in FOOT_ORDER
        ]
        for t in self.foot_tasks:
            self.ik.add_task(t)
        pb = self.kin.placement(f.base).translation.copy()
        feet = np.array([self.kin.placement(f.feet[k]).translation for k in FOOT_ORDER])
        self.nominal_height = float(pb[2])
        leg = [self.kin.placement(f.feet[k]).translation - pb for k in FOOT_ORDER]
        self.max_leg_length = max_leg_length(self.kin, f)
        sched = SchedulerConfig(
            dt=cfg.dt,
            max_leg_length=self.max_leg_length,
            hip_height=self.nominal_height,
            nominal_base_height=self.nominal_height,
            nominal_feet=tuple((float(v[0]), float(v[1])) for v in leg),
            ground_z=float(np.mean(feet[:, 2])),
            foothold_feedback=cfg.foothold_feedback,
            **{"froude_filter_s": 0.2, **cfg.scheduler},
        )
        self.scheduler = GaitScheduler(sched, feet, gait)
        self.hold = feet.copy()  # stance-foot hold positions, world, m
        self._swinging = np.zeros(4, dtype=bool)
        self._q_meas = pin.neutral(self.kin.model)
        self._meas_data = self.kin.model.createData()
        self.base_ref = pb.copy()
        self.yaw_ref = 0.0
        self.qp_failures = 0
        self.command = VelocityCommand(0.0, 0.0, 0.0, Gait.stand)
        self.dq = np.zeros(self.kin.nv)
        self.tick_us = 0.0
        self.reference: GaitReference | None = None
        self._w_stance = _POS * cfg.w_stance
        self._w_swing = _POS * cfg.w_swing
        self._zero6 = np.zeros(6)
        self._v6 = np.zeros(6)
        self._eye = np.eye(3)

    def _weld_arm(self) -> None:
        """Lock the EE to the base where it is now (6-DoF halt relative to the base, eq 3.12)."""
        d = self.desc
        self.arm_weld = self.ik.replace_constraint(
            self.arm_weld,
            HaltConstraint(self.kin, d.ee_frame, np.ones(6, bool), relative_to=d.base_frame, name="ee@base"),
        )

    def reset(self, q: np.ndarray) -> None:
        """Start from configuration q (pinocchio order) standing, targets where the robot is.

        The arm is welded to the base in its pose at q (teleop may have moved it); feet
        the IK has above the ground are held on the ground.
        """
        self.q = q.copy()
        self.kin.update(self.q)
        self._weld_arm()
        M = self.kin.placement(self.frames.base)
        self.base_ref = M.translation.copy()
        self.yaw_ref = float(np.arctan2(M.rotation[1, 0], M.rotation[0, 0]))
        self.hold = self.ik_feet()
        np.minimum(self.hold[:, 2], self.scheduler.config.ground_z, out=self.hold[:, 2])
        self._swinging[:] = False
        self.qp_failures = 0
        self.joint_task.dq_prev = np.zeros(self.kin.nv)
        self.reference = None
        self.scheduler = GaitScheduler(self.scheduler.config, self.hold, Gait.stand)
        self.command = VelocityCommand(0.0, 0.0, 0.0, Gait.stand)
        self.dq = np.zeros(self.kin.nv)
        for i, task in enumerate(self.foot_tasks):
            task.set_weights(self._w_stance)
            task.set_target(self.hold[i], self._eye, self._zero6)

    def measured_feet(self, state: BaseState, q_joints: np.ndarray) -> np.ndarray:
        """(4, 3) world foot positions by leg kinematics on the given base pose, m."""
        q = self._q_meas
        q[:3], q[3:7] = state.position, state.quat_xyzw
        q[self.frames.iq] = q_joints
        pin.framesForwardKinematics(self.kin.model, self._meas_data, q)
        return np.array([self._meas_data.oMf[self.frames.feet[k]].translation for k in FOOT_ORDER])

    def ik_base_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """World linear (m/s) and angular (rad/s) base velocity of the last IK solve.

        The stand-in for a measurement when there is none (IK-only runs): zero would
        make the velocity feedback push by its full clip every tick.
        """
        R = self.kin.placement(self.frames.base).rotation
        return R @ self.dq[:3], R @ self.dq[3:6]

    def ik_feet(self) -> np.ndarray:
        """(4, 3) foot positions of the IK model (its world), m."""
        return np.array([self.kin.placement(self.frames.feet[k]).translation for k in FOOT_ORDER])

    def step(self, t: float, state: BaseState, q_joints: np.ndarray, cmd: VelocityCommand) -> JointCommand:
        """One 500 Hz tick: command U_cmd (body-yaw frame) → PD set-points."""
        t0 = time.perf_counter()
        cfg = self.config
        a = cfg.base_feedback
        if a >= 1.0:
            self.q[:3], self.q[3:7] = state.position, state.quat_xyzw
        else:
            M_ik = pin.XYZQUATToSE3(self.q[:7])
            M_meas = pin.XYZQUATToSE3(np.concatenate([state.position, state.quat_xyzw]))
            self.q[:7] = pin.SE3ToXYZQUAT(M_ik * pin.exp6(a * pin.log6(M_ik.inverse() * M_meas)))
        self.kin.update(self.q)
        # Plans live in the IK model's world (its base = the estimate pulled in at rate a).
        M = self.kin.placement(self.frames.base)
        pb, R = M.translation, M.rotation
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        cmd = _capped(cmd, cfg.max_speed)
        self.command = cmd  # what the walker tracks (capped), for reports
        ref = self.scheduler.update(cmd, PlanarBaseState(pb, yaw, state.lin_vel, float(state.ang_vel[2])))
        self.reference = ref
        # Base target: integrate the command in the target-yaw frame, leashed to the estimate.
        c, s = np.cos(self.yaw_ref), np.sin(self.yaw_ref)
        vx, vy = c * cmd.vx - s * cmd.vy, s * cmd.vx + c * cmd.vy
        kv, lim = cfg.velocity_feedback, cfg.velocity_feedback_limit
        vx += float(np.clip(kv * (vx - float(state.lin_vel[0])), -lim, lim))
        vy += float(np.clip(kv * (vy - float(state.lin_vel[1])), -lim, lim))
        wz = cmd.wz + float(np.clip(kv * (cmd.wz - float(state.ang_vel[2])), -2.0 * lim, 2.0 * lim))
        self.base_ref[0] += vx * cfg.dt
        self.base_ref[1] += vy * cfg.dt
        self.yaw_ref += wz * cfg.dt
        dx, dy = self.base_ref[0] - pb[0], self.base_ref[1] - pb[1]
        d = float(np.hypot(dx, dy))
        if d > cfg.base_leash:
            self.base_ref[0] = pb[0] + dx * cfg.base_leash / d
            self.base_ref[1] = pb[1] + dy * cfg.base_leash / d
        yaw_err = float(np.arctan2(np.sin(self.yaw_ref - yaw), np.cos(self.yaw_ref - yaw)))
        if abs(yaw_err) > 0.2:
            self.yaw_ref = yaw + float(np.clip(yaw_err, -0.2, 0.2))
        self.base_ref[2] = self.nominal_height
        v6 = self._v6
        v6[0], v6[1], v6[5] = vx, vy, wz
        R_ref = _rz(self.yaw_ref)
        if cfg.attitude_damping > 0.0:
            R_ref = R_ref @ _tilt_against(state, cfg.attitude_damping)
        self.base_task.set_target(self.base_ref, R_ref, v6)
        # Feet: stance held at the measured touchdown point, swing on the BGS trajectory.
        feet = None
        stance_fids = []
        for i, task in enumerate(self.foot_tasks):
            if ref.c_ref[i]:
                if self._swinging[i]:
                    if feet is None:
                        feet = self.measured_feet(state, q_joints) if a >= 1.0 else self.ik_feet()
                    self.hold[i] = feet[i]
                    self.hold[i, 2] = min(feet[i, 2], self.scheduler.config.ground_z)
                    self._swinging[i] = False
                    task.set_weights(self._w_stance)
                task.set_target(self.hold[i], self._eye, self._zero6)
                stance_fids.append(self.frames.feet[FOOT_ORDER[i]])
            else:
                if not self._swinging[i]:
                    self._swinging[i] = True
                    task.set_weights(self._w_swing)
                v = np.zeros(6)
                v[:3] = ref.v_ref[i]
                task.set_target(ref.p_ref[i].copy(), self._eye, v)
        try:
            dq = self.ik.solve()
        except InfeasibleQPError:
            # Hold the last safe command: zero joint velocity, set-points unchanged.
            self.qp_failures += 1
            dq = np.zeros(self.kin.nv)
        self.joint_task.dq_prev = dq
        self.dq = dq
        tau = self.feedforward.torques(self.q, stance_fids)
        self.q = self.kin.integrate(self.q, dq, cfg.dt)
        f = self.frames
        out = JointCommand(q=f.joints_of(self.q), dq=dq[f.iv], tau_ff=tau[f.iv - 6], kp=f.kp, kd=f.kd)
        self.tick_us = (time.perf_counter() - t0) * 1e6
        return out


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _tilt_against(state: BaseState, k_s: float) -> np.ndarray:
    """Rotation by −k_s·(ω_x, ω_y) about the body's x and y axes (ω: the measured base
    rate in the body frame, rad/s; k_s in s): small, so the x-then-y order does not matter."""
    x, y, z, w = state.quat_xyzw.tolist()
    wx, wy, wz = state.ang_vel.tolist()
    # body-frame rate ω_b = Rᵀ ω_world, the first two rows of Rᵀ written out
    bx = (1 - 2 * (y * y + z * z)) * wx + 2 * (x * y + z * w) * wy + 2 * (x * z - y * w) * wz
    by = 2 * (x * y - z * w) * wx + (1 - 2 * (x * x + z * z)) * wy + 2 * (y * z + x * w) * wz
    return pin.exp3(np.array([-k_s * bx, -k_s * by, 0.0]))


def _capped(cmd: VelocityCommand, caps: tuple[float, float]) -> VelocityCommand:
    v = float(np.hypot(cmd.vx, cmd.vy))
    k = min(1.0, caps[0] / v) if v > 0.0 else 1.0
    wz = float(np.clip(cmd.wz, -caps[1], caps[1]))
    if k == 1.0 and wz == cmd.wz:
        return cmd
    return VelocityCommand(cmd.vx * k, cmd.vy * k, wz, cmd.gait)


def max_leg_length(kin: KinematicModel, f: RobotFrames) -> float:
    """Hip-to-foot distance with the knee straight (h of the Froude number, eq 4.2), m.

    Computed from the kinematic tree: thigh-joint → calf-joint → foot distances of the
    first leg (the thesis' "maximum leg length").
    """
    leg = f.leg_iv[FOOT_ORDER[0]]
    model, data = kin.model, kin.data
    joints = [j for j in range(2, model.njoints) if model.idx_vs[j] in leg]
    hip, thigh, calf = joints[0], joints[1], joints[2]
    del hip
    p_thigh = data.oMi[thigh].translation
    p_calf = data.oMi[calf].translation
    p_foot = kin.placement(f.feet[FOOT_ORDER[0]]).translation
    return float(np.linalg.norm(p_calf - p_thigh) + np.linalg.norm(p_foot - p_calf))
