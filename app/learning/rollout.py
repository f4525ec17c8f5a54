"""Headless runs of the LTA-M stack in MuJoCo (walk, evaluate, imitation data).

One episode: MuJoCo (1 kHz PD) → seeded sensor noise → state estimator → LtaMController
(BGS → π_LM → Kalman → loco WBC) → PD set-points. The leg action comes from π_LM, or
from the *expert* — the model-based kinematic walker run in shadow on the same
estimate, its set-points converted to pure-PD targets (``expert_action``) — or a DAgger
mix of both; every tick can be recorded as (o_LM, expert a_LM) for behaviour cloning.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from app.backends.mujoco_sim import MujocoSim
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.policies.ee_command import ee_position_world, ee_target_world, rot_z
from lta_control.policies.kinematic_walker import KinematicWalker
from lta_control.policies.lta_m_controller import LtaMConfig, LtaMController, SensorInputs
from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.types import BaseState, ImuSample, JointCommand
from robots import registry

#: (t) -> (U_cmd, p_cmd offset from the nominal EE (3,), M_cmd frames)
CommandFn = Callable[[float], tuple[VelocityCommand, np.ndarray]]


@dataclass
class RolloutConfig:
    robot: str = registry.DEFAULT
    duration_s: float = 5.0
    seed: int = 0
    dt: float = 0.002
    beta: float = 1.0  # probability per tick that the expert's action is executed (DAgger)
    action_noise: float = 0.0  # rad, N(0, σ) on executed leg targets (DART-style)
    record: bool = False
    gyro_noise: float = 0.002
    acc_noise: float = 0.02
    encoder_noise: float = 1e-4
    friction: tuple[float, float] = (0.7, 1.0)
    fall_height: float = 0.3  # m: base below this (or tilted past fall_tilt) = fallen
    fall_tilt: float = 0.8  # rad
    sim_factory: Callable[..., MujocoSim] | None = None
    #: the loco WBC's arm posture weight (``LocoWbcConfig.arm_posture_weight``); None: its default
    arm_posture_weight: float | None = None
    log: dict = field(default_factory=dict)


def expert_action(ctl: LtaMController, cmd: JointCommand, sim_half_period: float = 0.001) -> np.ndarray:
    """The walker's set-point, velocity and feed-forward as one pure-PD leg target:
    ``q + q̇_d Δ + (τ_ff + K_d q̇_d) / K_p`` (same torque at the current state), Δp_ref = 0,
    clipped to the legs' joint range.

    The clip: a backend holds a PD target inside the joint range (``MujocoSim.send``), so a
    target beyond it runs as the limit. Unclipped, a few ticks of some episodes (bursts of
    5-14 ticks in 3 of 6 files of 35-67 k samples) gave targets of up to 131 rad, on three
    legs at once (a spike of the walker's rates or feed-forward; not traced further), and as
    labels they dominated the behaviour-cloning loss (train MSE 0.7 against 0.01).
    """
    legs = ctl.leg_joints
    a = np.zeros(ctl.actions.dim)
    kp, kd = ctl.kp[legs], ctl.kd[legs]
    dq = cmd.dq[legs]
    lo, hi = ctl.leg_range
    q_ref = cmd.q[legs] + dq * sim_half_period + (cmd.tau_ff[legs] + kd * dq) / kp
    a[ctl.actions.q_ref] = np.minimum(np.maximum(q_ref, lo), hi)
    return a


def run_episode(cfg: RolloutConfig, policy: MlpPolicy | None, commands: CommandFn) -> dict:
    """One episode; returns per-tick arrays (``obs``, ``expert`` if recorded) and the truth
    traces the evaluation scores (see ``app/learning/evaluate.py``)."""
    desc = registry.get(cfg.robot)
    rng = np.random.default_rng(cfg.seed)
    lcfg = LtaMConfig()
    if cfg.arm_posture_weight is not None:
        lcfg = replace(lcfg, wbc=replace(lcfg.wbc, arm_posture_weight=cfg.arm_posture_weight))
    ctl = LtaMController(desc, policy, lcfg)
    f = ctl.frames
    q0 = f.home_q()
    q0[f.iq] += rng.uniform(-0.02, 0.02, len(f.iq))
    q_sim = np.concatenate([q0[:7], f.joints_of(q0)])
    sim = cfg.sim_factory(desc, q_sim) if cfg.sim_factory else MujocoSim(desc, q_sim)
    friction = float(rng.uniform(*cfg.friction))
    sim.scale_floor_friction(friction)
    ctl.reset(q0)
    p_nom = ctl.p_cmd.copy()
    walker = KinematicWalker(desc) if (cfg.beta > 0.0 or cfg.record) else None
    if walker is not None:
        walker.reset(q0)
    est = StateEstimator(desc, EstimatorConfig(dt=cfg.dt))
    est.reset(q0[:3].copy(), q0[3:7].copy())
    n = round(cfg.duration_s / cfg.dt)
    obs, expert = [], []
    tr: dict[str, list] = {k: [] for k in ("t", "base_pos", "base_quat", "base_vel", "base_omega", "contact")}
    tr |= {k: [] for k in ("c_ref", "v_cmd", "p_ee", "R_ee", "p_cmd_w", "R_cmd_w", "gait")}
    tr |= {"p_cmd_true": [], "R_cmd_true": [], "arm_limit_margin": []}
    ws = BaseState(np.zeros(3), np.zeros(4), np.zeros(3), np.zeros(3))
    fell, t_fall = False, None
    arm_lim = arm_limits(ctl)
    for k in range(n):
        t = k * cfg.dt
        m = sim.read()
        assert m.imu is not None
        imu = ImuSample(
            m.imu.gyro + rng.normal(0, cfg.gyro_noise, 3), m.imu.acc + rng.normal(0, cfg.acc_noise, 3)
        )
        q_enc = m.q + rng.normal(0, cfg.encoder_noise, m.q.shape)
        e = est.update(imu, q_enc, m.dq, m.foot_contact)
        ws.position, ws.quat_xyzw, ws.lin_vel, ws.ang_vel = (
            e.base_pos,
            e.base_quat,
            e.base_lin_vel,
            e.base_ang_vel,
        )
        tau = m.tau if m.tau is not None else np.zeros(len(m.q))
        sensors = SensorInputs(q_enc, m.dq, tau, m.foot_contact)
        cmd, dp_cmd = commands(t)
        o = ctl.observe(ws, sensors, cmd, p_nom + dp_cmd)
        a_exp = expert_action(ctl, walker.step(t, ws, q_enc, cmd)) if walker is not None else None
        if a_exp is not None and (cfg.beta >= 1.0 or rng.random() < cfg.beta):
            a = a_exp.copy()
        else:
            assert policy is not None, "beta < 1 needs a policy"
            a = policy.act(o).copy()
        if cfg.action_noise > 0.0:
            a[ctl.actions.q_ref] += rng.normal(0, cfg.action_noise, ctl.actions.n_legs)
        if cfg.record:
            obs.append(o.copy())
            expert.append(a_exp)
        jc = ctl.apply(ws, sensors, a)
        sim.send(jc)
        sim.advance(cfg.dt)
        ref = ctl.reference
        _trace(tr, t, m, ctl, ref, cmd, arm_lim)
        R = quat_matrix(m.base_quat)
        if m.base_pos[2] < cfg.fall_height or np.arccos(np.clip(R[2, 2], -1, 1)) > cfg.fall_tilt:
            fell, t_fall = True, t
            break
    out = {k: np.array(v) for k, v in tr.items() if k != "gait"}
    out["gait"] = tr["gait"]
    out |= {"fell": fell, "t_fall": t_fall, "friction": friction, "qp_failures": ctl.wbc.failures}
    if cfg.record:
        out["obs"] = np.array(obs)
        out["expert"] = np.array(expert)
    return out


def quat_matrix(qxyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = qxyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def arm_limits(ctl: LtaMController) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the arm's joints, rad, in ``ctl.arm_joints``' order."""
    f = ctl.frames
    i = f.iq[ctl.arm_joints] - 7  # the limits are in pinocchio's joint order
    return f.lower[i].copy(), f.upper[i].copy()


def _trace(
    tr: dict,
    t: float,
    m,
    ctl: LtaMController,
    ref,
    cmd: VelocityCommand,
    arm_lim: tuple[np.ndarray, np.ndarray],
) -> None:
    tr["t"].append(t)
    tr["base_pos"].append(m.base_pos)
    tr["base_quat"].append(m.base_quat)
    tr["base_vel"].append(m.base_lin_vel)
    tr["base_omega"].append(m.base_ang_vel)
    tr["contact"].append(m.foot_contact)
    tr["c_ref"].append(ref.c_ref.copy())
    tr["v_cmd"].append((cmd.vx, cmd.vy, cmd.wz))
    tr["p_cmd_w"].append(ctl.p_cmd_world.copy())
    tr["R_cmd_w"].append(ctl.R_cmd_world.copy())
    # M_cmd is base-relative (x, y in the base-yaw frame; z a world height): the controller
    # places it on its *estimated* base (p_cmd_w above), the score on the true one, so that
    # the estimator's drift in the world is not counted as an EE error.
    Rb = quat_matrix(m.base_quat)
    yaw = float(np.arctan2(Rb[1, 0], Rb[0, 0]))
    if ctl.theta_cmd is None:
        p_t, R_t = ee_target_world(ctl.p_cmd, m.base_pos, yaw, origin=ctl.config.pointing_origin)
    else:
        p_t, R_t = ee_position_world(ctl.p_cmd, m.base_pos, yaw), rot_z(yaw) @ ctl.theta_cmd
    tr["p_cmd_true"].append(p_t)
    tr["R_cmd_true"].append(R_t)
    tr["gait"].append(ref.gait.value if not ref.kappa else "transition")
    # How close the arm's measured joints are to their limits (rad; the nearest one): an arm
    # held at its limits stops moving, and a run can then fall less for that reason alone.
    qa = m.q[ctl.arm_joints]
    tr["arm_limit_margin"].append(float(min(np.min(qa - arm_lim[0]), np.min(arm_lim[1] - qa))))
    # The EE pose from the *measured* joints on the true base (what a tracker would see).
    kin, f = ctl.kin, ctl.frames
    qm = ctl._qm.copy()
    qm[:3], qm[3:7] = m.base_pos, m.base_quat
    qm[f.iq] = m.q
    pin.framesForwardKinematics(kin.model, ctl._meas, qm)
    M = ctl._meas.oMf[f.ee]
    tr["p_ee"].append(M.translation.copy())
    tr["R_ee"].append(M.rotation.copy())


def constant_commands(v: float, gait: Gait = Gait.trot) -> CommandFn:
    cmd = VelocityCommand(v, 0.0, 0.0, gait)
    zero = np.zeros(3)
    return lambda t: (cmd if t > 0.5 else VelocityCommand(0.0, 0.0, 0.0, Gait.stand), zero)
