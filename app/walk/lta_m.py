"""``lta-console walk --locomotion lta-m``: the walk with π_LM's legs (LTA-M stack).

Same seeded start, sensor noise and profile as the kinematic walk; the controller is
``LtaMController`` (BGS → π_LM → Kalman → loco WBC) with the EE held at its nominal pose
through M_cmd. The report has the walk's headline keys (``fell``, ``t_fall``, velocity
errors, distance) plus the policy's sha256; the kinematic walk's report is unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.learning.evaluate import SHIPPED, score
from app.learning.rollout import RolloutConfig, quat_matrix, run_episode
from app.walk.config import WalkConfig, WalkError
from app.walk.velocity_profile import VelocityProfile
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.policies.mlp_policy import MlpPolicy, file_sha256


def run_lta_m_walk(cfg: WalkConfig, profile: VelocityProfile, policy_path: Path = SHIPPED) -> dict:
    if cfg.gait in ("auto", "crawl"):
        raise WalkError(
            f"--gait {cfg.gait}: --locomotion lta-m takes a fixed BGS gait (π_G is not built yet)"
        )
    gait = Gait(cfg.gait)
    pol = MlpPolicy.load(policy_path)
    zero = np.zeros(3)

    def commands(t: float):
        s = profile.at(t)
        g = Gait(s.gait) if s.gait else gait
        return VelocityCommand(s.vx, s.vy, s.wz, g), zero

    rc = RolloutConfig(
        robot=cfg.robot,
        duration_s=cfg.duration_s,
        seed=cfg.seed,
        beta=0.0,
        gyro_noise=cfg.gyro_noise,
        acc_noise=cfg.acc_noise,
        encoder_noise=cfg.encoder_noise,
    )
    tr = run_episode(rc, pol, commands)
    err = []
    for q, v, c in zip(tr["base_quat"], tr["base_vel"], tr["v_cmd"], strict=True):
        R = quat_matrix(q)
        yaw = np.arctan2(R[1, 0], R[0, 0])
        err.append(
            np.hypot(
                np.cos(yaw) * v[0] + np.sin(yaw) * v[1] - c[0],
                -np.sin(yaw) * v[0] + np.cos(yaw) * v[1] - c[1],
            )
        )
    d = tr["base_pos"][-1] - tr["base_pos"][0]
    s = score(tr)
    return {
        "robot": cfg.robot,
        "locomotion": "lta-m",
        "gait": cfg.gait,
        "profile": profile.description,
        "seed": cfg.seed,
        "fell": bool(tr["fell"]),
        "t_fall": tr["t_fall"],
        "duration_s": float(tr["t"][-1] + rc.dt),
        "distance_m": float(np.hypot(d[0], d[1])),
        "velocity_error_median_mps": float(np.median(err)),
        "velocity_error_mean_mps": float(np.mean(err)),
        "ee_position_error_mean_m": s["p_err_m"],
        "contact_error_pct": s["c_err_avg_pct"],
        "qp_failures": int(tr["qp_failures"]),
        "policy_sha256": file_sha256(policy_path),
    }
