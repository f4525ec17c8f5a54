"""A vectorised MuJoCo training environment for π_LM, rsl_rl's ``VecEnv`` (rsl-rl-lib 5.5).

Each of ``num_envs`` environments is the full deployment stack of ``app/lta_m_rollout``:
MuJoCo (1 kHz PD) → Table 5.3 sensor noise → state estimator → ``LtaMController``
(BGS → [action] → Kalman → loco WBC) at 500 Hz. One env step is ``decimation`` (5)
control ticks with π_LM's action held: the thesis trained π_LM "with a training
frequency of 100 Hz" (§6.2.3) and deploys it at 500 Hz (its observation holds no past
action, so the rate can change). Table 5.2's γ = 0.99 is per policy step: at 100 Hz it
is a ~1 s horizon; stepped at 500 Hz (earlier runs here) it was 0.2 s, shorter than a
fall takes to develop.

The reward of a step is dt · Σ r_LM over its ticks (the integral of eq 6.19 over the
step, legged_gym's convention). r_LM is O(10-40) a tick; unscaled, returns were O(1e3-1e4)
and the critic (Adam, lr 1e-4, gradient norm 1) could not grow its output that far: the
value loss stayed at 1e5-1e7 for every 300-iteration run, so advantages were noise.

Observation groups: ``policy`` = normalised o_LM (the shipped policy's fixed normaliser);
``critic`` = the same plus privileged truth (base velocity in the base-yaw frame, base
height, friction coefficient, base mass offset): a privileged critic. Actions are the
network's *normalised* outputs y; ``a_LM = offset + scale · y``.

Per episode (Table 5.3): friction, base mass, Kp/Kd factors, initial joint angles
(±0.05 rad), a command schedule (v_x ~ U(0, 1.5), ω_z ~ U(−1, 1), gait from the Ch. 6 pool
[stand, trot, run, limp, amble, hop], t_acc ~ U(0, 0.5) s) and a p_cmd target every
2-4 s (eqs 6.17-6.18). Episodes end on a fall (base below 0.3 m or tilted past 0.8 rad)
or at ``max_episode_length``; ``extras["time_outs"]`` marks the latter for bootstrapping.

The environments are stepped one after the other on one thread: each step holds a QP
solve and an estimator update in Python, so ``mujoco.rollout``'s threaded physics would
not pay here (physics is ~10 % of a step); see the notes for the measured step rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from app.backends.mujoco_sim import MujocoSim
from app.backends.terrain import rough_sim_factory
from app.learning.evaluate import P_AMP_THESIS, experiment
from app.learning.imitation import GAIT_POOL, sampled_commands
from app.learning.rollout import quat_matrix
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.policies.lta_m_controller import LtaMController, SensorInputs
from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.training.randomisation import SensorNoiseSigma, sample_episode, sample_p_cmd
from lta_control.training.reward import RewardInputs, RewardWeights, reward_terms, total_reward
from lta_control.types import BaseState, ImuSample
from robots import registry
from robots.description import FOOT_ORDER


@dataclass
class EnvConfig:
    robot: str = registry.DEFAULT
    num_envs: int = 4
    episode_s: float = 10.0
    seed: int = 0
    dt: float = 0.002
    fall_height: float = 0.3
    fall_tilt: float = 0.8
    noise: SensorNoiseSigma = field(default_factory=SensorNoiseSigma)
    weights: RewardWeights = field(default_factory=RewardWeights)
    v_max: float = 1.5
    wz_max: float = 1.0
    decimation: int = 5  # control ticks per policy step (100 Hz training, §6.2.3)
    #: Fraction of episodes that run Table 6.1's own schedule instead of the sampled one
    #: (``lta_m_evaluate.experiment``: constant or sinusoidal U_cmd, the gait cycled every
    #: 2 s, the thesis' p_cmd sinusoids, which leave the arm's reach). 0: the thesis'
    #: training distribution only. Training on it is training on the benchmark's schedule
    #: (its seeds' noise and terrain stay unseen); see the notes for what it measured.
    table61_share: float = 0.0
    #: Fraction of episodes on a fractal-noise terrain (``app.backends.terrain``, the same
    #: generator and 54 % height ratio as Table 6.1's rough rows). Each such episode draws
    #: its terrain seed from ``ROUGH_SEED_BASE`` on, so evaluation's terrains (seeds 0, 1,
    #: ...) stay unseen, and every such episode walks a terrain of its own. Its friction
    #: is the episode's μ like the flat floor's (evaluation's rough floor keeps μ = 1,
    #: as the model card's table was made). 0: flat floor only.
    rough_share: float = 0.0


#: Training terrains' seeds start here (evaluation uses 0 .. a few dozen).
ROUGH_SEED_BASE = 1_000_000


class _One:
    """One environment's stack and episode state."""

    def __init__(self, cfg: EnvConfig, shell: MlpPolicy, seed: int) -> None:
        self.cfg, self.shell = cfg, shell
        self.desc = registry.get(cfg.robot)
        self.ctl = LtaMController(self.desc, None)
        self.rng = np.random.default_rng(seed)
        self.sim: MujocoSim | None = None
        self.base_body = None
        self.ws = BaseState(np.zeros(3), np.zeros(4), np.zeros(3), np.zeros(3))
        self._truth = self.ctl.kin.model.createData()
        self._q_truth = pin.neutral(self.ctl.kin.model)
        self.z_nom = self._height_above_feet(self.ctl.frames.home_q())

    def _height_above_feet(self, q: np.ndarray) -> float:
        """The base's height above its feet' mean at ``q`` (pinocchio order), m: r_stab's
        height, which reads a crouch the same on flat and rough ground (the world z of a
        base over a height field does not)."""
        f = self.ctl.frames
        pin.framesForwardKinematics(self.ctl.kin.model, self._truth, q)
        feet_z = [self._truth.oMf[f.feet[k]].translation[2] for k in FOOT_ORDER]
        return float(q[2] - np.mean(feet_z))

    def reset(self) -> np.ndarray:
        c, f, rng, ctl = self.cfg, self.ctl.frames, self.rng, self.ctl
        self.dr = sample_episode(rng)
        q0 = f.home_q()
        q0[f.iq] += rng.uniform(-0.05, 0.05, len(f.iq))
        q0_sim = np.concatenate([q0[:7], f.joints_of(q0)])
        self.terrain_seed: int | None = None  # drawn only when used (default stream unchanged)
        if c.rough_share > 0.0 and rng.random() < c.rough_share:
            self.terrain_seed = ROUGH_SEED_BASE + int(rng.integers(1_000_000))
            self.sim = sim = rough_sim_factory(self.terrain_seed)(self.desc, q0_sim)
        else:
            self.sim = sim = MujocoSim(self.desc, q0_sim)
        sim.scale_floor_friction(self.dr.friction, height_fields=True)  # the MJCF floor's μ is 1
        sim.model.body(self.desc.base_frame).mass[0] += self.dr.base_mass_offset
        ctl.reset(q0)
        self.p_nom = ctl.p_cmd.copy()
        self.est = StateEstimator(self.desc, EstimatorConfig(dt=c.dt))
        self.est.reset(q0[:3].copy(), q0[3:7].copy())
        self.commands = sampled_commands(rng, c.episode_s + 1.0, GAIT_POOL, c.v_max, c.wz_max)
        self.p_targets = [self._p_target() for _ in range(int(c.episode_s / 2) + 2)]
        self.table61 = None  # drawn only when used: the default's random stream is unchanged
        if c.table61_share > 0.0 and rng.random() < c.table61_share:
            self.table61 = experiment(str(rng.choice(["constant", "sinusoidal"])), P_AMP_THESIS)
        self.t = 0.0
        self.k = 0
        self.dq_prev = np.zeros(len(f.iq))
        self.a_prev = ctl.last_action.copy()
        self.feet_prev: np.ndarray | None = None
        return self._observe()

    def _p_target(self) -> np.ndarray:
        """A p_cmd offset from the nominal EE (eqs 6.17-6.18 about the nominal EE, radius
        0.3 m: the Table 6.1 amplitudes; the arm reaches little of the 0.8 m sphere)."""
        z_b = self.ctl.q_home[2]
        nominal = self.p_nom - [0.0, 0.0, z_b]  # base-relative
        return sample_p_cmd(self.rng, nominal, radius=0.3) - nominal

    def _observe(self) -> np.ndarray:
        c, rng, sim = self.cfg, self.rng, self.sim
        assert sim is not None
        m = sim.read()
        assert m.imu is not None and m.foot_force is not None
        n = c.noise
        imu = ImuSample(
            m.imu.gyro + n.gyro * rng.standard_normal(3), m.imu.acc + n.acc * rng.standard_normal(3)
        )
        q = m.q + n.q * rng.standard_normal(m.q.shape)
        dq = m.dq + n.dq * rng.standard_normal(m.dq.shape)
        tau = (m.tau if m.tau is not None else np.zeros(len(m.q))) + n.tau * rng.standard_normal(m.q.shape)
        contact = (m.foot_force + n.force * rng.standard_normal(4)) > sim.contact_threshold
        e = self.est.update(imu, q, dq, contact)
        ws = self.ws
        ws.position, ws.quat_xyzw, ws.lin_vel, ws.ang_vel = (
            e.base_pos,
            e.base_quat,
            e.base_lin_vel,
            e.base_ang_vel,
        )
        self.m, self.sensors = m, SensorInputs(q, dq, tau, contact)
        if self.table61 is not None:
            cmd, dp = self.table61(self.t)
        else:
            cmd, _ = self.commands(self.t)
            dp = self.p_targets[min(int(self.t / 3.0), len(self.p_targets) - 1)]
        self.cmd = cmd
        return self.ctl.observe(ws, self.sensors, cmd, self.p_nom + dp)

    def step(self, a: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        c, ctl, sim = self.cfg, self.ctl, self.sim
        assert sim is not None
        jc = ctl.apply(self.ws, self.sensors, a)
        jc.kp = jc.kp * self.dr.kp_scale
        jc.kd = jc.kd * self.dr.kd_scale
        sim.send(jc)
        sim.advance(c.dt)
        self.t += c.dt
        self.k += 1
        r, terms = self._reward(a)
        m = sim.read()
        R = quat_matrix(m.base_quat)
        fell = bool(m.base_pos[2] < c.fall_height or np.arccos(np.clip(R[2, 2], -1, 1)) > c.fall_tilt)
        timeout = self.k >= round(c.episode_s / c.dt)
        self.a_prev = a.copy()
        return self._observe(), r, fell, timeout and not fell, terms

    def privileged(self) -> np.ndarray:
        m = self.m
        R = quat_matrix(m.base_quat)
        yaw = np.arctan2(R[1, 0], R[0, 0])
        cy, sy = np.cos(yaw), np.sin(yaw)
        v = m.base_lin_vel
        return np.array(
            [
                cy * v[0] + sy * v[1],
                -sy * v[0] + cy * v[1],
                v[2],
                m.base_pos[2],
                self.dr.friction,
                self.dr.base_mass_offset,
            ]
        )

    def _reward(self, a: np.ndarray) -> tuple[float, dict]:
        ctl, m, f = self.ctl, self.m, self.ctl.frames
        acts, ref = ctl.actions, ctl.reference
        assert ref is not None
        R = quat_matrix(m.base_quat)
        yaw = np.arctan2(R[1, 0], R[0, 0])
        cy, sy = np.cos(yaw), np.sin(yaw)
        v = m.base_lin_vel
        # Foot slip from the simulator's truth (rewards may use privileged state): feet on the
        # estimated base with noisy encoders, differentiated at 500 Hz, read ~1 m/s of noise
        # (r_stab ≈ 23 per tick in the first PPO run, drowning every other term).
        qt = self._q_truth
        qt[:3], qt[3:7] = m.base_pos, m.base_quat
        qt[f.iq] = m.q
        pin.framesForwardKinematics(ctl.kin.model, self._truth, qt)
        feet = np.array([self._truth.oMf[f.feet[k]].translation for k in FOOT_ORDER])
        v_feet = np.zeros((4, 3)) if self.feet_prev is None else (feet - self.feet_prev) / self.cfg.dt
        self.feet_prev = feet
        # The feet on the estimated base (the BGS' world), from this tick's measured joints.
        # ``observe`` places only the EE frame, so each foot frame is placed here: reading
        # ``oMf`` alone gave the feet of the episode's first tick, and the foot term grew
        # with the distance walked (r_f ≈ 12 a tick by the end of a 300-iteration run).
        model = ctl.kin.model
        feet_est = np.array(
            [pin.updateFramePlacement(model, ctl._meas, f.feet[k]).translation for k in FOOT_ORDER]
        )
        dq = m.dq
        ddq = (dq - self.dq_prev) / self.cfg.dt
        self.dq_prev = dq.copy()
        M_ee = ctl._meas.oMf[f.ee]
        hips = ctl.leg_joints[::3]
        x = RewardInputs(
            ddq=ddq[ctl.obs_joints],
            tau=(m.tau if m.tau is not None else np.zeros(len(dq)))[ctl.obs_joints],
            q_ref=a[acts.q_ref],
            q_ref_prev=self.a_prev[acts.q_ref],
            dp_ref=a[acts.dp_ref],
            dp_ref_prev=self.a_prev[acts.dp_ref],
            v_b=np.array([cy * v[0] + sy * v[1], -sy * v[0] + cy * v[1], m.base_ang_vel[2]]),
            v_cmd=np.array([self.cmd.vx, self.cmd.vy, self.cmd.wz]),
            contact=self.sensors.contact,
            c_ref=ref.c_ref,
            p_feet=feet_est,
            p_feet_ref=ref.p_ref,
            v_feet=v_feet,
            omega_xy=(R.T @ m.base_ang_vel)[:2],
            up_base=R[2],
            up_des=np.array([0.0, 0.0, 1.0]),
            z=float(m.base_pos[2] - feet[:, 2].mean()),
            z_nom=self.z_nom,
            q_hip=m.q[hips] - ctl.q_home[f.iq[hips]],
            p_ee=M_ee.translation,
            p_cmd=ctl.p_cmd_world,
            rot_err=pin.log3(ctl.R_cmd_world @ M_ee.rotation.T),
        )
        terms = reward_terms(x, self.cfg.weights)
        return total_reward(terms, self.cfg.weights), terms


class LtaMVecEnv(VecEnv):
    """``num_envs`` LTA-M environments behind rsl_rl's VecEnv (CPU tensors)."""

    def __init__(self, cfg: EnvConfig, shell: MlpPolicy) -> None:
        self.cfg = cfg
        self.shell = shell
        self.num_envs = cfg.num_envs
        self.device = "cpu"
        self.envs = [_One(cfg, shell, cfg.seed * 100_003 + i) for i in range(cfg.num_envs)]
        self.num_actions = self.envs[0].ctl.actions.dim
        self.max_episode_length = round(cfg.episode_s / cfg.dt / cfg.decimation)
        self.episode_length_buf = torch.zeros(cfg.num_envs, dtype=torch.long)
        self._obs = np.stack([e.reset() for e in self.envs])
        self._priv = np.stack([e.privileged() for e in self.envs])
        self.steps = 0

    def _norm(self, obs: np.ndarray) -> np.ndarray:
        s = self.shell
        return np.clip((obs - s.obs_mean) / s.obs_std, -s.obs_clip, s.obs_clip)

    def get_observations(self) -> TensorDict:
        pol = torch.as_tensor(self._norm(self._obs), dtype=torch.float32)
        priv = torch.as_tensor(self._priv, dtype=torch.float32)
        return TensorDict(
            {"policy": pol, "critic": torch.cat([pol, priv], dim=1)}, batch_size=[self.num_envs]
        )

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        y = actions.detach().cpu().double().numpy()
        a = self.shell.act_offset + self.shell.act_scale * y
        n = self.num_envs
        rew, done, tout = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
        sums: dict[str, float] = {}
        dt, dec = self.cfg.dt, self.cfg.decimation
        for i, e in enumerate(self.envs):
            for _ in range(dec):
                obs, r, fell, timeout, terms = e.step(a[i])
                rew[i] += dt * r
                for k, v in terms.items():
                    sums[k] = sums.get(k, 0.0) + v / (n * dec)
                if fell or timeout:
                    break
            done[i], tout[i] = fell or timeout, timeout
            self.episode_length_buf[i] += 1
            if done[i]:
                obs = e.reset()
                self.episode_length_buf[i] = 0
            self._obs[i] = obs
            self._priv[i] = e.privileged()
        self.steps += n
        extras = {
            "time_outs": torch.as_tensor(tout, dtype=torch.float32),
            "log": {f"reward/{k}": v for k, v in sums.items()} | {"falls": float(np.sum(done & ~tout))},
        }
        return (
            self.get_observations(),
            torch.as_tensor(rew, dtype=torch.float32),
            torch.as_tensor(done, dtype=torch.long),
            extras,
        )
