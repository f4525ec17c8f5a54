"""The LTA-M control path at 500 Hz (thesis Fig. 6.2, §6.2.1): BGS → π_LM → Kalman filter
→ loco-manipulation IK-WBC → PD set-points.

Per tick, from the state estimate (never the simulator's truth) and the sensors:

1. the BGS advances with U_cmd and gives β_L;
2. o_LM is assembled (``lta_m_layout``) and π_LM gives ``a_LM = [q_ref, Δp_ref]``;
3. ``p_cmd + Δp_ref`` (M_cmd frame: base-yaw x, y, world z) is smoothed by the Kalman
   filter into ``p_filt^ref`` and taken to the world; θ_cmd points the EE at p_cmd
   (eqs 6.4-6.8);
4. the loco-manipulation WBC (eqs 6.9-6.16) turns q_ref and the EE target into joint
   set-points for the PD (legs Kp 300 / Kd 8, Z1 arm Kp 600 / Kd 12, §6.2.1; the PD runs
   at 1 kHz in the backend).

The legs get pure PD targets (no velocity or torque feed-forward): π_LM's q_ref is a PD
target, as π_L's q* is in eq 5.1. The arm gets the IK's rates as q̇_d.

``observe`` and ``apply`` are split so that training and imitation can put another
action (an expert's, an exploring policy's) between them; ``step`` chains them with π_LM.
"""

from __future__ import annotations

import math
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
from lta_control.policies.ee_command import ee_position_world, ee_target_world, rot_z
from lta_control.policies.ee_reference_filter import EeReferenceFilter, ReferenceFilterConfig
from lta_control.policies.lta_m_layout import (
    ActionLayout,
    ObservationInputs,
    ObservationLayout,
    build_observation,
)
from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.types import BaseState, JointCommand
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.loco_manipulation import LocoManipulationWbc, LocoWbcConfig
from robots.description import FOOT_ORDER, RobotDescription


@dataclass(frozen=True)
class PdGains:
    """§6.2.1: B1 legs Kp 300 N m/rad, Kd 8 N m s/rad; Z1 arm Kp 600, Kd 12."""

    leg_kp: float = 300.0
    leg_kd: float = 8.0
    arm_kp: float = 600.0
    arm_kd: float = 12.0


@dataclass(frozen=True)
class LtaMConfig:
    dt: float = 0.002
    wbc: LocoWbcConfig = field(default_factory=LocoWbcConfig)
    gains: PdGains = field(default_factory=PdGains)
    kalman: ReferenceFilterConfig = field(default_factory=ReferenceFilterConfig)
    max_dp_ref: float = 0.1  # m: |Δp_ref| per axis is clipped to this
    pointing_origin: tuple[float, float, float] = (0.0, 0.0, 0.64)  # base-yaw frame, m (ee_command)
    scheduler: dict = field(default_factory=dict)  # SchedulerConfig overrides


@dataclass
class SensorInputs:
    """One tick's measurements beside the estimate: joints in description order."""

    q: np.ndarray  # rad (encoders)
    dq: np.ndarray  # rad/s
    tau: np.ndarray  # N m (last applied)
    contact: np.ndarray  # (4,) bool


def bgs_for(kin: KinematicModel, frames: RobotFrames, q_home: np.ndarray, **overrides) -> SchedulerConfig:
    """The BGS geometry of a robot at its home pose (same as the kinematic walker's)."""
    from lta_control.policies.kinematic_walker import max_leg_length

    kin.update(q_home)
    pb = kin.placement(frames.base).translation.copy()
    feet = np.array([kin.placement(frames.feet[k]).translation for k in FOOT_ORDER])
    h = float(pb[2])
    args = {
        "max_leg_length": max_leg_length(kin, frames),
        "hip_height": h,
        "nominal_base_height": h,
        "nominal_feet": tuple((float(v[0] - pb[0]), float(v[1] - pb[1])) for v in feet),
        "ground_z": float(np.mean(feet[:, 2])),
        "foothold_feedback": 0.5,
        "froude_filter_s": 0.2,
    }
    return SchedulerConfig(**{**args, **overrides})


