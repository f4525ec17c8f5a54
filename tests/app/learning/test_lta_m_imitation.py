"""The imitation data's command schedules (app/learning/imitation.py): what each draws."""

from __future__ import annotations

import numpy as np
import pytest

from app.cli import main
from app.learning.imitation import GAIT_POOL, cycled_commands, sampled_commands
from lta_control.gait.gait_table import Gait


def test_cycled_schedule_switches_every_2_s_in_the_table_6_1_order() -> None:
    cycle = GAIT_POOL[1:]
    for seed in range(6):
        at = cycled_commands(
            np.random.default_rng(seed), cycle, v_max=1.2, wz_max=0.5, arm_amp=(0.3, 0.3, 0.6)
        )
        cmd, dp = at(0.5)
        assert cmd.gait is Gait.stand and cmd.vx == 0.0 and not dp.any()
        seq = [at(1.0 + 2.0 * k + 1.0)[0].gait for k in range(5)]
        i = cycle.index(seq[0])
        assert seq == [cycle[(i + k) % len(cycle)] for k in range(5)]
        speeds = np.array([at(t)[0].vx for t in np.arange(1.5, 11.0, 0.01)])
        assert speeds.min() >= 0.0 and speeds.max() <= 1.2 + 1e-12
        arm = np.array([at(t)[1] for t in np.arange(1.0, 11.0, 0.01)])
        assert np.all(np.abs(arm) <= 2 * np.array([0.3, 0.3, 0.6]) + 1e-12)  # sin − its start value


def test_cycled_schedules_differ_by_seed_and_ramp_in() -> None:
    a = cycled_commands(np.random.default_rng(1))
    b = cycled_commands(np.random.default_rng(2))
    assert [a(t)[0] for t in (3.0, 6.0)] != [b(t)[0] for t in (3.0, 6.0)]
    assert abs(a(1.1)[0].vx) < abs(a(1.6)[0].vx) or a(1.6)[0].vx == 0.0  # 0.5 s ramp


def test_sampled_schedule_keeps_to_its_gait_pool() -> None:
    pool = (Gait.trot, Gait.hop)
    at = sampled_commands(np.random.default_rng(0), 8.0, pool, v_max=0.8)
    gaits = {at(t)[0].gait for t in np.arange(0.0, 8.0, 0.05)}
    assert gaits <= {Gait.stand, *pool} and gaits & set(pool)


def test_a_negative_arm_posture_weight_is_refused_by_name(tmp_path, capsys) -> None:
    argv = ["train", "imitate", "--episodes", "1", "--out", str(tmp_path / "d.npz"), "--arm-posture", "-0.1"]
    assert main(argv) == 2
    assert "--arm-posture -0.1" in capsys.readouterr().err
    assert not (tmp_path / "d.npz").exists()


def test_collect_refuses_a_negative_arm_posture_weight_too(tmp_path) -> None:
    from app.learning.imitation import ImitationConfig, collect

    with pytest.raises(ValueError, match=r"--arm-posture -0\.1"):
        collect(ImitationConfig(out=tmp_path / "d.npz", episodes=1, arm_posture=-0.1))
    assert not (tmp_path / "d.npz").exists()


def test_expert_labels_stay_inside_the_leg_joint_range() -> None:
    from app.learning.rollout import expert_action
    from lta_control.policies.lta_m_controller import LtaMController
    from lta_control.types import JointCommand
    from robots import registry

    ctl = LtaMController(registry.get("b1_z1"), None)
    n = len(ctl.desc.joints)
    legs = ctl.leg_joints
    lo, hi = ctl.leg_range
    q = np.array([j.home for j in ctl.desc.joints])
    tau = np.zeros(n)
    tau[legs[:6]] = 4.0e4  # a feed-forward spike on two legs, N m
    tau[legs[6:9]] = -4.0e4
    a = expert_action(ctl, JointCommand(q=q, dq=np.zeros(n), tau_ff=tau, kp=ctl.kp, kd=ctl.kd))
    q_ref = a[ctl.actions.q_ref]
    np.testing.assert_array_equal(q_ref[:6], hi[:6])
    np.testing.assert_array_equal(q_ref[6:9], lo[6:9])
    # an ordinary command passes through unchanged: q + (τ_ff + K_d q̇) / K_p
    tau[:] = 0.0
    tau[legs] = 3.0
    a = expert_action(ctl, JointCommand(q=q, dq=np.zeros(n), tau_ff=tau, kp=ctl.kp, kd=ctl.kd))
    np.testing.assert_allclose(a[ctl.actions.q_ref], q[legs] + 3.0 / ctl.kp[legs])
    assert not a[ctl.actions.dp_ref].any()
