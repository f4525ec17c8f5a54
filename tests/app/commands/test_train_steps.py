"""``lta-console train imitate → clone → card → curve`` on the real stack, smoke-sized:
each step reads what the one before wrote (PPO and export: tests/app/learning)."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from app.cli import main
from lta_control.policies.mlp_policy import MlpPolicy, file_sha256


def test_imitate_clone_card_curve(tmp_path: Path, capsys) -> None:
    data = tmp_path / "bc" / "data.npz"
    argv = ["train", "imitate", "--episodes", "1", "--duration", "0.4", "--seed", "3", "--out", str(data)]
    assert main([*argv, "--gaits", "trot", "--schedule", "cycled"]) == 0
    assert "[1/1]" in capsys.readouterr().out
    with np.load(data) as d:
        obs, expert = d["obs"], d["expert"]
    assert len(obs) == len(expert) > 100 and np.isfinite(obs).all() and np.isfinite(expert).all()

    run = tmp_path / "bc" / "r0"
    assert main(["train", "clone", "--data", str(data), "--out", str(run), "--epochs", "2"]) == 0
    said = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    pol = MlpPolicy.load(run / "policy.npz")
    assert said["sha256"] == file_sha256(run / "policy.npz") and said["samples"] == len(obs)
    assert pol.meta["epochs"] == 2 and pol.meta["data"] == ["data.npz"]
    assert len(json.loads((run / "bc_curve.json").read_text())) == 2

    card = tmp_path / "card.json"
    cmd = "lta-console train clone --epochs 2"
    argv = ["train", "card", str(run / "policy.npz"), str(card), "--command", cmd, "--note", "smoke"]
    assert main([*argv, "--curve", str(run / "bc_curve.json")]) == 0
    c = json.loads(card.read_text())
    assert c["sha256"] == said["sha256"] and c["commands"] == [cmd] and c["note"] == "smoke"
    assert c["curves"][0]["epochs"] == 2 and c["obs_dim"] == pol.obs_dim

    png = tmp_path / "curves.png"
    assert main(["train", "curve", str(png), str(run), f"{run}:loss/train"]) == 0
    assert iio.imread(png).shape == (400, 400, 3)  # one 200 px panel per run
    assert main(["train", "curve", str(png), f"{run}:no/such/tag"]) == 2
    err = capsys.readouterr().err
    assert "no TensorBoard scalar 'no/such/tag'" in err and "loss/val" in err
