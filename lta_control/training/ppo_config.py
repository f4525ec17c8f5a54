"""rsl_rl (rsl-rl-lib 5.5) configuration of π_LM's PPO, from thesis Table 5.2.

Table 5.2: 240 environments, clip 0.2, 400 steps per batch, GAE λ 0.95, 4 epochs,
learning rate 5e-4, 4 mini-batches, minimum policy std 0.2, γ 0.99, Adam. The std is in
the network's *normalised* action units (actions are de-normalised by the policy's
offset/scale), so the 0.2 floor is 0.2 of each action's spread in the imitation data.
``fine_tune`` lowers the initial std and the learning rate for a warm-started actor
(a BC policy explored at std 1 forgets what it imitated within one iteration).
"""

from __future__ import annotations

from lta_control.policies.mlp_policy import HIDDEN


def ppo_config(
    num_steps_per_env: int = 400,
    fine_tune: bool = False,
    save_interval: int = 10,
    init_std: float | None = None,
    min_std: float = 0.2,
) -> dict:
    """``init_std`` (None: 0.25 fine-tuning, else 1) and ``min_std`` (Table 5.2: 0.2) are in
    normalised action units. A BC actor's own error is ~0.1 of them (validation MSE 0.011),
    so Table 5.2's floor explores at twice the precision it was cloned to.

    Raises:
        ValueError: not 0 < min_std <= init_std <= 2.
    """
    if init_std is None:
        init_std = max(0.25 if fine_tune else 1.0, min_std)
    if not 0.0 < min_std <= init_std <= 2.0:
        raise ValueError(f"policy std: need 0 < min_std <= init_std <= 2, got {min_std}, {init_std}")
    return {
        "num_steps_per_env": num_steps_per_env,
        "save_interval": save_interval,
        "check_for_nan": True,
        "logger": "tensorboard",
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {
            "class_name": "PPO",
            "clip_param": 0.2,
            "gamma": 0.99,
            "lam": 0.95,
            "num_learning_epochs": 4,
            "num_mini_batches": 4,
            "learning_rate": 1e-4 if fine_tune else 5e-4,
            "optimizer": "adam",
            "entropy_coef": 0.0 if fine_tune else 0.005,
            "value_loss_coef": 1.0,
            "max_grad_norm": 1.0,
            "schedule": "adaptive",
            "desired_kl": 0.01,
        },
        "actor": {
            "class_name": "MLPModel",
            "hidden_dims": list(HIDDEN),
            "activation": "lrelu",
            "obs_normalization": False,  # the env gives normalised observations
            "distribution_cfg": {
                "class_name": "GaussianDistribution",
                "init_std": init_std,
                "std_range": (min_std, 2.0),  # Table 5.2: minimum policy std 0.2
            },
        },
        "critic": {
            "class_name": "MLPModel",
            "hidden_dims": list(HIDDEN),
            "activation": "lrelu",
            "obs_normalization": True,
        },
    }
