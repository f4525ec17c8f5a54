"""rsl_rl's multi-process training (the scale-out path to several GPUs), smoke-tested on CPUs:
``torchrun`` starts two ranks of ``lta-console train ppo`` on the real LTA-M environment over
gloo; after training both ranks hold the same actor, and it differs from the start."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from lta_control.policies.mlp_policy import MlpPolicy, random_policy

REPO = Path(__file__).resolve().parents[3]


def test_two_ranks_train_one_policy(tmp_path: Path) -> None:
    shell = random_policy(93, 15, seed=5)
    shell.obs_std[:] = 10.0
    shell.act_scale[:] = 0.05
    init = tmp_path / "init.npz"
    shell.save(init)
    out = tmp_path / "run"
    torchrun = Path(sys.executable).parent / "torchrun"
    train = [
        "train",
        "ppo",
        "--policy",
        "lta-m",
        "--init",
        str(init),
        "--iterations",
        "2",
        "--envs",
        "2",
        "--steps",
        "8",
    ]
    cmd = [str(torchrun), "--standalone", "--nproc_per_node", "2", "-m", "app.cli", *train, "--out", str(out)]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    shas = [(out / f"rank{k}_params.sha256").read_text().strip() for k in (0, 1)]
    assert shas[0] == shas[1] and len(shas[0]) == 64  # gradients all-reduced: one policy
    trained = MlpPolicy.load(out / "policy.npz", obs_dim=93, act_dim=15)
    assert trained.meta["ppo"]["world"] == 2
    assert any(not np.array_equal(a, b) for a, b in zip(trained.weights, shell.weights, strict=True))
