"""``lta-console dataset replay DIR --episode N``: a recorded episode's actions, replayed
into the simulator open loop, against the recorded states.

The robot starts from the episode's first observation (joints and base pose, at rest as
every recorded episode starts). Action ``k`` was sent at the tick after observation ``k``
(``frame_sink``); between two such ticks the set-points and feed-forward torques are
interpolated linearly in time (the set-point velocity is their slope), with the robot's
own PD gains. Each frame's state is sampled as it was recorded (the first tick end at or
after ``k / fps``) and compared with the recording: joint position error (rad), base and
EE position error (m).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from app.backends.mujoco_sim import MujocoSim
from app.dataset import layout
from app.loop.clocks import SimClock
from app.loop.runner import ControlLoop, TickRecord
from lta_control.types import JointCommand, MeasuredState
from robots import registry

DT = 0.002  # the recording loop's period, s


def _column(table, key: str) -> np.ndarray:
    return np.stack(table.column(key).to_numpy(zero_copy_only=False)).astype(np.float64)


def _tick_end(k: np.ndarray, fps: int) -> np.ndarray:
    """Time of the first tick end at or after k / fps, s."""
    return np.ceil(k / fps / DT - 1e-9) * DT


class ActionReplay:
    """A controller that plays recorded actions back (see module docstring)."""

    def __init__(self, t_act: np.ndarray, q: np.ndarray, tau: np.ndarray, kp: np.ndarray, kd: np.ndarray):
        self.t_act, self.q, self.tau, self.kp, self.kd = t_act, q, tau, kp, kd
        self.slope = np.vstack([np.diff(q, axis=0) / np.diff(t_act)[:, None], np.zeros((1, q.shape[1]))])

    def step(self, t: float, state: MeasuredState, command: None) -> JointCommand:
        i = int(np.searchsorted(self.t_act, t + 1e-9, side="right")) - 1
        i = min(max(i, 0), len(self.t_act) - 1)
        w = 0.0 if i == len(self.t_act) - 1 else (t - self.t_act[i]) / (self.t_act[i + 1] - self.t_act[i])
        w = min(max(w, 0.0), 1.0)
        j = min(i + 1, len(self.t_act) - 1)
        q = (1 - w) * self.q[i] + w * self.q[j]
        tau = (1 - w) * self.tau[i] + w * self.tau[j]
        return JointCommand(q=q, dq=self.slope[i].copy(), tau_ff=tau, kp=self.kp, kd=self.kd)


class _Sampler:
    def __init__(self, sim: MujocoSim, ee_body: int, t_obs: np.ndarray) -> None:
        self.sim, self.ee, self.t_obs = sim, ee_body, t_obs
        self.k = 1
        self.q, self.base, self.ee_pos = [], [], []

    def take(self, m: MeasuredState) -> None:
        self.q.append(m.q.copy())
        self.base.append(m.base_pos.copy())
        self.ee_pos.append(self.sim.body_poses().pos[self.ee].copy())

    def on_tick(self, rec: TickRecord) -> bool:
        if self.k < len(self.t_obs) and rec.t + DT >= self.t_obs[self.k] - 1e-9:
            self.take(rec.after)
            self.k += 1
        return self.k >= len(self.t_obs)


def replay_episode(root: Path, episode: int) -> dict:
    """Replay episode ``episode`` of the dataset at ``root``; returns the report."""
    info = layout.read_json(root / layout.INFO)
    if not 0 <= episode < int(info["total_episodes"]):
        raise layout.DatasetError(f"{root}: no episode {episode} (it has {info['total_episodes']})")
    fps = int(info["fps"])
    desc = registry.get(info["robot_type"])
    table = pq.read_table(layout.data_file(root, episode))
    q_obs = _column(table, "observation.state")
    base_obs = _column(table, "observation.base_pose")
    ee_obs = _column(table, "observation.ee_pose")[:, :3]
    act = _column(table, "action")
    tau = _column(table, "action.effort_ff")
    n = len(q_obs)
    t_obs = _tick_end(np.arange(n), fps)
    t_obs[0] = 0.0
    sim = MujocoSim(desc, np.concatenate([base_obs[0, :3], base_obs[0, 3:], q_obs[0]]))
    ctl = ActionReplay(
        t_obs, act, tau, np.array([j.kp for j in desc.joints]), np.array([j.kd for j in desc.joints])
    )
    sampler = _Sampler(sim, sim.scene().body_names.index(desc.ee_frame), t_obs)
    sampler.take(sim.read())
    n_ticks = round(t_obs[-1] / DT) + 1
    ControlLoop(sim, ctl, lambda t: None, SimClock(DT, n_ticks), [sampler]).run()
    q, base, ee = np.array(sampler.q), np.array(sampler.base), np.array(sampler.ee_pos)
    m = len(q)
    dq = q - q_obs[:m]
    db = np.linalg.norm(base - base_obs[:m, :3], axis=1)
    de = np.linalg.norm(ee - ee_obs[:m], axis=1)
    return {
        "root": str(root),
        "episode": episode,
        "frames": n,
        "frames_compared": m,
        "fps": fps,
        "joint_rms_rad": float(np.sqrt(np.mean(dq**2))),
        "joint_max_abs_rad": float(np.abs(dq).max()),
        "joint_max_abs_rad_per_joint": dict(
            zip([j.name for j in desc.joints], np.abs(dq).max(axis=0).round(6).tolist(), strict=True)
        ),
        "base_pos_max_m": float(db.max()),
        "base_pos_final_m": float(db[-1]),
        "ee_pos_max_m": float(de.max()),
        "ee_pos_rms_m": float(np.sqrt(np.mean(de**2))),
    }


def write_report(path: Path, report: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2))
