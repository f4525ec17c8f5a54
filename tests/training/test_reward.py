"""r_LM (thesis eqs 6.19-6.21, 5.5-5.9): each term on hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lta_control.training.reward import RewardInputs, RewardWeights, psi, reward_terms, total_reward


def _perfect() -> RewardInputs:
    z3 = np.zeros(3)
    feet = np.array([[0.3, 0.2, 0.0], [0.3, -0.2, 0.0], [-0.3, 0.2, 0.0], [-0.3, -0.2, 0.0]])
    return RewardInputs(
        ddq=np.zeros(18),
        tau=np.zeros(18),
        q_ref=np.zeros(12),
        q_ref_prev=np.zeros(12),
        dp_ref=z3.copy(),
        dp_ref_prev=z3.copy(),
        v_b=np.array([0.5, 0.0, 0.1]),
        v_cmd=np.array([0.5, 0.0, 0.1]),
        contact=np.ones(4, bool),
        c_ref=np.ones(4, bool),
        p_feet=feet.copy(),
        p_feet_ref=feet.copy(),
        v_feet=np.zeros((4, 3)),
        omega_xy=np.zeros(2),
        up_base=np.array([0.0, 0.0, 1.0]),
        up_des=np.array([0.0, 0.0, 1.0]),
        z=0.55,
        z_nom=0.55,
        q_hip=np.zeros(4),
        p_ee=np.array([1.0, 0.0, 0.9]),
        p_cmd=np.array([1.0, 0.0, 0.9]),
        rot_err=z3.copy(),
    )


W = RewardWeights()


def test_psi() -> None:
    assert psi(0.0) == 1.0
    assert psi(1.0) == pytest.approx(1 - math.tanh(1.0))
    assert psi(10.0) == pytest.approx(0.0, abs=1e-12)


def test_perfect_tick_is_the_maximum() -> None:
    t = reward_terms(_perfect(), W)
    assert t == {"eta": 0.0, "v": 1.0, "f": 0.0, "stab": -1.0, "e": 2.0}
    assert total_reward(t, W) == pytest.approx(15.0 + 5.0 + 30.0)


def test_efficiency_term() -> None:
    x = _perfect()
    x.ddq[0] = 100.0  # ‖q̈‖² = 1e4
    x.tau[:2] = 30.0, 40.0  # ‖τ‖² = 2500
    x.q_ref[:2] = 0.3, 0.4  # ‖Δq*‖ = 0.5
    x.dp_ref[2] = 0.02
    t = reward_terms(x, W)
    assert t["eta"] == pytest.approx(1e-7 * 1e4 + 1e-5 * 2500 + 0.5 + 0.02)


def test_velocity_term() -> None:
    x = _perfect()
    x.v_b = np.array([0.5 + 0.6, 0.8, 0.1])  # ‖Δv‖ = 1.0
    assert reward_terms(x, W)["v"] == pytest.approx(1 - math.tanh((1.0 / W.sigma_v) ** 2))
    literal = RewardWeights(literal_psi=True)  # eq 5.7 as written: ψ(‖Δv‖²)
    assert reward_terms(x, literal)["v"] == pytest.approx(1 - math.tanh(1.0))
    x.v_b = np.array([0.5 + 0.3, 0.0, 0.0])  # ‖Δv‖ = 0.3 m/s: the scaled kernel sees it
    assert reward_terms(x, W)["v"] < 0.75 < 0.99 < reward_terms(x, literal)["v"]


def test_gait_term() -> None:
    x = _perfect()
    x.contact[1] = False  # one foot violates its contact state
    x.p_feet[0] += [0.1, 0.0, 0.2]  # ‖Δp‖² = 0.05
    assert reward_terms(x, W)["f"] == pytest.approx(1.0 + 0.05)


def test_stability_term() -> None:
    x = _perfect()
    x.c_ref[:] = [True, False, False, True]
    x.v_feet[0] = [0.1, 0.0, 0.0]  # stance: counts (0.01)
    x.v_feet[1] = [5.0, 0.0, 0.0]  # swing: ignored
    x.omega_xy = np.array([0.3, 0.4])  # 0.25
    x.up_base = np.array([0.0, 1.0, 0.0])  # ‖Δ‖² = 2 → 1 − ψ(2)
    x.z = 0.55 - 0.5  # (Δz)² = 0.25 → −ψ(0.25)
    x.q_hip = np.array([0.1, 0.0, 0.0, 0.0])  # 0.01
    expect = 0.01 + 0.25 + (1 - (1 - math.tanh(4.0))) - (1 - math.tanh(0.0625)) + 0.01
    assert reward_terms(x, W)["stab"] == pytest.approx(expect)


def test_ee_term() -> None:
    x = _perfect()
    x.p_ee = x.p_ee + np.array([0.3, 0.4, 0.0])  # ‖Δp‖ = 0.5
    x.rot_err = np.array([0.0, 0.0, 1.0])  # ‖Δθ‖ = 1
    t = reward_terms(x, W)
    expect = (1 - math.tanh((0.5 / 0.15) ** 2)) + (1 - math.tanh((1.0 / 0.5) ** 2))
    assert t["e"] == pytest.approx(expect)
    tl = reward_terms(x, RewardWeights(literal_psi=True))
    assert tl["e"] == pytest.approx((1 - math.tanh(0.0625)) + (1 - math.tanh(1.0)))
    assert total_reward(t, W) < total_reward(reward_terms(_perfect(), W), W)


def test_scaled_stability_kernels_read_a_crouch_and_a_tilt() -> None:
    """As written, ψ((Δz)²) and ψ(‖Δα‖²) barely see a 37 mm crouch or 0.033 rad of pitch;
    with σ_z, σ_up they cost what the kernel says (and nothing on a level base at z_nom)."""
    scaled = RewardWeights(sigma_z=0.05, sigma_up=0.1)
    assert reward_terms(_perfect(), scaled)["stab"] == -1.0
    x = _perfect()
    x.z = x.z_nom - 0.037
    pitch = 0.033
    x.up_base = np.array([-math.sin(pitch), 0.0, math.cos(pitch)])
    du = math.hypot(math.sin(pitch), 1.0 - math.cos(pitch))
    written = reward_terms(x, W)["stab"]
    assert written == pytest.approx(-1.0, abs=1e-5)  # the flatness the scales are for
    want = (1.0 - (1.0 - math.tanh((du / 0.1) ** 2))) - (1.0 - math.tanh((0.037 / 0.05) ** 2))
    assert reward_terms(x, scaled)["stab"] == pytest.approx(want)
    assert want - written > 0.5  # r_stab is weighted −5: > 2.5 a tick less reward
