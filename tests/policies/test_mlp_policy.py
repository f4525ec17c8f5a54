"""π_LM's network file: save → load gives the same actions; bad files are named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lta_control.policies.mlp_policy import MlpPolicy, PolicyFileError, random_policy


def test_roundtrip_and_batch_agree(tmp_path: Path) -> None:
    pol = random_policy(93, 15, seed=1)
    pol.obs_mean[:] = np.linspace(-1, 1, 93)
    pol.obs_std[:] = 2.0
    pol.act_offset[:] = 0.3
    pol.act_scale[:] = 0.5
    pol.meta["note"] = "test"
    sha = pol.save(tmp_path / "p.npz")
    assert len(sha) == 64
    back = MlpPolicy.load(tmp_path / "p.npz", obs_dim=93, act_dim=15)
    assert back.meta == {"note": "test"}
    obs = np.random.default_rng(2).normal(size=(8, 93))
    batch = pol.act_batch(obs)
    for i in range(8):
        np.testing.assert_allclose(back.act(obs[i]), batch[i], rtol=1e-5, atol=1e-5)  # float32 file
    # LeakyReLU by hand for one sample
    x = np.clip((obs[0] - pol.obs_mean) / pol.obs_std, -10, 10)
    for j, (W, b) in enumerate(zip(pol.weights, pol.biases, strict=True)):
        x = W @ x + b
        if j < 3:
            x = np.where(x > 0, x, 0.01 * x)
    np.testing.assert_allclose(batch[0], 0.3 + 0.5 * x, rtol=1e-10)
    assert [W.shape[0] for W in pol.weights] == [512, 256, 128, 15]


def test_bad_files_are_named(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip")
    with pytest.raises(PolicyFileError, match=r"bad\.npz"):
        MlpPolicy.load(bad)
    random_policy(10, 15).save(tmp_path / "small.npz")
    with pytest.raises(PolicyFileError, match="obs_dim 10"):
        MlpPolicy.load(tmp_path / "small.npz", obs_dim=93)
