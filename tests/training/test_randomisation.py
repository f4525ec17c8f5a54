"""Table 5.3's draws stay in their clipped ranges; p_cmd stays reachable and off the base."""

from __future__ import annotations

import numpy as np

from lta_control.training.randomisation import BLOCK_LB, BLOCK_UB, sample_episode, sample_p_cmd


def test_episode_draws_in_table_5_3_ranges() -> None:
    rng = np.random.default_rng(0)
    draws = [sample_episode(rng) for _ in range(2000)]
    mu = np.array([d.friction for d in draws])
    assert mu.min() == 0.4 and mu.max() == 1.0  # clipped both sides at this sample size
    m = np.array([d.base_mass_offset for d in draws])
    assert m.min() >= -1.0 and m.max() <= 3.0 and abs(np.median(m)) < 0.1
    kp = np.array([d.kp_scale for d in draws])
    assert kp.min() >= 0.9 and kp.max() <= 1.1 and abs(kp.std() - 0.05) < 0.01


def test_p_cmd_in_reach_and_outside_the_box() -> None:
    rng = np.random.default_rng(1)
    origin = np.array([0.35, 0.0, 0.2])
    for _ in range(500):
        p = sample_p_cmd(rng, origin)
        assert np.linalg.norm(p - origin) <= 0.8 + 1e-12
        assert not (np.all(p > BLOCK_LB) and np.all(p < BLOCK_UB))
