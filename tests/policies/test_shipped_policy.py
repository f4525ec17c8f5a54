"""The shipped π_LM (lta_control/policies/weights) walks in MuJoCo through the full LTA-M
stack (estimator → BGS → π_LM → Kalman → loco WBC → 1 kHz PD), and its model card is true."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from app.learning.rollout import RolloutConfig, constant_commands, run_episode
from lta_control.policies.lta_m_controller import LtaMController
from lta_control.policies.mlp_policy import MlpPolicy, file_sha256
from robots import registry

WEIGHTS = Path(__file__).resolve().parents[2] / "lta_control" / "policies" / "weights"


def test_shipped_policy_walks_5s_at_half_a_metre_per_second() -> None:
    pol = MlpPolicy.load(WEIGHTS / "lta_m_b1_z1.npz", obs_dim=93, act_dim=15)
    out = run_episode(RolloutConfig(duration_s=5.5, seed=7, beta=0.0), pol, constant_commands(0.5))
    assert not out["fell"], f"fell at t = {out['t_fall']} s"
    assert len(out["t"]) == round(5.5 / 0.002)
    advance = out["base_pos"][-1, 0] - out["base_pos"][0, 0]
    assert advance > 1.25, f"walked only {advance:.2f} m in 5 s at 0.5 m/s"  # at least half the command
    assert out["qp_failures"] == 0


def test_model_card_matches_the_file() -> None:
    card = json.loads((WEIGHTS / "lta_m_b1_z1.card.json").read_text())
    assert card["sha256"] == file_sha256(WEIGHTS / "lta_m_b1_z1.npz")
    ctl = LtaMController(registry.get("b1_z1"), MlpPolicy.load(WEIGHTS / "lta_m_b1_z1.npz"))
    assert card["obs_dim"] == ctl.layout.dim and card["act_dim"] == ctl.actions.dim
    assert np.all(np.isfinite(ctl.policy.act(np.zeros(ctl.layout.dim))))
