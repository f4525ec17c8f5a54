"""One-Euro filtering of the hand poses (issue 12): jitter removed, lag falls with beta, SO(3)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lta_control.types import HandPose, OperatorFrame
from mocap_adapters.one_euro import OneEuroConfig, PoseFilter

RATE = 120.0  # Hz, an Axis Neuron stream


def frames(positions: np.ndarray, rotations: np.ndarray | None = None) -> list[OperatorFrame]:
    R = rotations if rotations is not None else np.repeat(np.eye(3)[None], len(positions), 0)
    return [
        OperatorFrame(k / RATE, HandPose(p, r), None)
        for k, (p, r) in enumerate(zip(positions, R, strict=True))
    ]


def run(filt: PoseFilter, fs: list[OperatorFrame]) -> tuple[np.ndarray, np.ndarray]:
    out = [filt(f).right_hand for f in fs]
    return np.array([h.position for h in out]), np.array([h.rotation for h in out])


def test_a_still_hand_loses_most_of_its_jitter() -> None:
    rng = np.random.default_rng(0)
    p = np.array([0.3, -0.2, 0.15]) + rng.normal(0.0, 0.002, (600, 3))  # 2 mm sensor noise
    R = Rotation.from_rotvec(rng.normal(0.0, 0.01, (600, 3))).as_matrix()  # 0.6 deg
    fp, fR = run(PoseFilter(OneEuroConfig(min_cutoff_hz=1.0, beta=0.5)), frames(p, R))
    assert fp[120:].std(axis=0).max() < 0.25 * p[120:].std(axis=0).min()
    ang = np.linalg.norm(Rotation.from_matrix(fR[120:]).as_rotvec(), axis=1)
    raw = np.linalg.norm(Rotation.from_matrix(R[120:]).as_rotvec(), axis=1)
    assert ang.mean() < 0.3 * raw.mean()


def lag_s(beta: float) -> float:
    """Steady-state lag (s) behind a hand moving at 0.5 m/s along x."""
    t = np.arange(240) / RATE
    p = np.stack([0.5 * t, np.zeros_like(t), np.zeros_like(t)], 1)
    fp, _ = run(PoseFilter(OneEuroConfig(min_cutoff_hz=1.0, beta=beta)), frames(p))
    return float((p[-1, 0] - fp[-1, 0]) / 0.5)


def test_lag_falls_as_beta_rises_and_is_the_low_pass_lag_without_it() -> None:
    lags = [lag_s(b) for b in (0.0, 0.5, 5.0)]
    assert lags[0] > lags[1] > lags[2] > 0
    # beta 0: the discrete first-order low pass at 1 Hz lags a ramp by tau = 1/(2 pi fc) = 0.159 s
    assert lags[0] == pytest.approx(1 / (2 * np.pi), rel=0.02)


def test_rotation_is_filtered_on_so3_and_follows_a_turning_hand() -> None:
    t = np.arange(240) / RATE
    R = Rotation.from_rotvec(np.stack([np.zeros_like(t), np.zeros_like(t), 1.0 * t], 1)).as_matrix()
    _, fR = run(PoseFilter(OneEuroConfig(min_cutoff_hz=1.0, beta=1.0)), frames(np.zeros((240, 3)), R))
    err = Rotation.from_matrix(np.swapaxes(fR, 1, 2) @ R).as_rotvec()
    assert np.abs(err[:, :2]).max() < 1e-9  # stays a rotation about z
    assert 0.0 < err[-1, 2] < 0.16  # lags behind, by less than the 1 Hz low pass would


def test_gaps_restart_the_filter_and_invalid_frames_pass() -> None:
    filt = PoseFilter(OneEuroConfig(reset_s=0.5))
    a = OperatorFrame(0.0, HandPose(np.zeros(3), np.eye(3)), None)
    b = OperatorFrame(2.0, HandPose(np.ones(3), np.eye(3)), None)  # after a 2 s gap
    filt(a)
    np.testing.assert_array_equal(filt(b).right_hand.position, np.ones(3))
    bad = OperatorFrame(2.01, HandPose(np.full(3, 9.0), np.eye(3)), None, valid=False)
    assert filt(bad) is bad
    with pytest.raises(ValueError, match="min_cutoff_hz"):
        OneEuroConfig(min_cutoff_hz=0.0)


def test_the_serve_toml_mocap_table_selects_the_filter(tmp_path: Path) -> None:
    from app.commands import serve

    toml = tmp_path / "serve.toml"
    toml.write_text('[mocap]\nsource = "virtual"\nfilter = "one_euro"\nmin_cutoff_hz = 2.0\nbeta = 0.1\n')
    parser = argparse.ArgumentParser()
    serve.add_parser(parser.add_subparsers(dest="command"))
    ns = parser.parse_args(["serve", "--config", str(toml)])  # the real flags, none given
    _load_serve_config = serve.load_serve_config
    cfg = _load_serve_config(ns)
    assert cfg.mocap == "virtual" and cfg.mocap_filter.filter == "one_euro"
    f = cfg.mocap_filter.make()
    assert f is not None and f.cfg.min_cutoff_hz == 2.0 and f.cfg.beta == 0.1
    toml.write_text('[mocap]\nfilter = "kalman"\n')
    from app.operator.inputs import InputError

    with pytest.raises(InputError, match="one_euro"):
        _load_serve_config(ns).mocap_filter.make()
    toml.write_text("[mocap]\ncutoff = 1\n")
    with pytest.raises(ValueError, match=r"mocap\.'cutoff'"):
        _load_serve_config(ns)