class LtaMController:
    """π_LM + Kalman filter + loco-manipulation WBC for one robot (see the module docstring)."""

    def __init__(self, desc: RobotDescription, policy: MlpPolicy | None, config: LtaMConfig | None = None):
        self.desc = desc
        self.config = cfg = config or LtaMConfig()
        self.kin = KinematicModel(desc.urdf_xml)
        self.frames = f = RobotFrames(desc, self.kin)
        self.wbc = LocoManipulationWbc(self.kin, f, cfg.wbc)
        names = [j.name for j in desc.joints]
        self.obs_joints = np.array([i for i, n in enumerate(names) if n != desc.gripper_joint])
        self.leg_joints = np.array([names.index(n) for n in desc.leg_joints])
        self.arm_joints = np.array([names.index(n) for n in desc.arm_joints])
        #: (lower, upper) position limits of the leg joints, rad, in ``leg_joints`` order
        self.leg_range = (
            np.array([desc.joints[i].lower for i in self.leg_joints]),
            np.array([desc.joints[i].upper for i in self.leg_joints]),
        )
        self.layout = ObservationLayout(len(self.obs_joints))
        self._obs_s, self._leg_s = _as_slice(self.obs_joints), _as_slice(self.leg_joints)  # per-tick views
        self.actions = ActionLayout(len(self.leg_joints))
        if policy is not None and (policy.obs_dim, policy.act_dim) != (self.layout.dim, self.actions.dim):
            raise ValueError(
                f"policy is {policy.obs_dim}→{policy.act_dim}, {desc.name} needs "
                f"{self.layout.dim}→{self.actions.dim}"
            )
        self.policy = policy
        self.q_home = f.home_q()
        self.sched_config = bgs_for(self.kin, f, self.q_home, dt=cfg.dt, **cfg.scheduler)
        self.kalman = EeReferenceFilter(cfg.kalman)
        kp, kd = f.kp.copy(), f.kd.copy()
        g = cfg.gains
        kp[self.leg_joints], kd[self.leg_joints] = g.leg_kp, g.leg_kd
        kp[self.arm_joints], kd[self.arm_joints] = g.arm_kp, g.arm_kd
        self.kp, self.kd = kp, kd
        self._meas = self.kin.model.createData()
        self._qm = pin.neutral(self.kin.model)
        self.obs = np.zeros(self.layout.dim)
        self._rot_key: list[float] | None = None
        self._rot: tuple[np.ndarray, float] = (np.eye(3), 0.0)
        self.tick_us = 0.0
        self.reset(self.q_home)

    def reset(
        self, q: np.ndarray, p_cmd: np.ndarray | None = None, theta_cmd: np.ndarray | None = None
    ) -> None:
        """Start standing at configuration ``q`` (pinocchio order).

        ``p_cmd``: M_cmd's position (M_cmd frames; default: the EE at q). ``theta_cmd``:
        M_cmd's orientation, a (3, 3) rotation in the base-yaw frame B{yaw} held through
        the run (teleop's TS4 holds the EE's pose this way); None: the pointing
        orientation of eqs 6.4-6.8 (what π_LM was trained and evaluated with).
        """
        self.q = q.copy()
        self.kin.update(self.q)
        feet = np.array([self.kin.placement(self.frames.feet[k]).translation for k in FOOT_ORDER])
        self.scheduler = GaitScheduler(self.sched_config, feet, Gait.stand)
        self.reference: GaitReference | None = None
        self.command = VelocityCommand(0.0, 0.0, 0.0, Gait.stand)
        self.p_cmd = self.nominal_p_cmd(q) if p_cmd is None else np.asarray(p_cmd, float).copy()
        self.theta_cmd = None if theta_cmd is None else np.asarray(theta_cmd, float).copy()
        self.kalman.reset(self.p_cmd)
        self._p_ee_rel_prev: np.ndarray | None = None
        self.dq = np.zeros(self.kin.nv)
        self.last_action = np.zeros(self.actions.dim)
        self.last_action[self.actions.q_ref] = self.q[self.frames.iq[self.leg_joints]]
        self.p_ref_world = np.zeros(3)
        self.p_cmd_world = np.zeros(3)
        self.R_cmd_world = np.eye(3)
        self.wbc.failures = 0

    def nominal_p_cmd(self, q: np.ndarray) -> np.ndarray:
        """p_cmd of the EE at configuration q: [x, y] base-yaw frame, z world (M_cmd frames)."""
        self.kin.update(q)
        pe = self.kin.placement(self.frames.ee).translation
        M = self.kin.placement(self.frames.base)
        yaw = float(np.arctan2(M.rotation[1, 0], M.rotation[0, 0]))
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy = pe[0] - M.translation[0], pe[1] - M.translation[1]
        return np.array([c * dx + s * dy, -s * dx + c * dy, pe[2]])

    # -- the tick --------------------------------------------------------------------------
    def _base_rotation(self, est: BaseState) -> tuple[np.ndarray, float]:
        """(R world <- base, yaw) of the estimate; ``apply`` reuses ``observe``'s when the
        orientation is the same (one conversion per tick)."""
        key = est.quat_xyzw.tolist()
        if key != self._rot_key:
            x, y, z, w = key
            R = pin.Quaternion(w, x, y, z).toRotationMatrix()
            self._rot = (R, math.atan2(float(R[1, 0]), float(R[0, 0])))
            self._rot_key = key
        return self._rot

    def observe(
        self, est: BaseState, sensors: SensorInputs, cmd: VelocityCommand, p_cmd: np.ndarray
    ) -> np.ndarray:
        """Advance the BGS and build o_LM (returned; reused next tick)."""
        self.command = cmd
        self.p_cmd = np.asarray(p_cmd, dtype=float)
        R, yaw = self._base_rotation(est)
        ref = self.scheduler.update(
            cmd, PlanarBaseState(est.position, yaw, est.lin_vel, float(est.ang_vel[2]))
        )
        self.reference = ref
        qm = self._qm
        qm[:3], qm[3:7] = est.position, est.quat_xyzw
        qm[self.frames.iq] = sensors.q
        pin.forwardKinematics(self.kin.model, self._meas, qm)  # and the one frame needed:
        p_ee = pin.updateFramePlacement(self.kin.model, self._meas, self.frames.ee).translation
        rel = R.T @ (p_ee - est.position)
        if self._p_ee_rel_prev is None:
            self._p_ee_rel_prev = rel.copy()
        dp_rel = (rel - self._p_ee_rel_prev) / self.config.dt
        self._p_ee_rel_prev = rel
        x = ObservationInputs(
            c_ref=ref.c_ref,
            p_ref_world=ref.p_ref,
            base_pos=est.position,
            R_base=R,
            q=sensors.q[self._obs_s],
            dq=sensors.dq[self._obs_s],
            tau=sensors.tau[self._obs_s],
            omega_world=est.ang_vel,
            v_world=est.lin_vel,
            z=float(est.position[2] - self.sched_config.ground_z),
            contact=sensors.contact,
            v_cmd=np.array([cmd.vx, cmd.vy, cmd.wz]),
            p_ee_world=p_ee,
            v_ee_world=est.lin_vel + R @ dp_rel,
        )
        return build_observation(self.layout, x, self.obs)

    def apply(self, est: BaseState, sensors: SensorInputs, action: np.ndarray) -> JointCommand:
        """a_LM → Kalman filter → loco WBC → PD set-points (description order)."""
        a = self.actions
        self.last_action[:] = action
        lim = self.config.max_dp_ref
        dp = np.minimum(np.maximum(action[a.dp_ref], -lim), lim)  # np.clip's call costs 3x
        p_filt = self.kalman.update(self.p_cmd + dp)
        _, yaw = self._base_rotation(est)
        p_w = ee_position_world(p_filt, est.position, yaw)
        if self.theta_cmd is None:
            self.p_cmd_world, R_cmd = ee_target_world(
                self.p_cmd, est.position, yaw, origin=self.config.pointing_origin
            )
        else:
            self.p_cmd_world = ee_position_world(self.p_cmd, est.position, yaw)
            R_cmd = rot_z(yaw) @ self.theta_cmd
        self.p_ref_world, self.R_cmd_world = p_w, R_cmd
        q = self.q
        q[:3], q[3:7] = est.position, est.quat_xyzw
        dq = self.wbc.solve(q, action[a.q_ref], sensors.dq[self._leg_s], p_w, R_cmd)
        self.dq = dq
        self.q = self.kin.integrate(q, dq, self.config.dt)
        f = self.frames
        q_set = f.joints_of(self.q)
        dq_set = dq[f.iv]
        dq_set[self._leg_s] = 0.0
        return JointCommand(q=q_set, dq=dq_set, tau_ff=np.zeros(len(q_set)), kp=self.kp, kd=self.kd)

    def step(
        self, est: BaseState, sensors: SensorInputs, cmd: VelocityCommand, p_cmd: np.ndarray
    ) -> JointCommand:
        """One 500 Hz tick with π_LM."""
        if self.policy is None:
            raise ValueError("LtaMController.step: no policy (use observe/apply with an action)")
        t0 = time.perf_counter()
        obs = self.observe(est, sensors, cmd, p_cmd)
        out = self.apply(est, sensors, self.policy.act(obs))
        self.tick_us = (time.perf_counter() - t0) * 1e6
        return out


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a contiguous increasing run (a view, no copy, per tick)."""
    i0 = int(idx[0])
    if np.array_equal(idx, np.arange(i0, i0 + len(idx))):
        return slice(i0, i0 + len(idx))
    return idx
