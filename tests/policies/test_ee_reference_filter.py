"""The Kalman filter on Δp_ref + p_cmd (§6.2.1): follows, smooths, no lag at rest."""

from __future__ import annotations

import numpy as np

from lta_control.policies.ee_reference_filter import EeReferenceFilter


def test_converges_to_a_step_and_removes_noise() -> None:
    kf = EeReferenceFilter()
    kf.reset(np.zeros(3))
    target = np.array([0.1, -0.2, 0.05])
    for _ in range(250):  # 0.5 s
        out = kf.update(target)
    np.testing.assert_allclose(out, target, atol=2e-3)
    rng = np.random.default_rng(0)
    noisy = target + rng.normal(0, 0.01, (2000, 3))
    outs = np.array([kf.update(z).copy() for z in noisy])
    assert outs[500:].std(axis=0).max() < 0.4 * 0.01
    np.testing.assert_allclose(outs[500:].mean(axis=0), target, atol=2e-3)


def test_tracks_a_ramp_without_steady_lag() -> None:
    kf = EeReferenceFilter()
    kf.reset(np.zeros(3))
    for k in range(1000):
        out = kf.update(np.array([0.2 * k * 0.002, 0.0, 0.0]))
    assert abs(out[0] - 0.2 * 999 * 0.002) < 1e-3  # constant-velocity model: no ramp lag
