"""``evaluate`` and ``walk --locomotion lta-m`` on the real stack (short runs), their bad
input, and the rough terrain's height field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.backends.terrain import fractal_heights, rough_sim_factory
from app.cli import main
from app.learning.evaluate import SHIPPED, evaluate
from lta_control.model.robot_frames import RobotFrames
from lta_control.policies.mlp_policy import file_sha256
from lta_control.wbc.kinematics import KinematicModel
from robots import registry

KEYS = ("fell", "p_err_m", "theta_err_rad", "v_b_err_mps", "c_err_avg_pct", "omega_b_err_radps", "gaits")
EST_KEYS = ("p_err_est_frame_m", "theta_err_est_frame_rad")


def test_evaluate_reports_table_6_1_keys() -> None:
    r = evaluate("constant", "flat", "lta-m", "b1_z1", seed=0, duration_s=3.2)
    for k in KEYS:
        assert k in r
    assert r["policy_sha256"] == file_sha256(SHIPPED)
    assert r["gaits"][:2] == ["stand", "trot"]  # 1 s standing, then the cycle starts with trot
    for k in (*KEYS[1:6], *EST_KEYS):
        assert math.isfinite(r[k]) and r[k] >= 0.0
    # M_cmd on the true base vs on the estimate: the estimator drifts, so the two differ
    assert r["p_err_m"] != r["p_err_est_frame_m"]
    assert r["duration_s"] == pytest.approx(3.2) or r["fell"]
    assert (r["gait_at_fall"] is None) == (r["commanded_gait_at_fall"] is None) == (not r["fell"])
    # at none while standing (1 s); the share itself is checked on a synthetic trace below
    assert 0.0 <= r["arm_at_limit_pct"] < 100.0 * (3.2 - 1.0) / 3.2


def test_the_arm_limit_share_reads_each_arm_joint_against_its_own_limits() -> None:
    """The trace's arm margins use each arm joint's URDF limits (by name, in pinocchio's
    model), and the score counts the ticks within ARM_LIMIT_BAND of one."""
    from app.learning.evaluate import ARM_LIMIT_BAND, score
    from app.learning.rollout import arm_limits
    from lta_control.policies.lta_m_controller import LtaMController

    desc = registry.get("b1_z1")
    ctl = LtaMController(desc, None)
    lo, hi = arm_limits(ctl)
    m = ctl.kin.model
    for k, name in enumerate(desc.arm_joints):
        iq = m.joints[m.getJointId(name)].idx_q
        assert (lo[k], hi[k]) == (m.lowerPositionLimit[iq], m.upperPositionLimit[iq]), name
    tr = {"arm_limit_margin": np.array([0.5, 0.2, ARM_LIMIT_BAND - 1e-3, 0.0])}
    n = len(tr["arm_limit_margin"])
    tr |= {
        "p_ee": np.zeros((n, 3)), "p_cmd_true": np.zeros((n, 3)), "p_cmd_w": np.zeros((n, 3)),
        "R_ee": np.tile(np.eye(3), (n, 1, 1)), "R_cmd_true": np.tile(np.eye(3), (n, 1, 1)),
        "R_cmd_w": np.tile(np.eye(3), (n, 1, 1)), "base_quat": np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        "base_vel": np.zeros((n, 3)), "base_omega": np.zeros((n, 3)), "v_cmd": np.zeros((n, 3)),
        "contact": np.ones((n, 4), bool), "c_ref": np.ones((n, 4), bool), "gait": ["stand"] * n,
    }  # fmt: skip
    assert score(tr)["arm_at_limit_pct"] == 50.0


def test_evaluate_names_the_gait_a_run_fell_in(tmp_path) -> None:
    """An untrained π_LM falls; the report says when, and in which gait (the schedule's
    and the BGS')."""
    from app.learning.evaluate import experiment
    from lta_control.policies.mlp_policy import MlpPolicy, random_policy

    shipped = MlpPolicy.load(SHIPPED)
    path = tmp_path / "untrained.npz"
    random_policy(shipped.obs_dim, shipped.act_dim, seed=1).save(path)
    r = evaluate("constant", "flat", "lta-m", "b1_z1", seed=0, policy_path=path, duration_s=3.0)
    assert r["fell"] and r["t_fall"] < 3.0
    assert r["commanded_gait_at_fall"] == experiment("constant")(r["t_fall"])[0].gait.value
    assert r["gait_at_fall"] in {*r["gaits"], "transition"}


@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", "--experiment", "bogus"],
        ["evaluate", "--experiment", "constant", "--terrain", "ice"],
        ["evaluate", "--experiment", "constant", "--locomotion", "wheels"],
    ],
)
def test_evaluate_bad_options_exit_2(argv, capsys) -> None:
    assert main(argv) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_walk_lta_m_refuses_auto_and_crawl(capsys) -> None:
    assert main(["walk", "--locomotion", "lta-m", "--gait", "auto", "--duration", "8"]) == 2
    assert "--locomotion lta-m takes a fixed BGS gait" in capsys.readouterr().err


def test_rough_terrain_height_and_level_start() -> None:
    h = fractal_heights(0, 200, 80, 0.05)
    assert h.min() == 0.0 and h.max() == 1.0
    desc = registry.get("b1_z1")
    kin = KinematicModel(desc.urdf_xml)
    f = RobotFrames(desc, kin)
    q0 = f.home_q()
    sim = rough_sim_factory(3)(desc, np.concatenate([q0[:7], f.joints_of(q0)]))
    size = sim.model.hfield_size[0]
    assert size[2] == pytest.approx(0.54 * desc.home_base_height)  # 54 % of the nominal height
    assert np.ptp(sim.model.hfield_data) == pytest.approx(1.0)
    m = sim.read()
    assert m.foot_contact.all()  # standing on the level start plateau


def test_evaluate_p_amp_default_is_the_thesis_text_and_bad_amplitudes_exit_2(capsys) -> None:
    import argparse

    from app.commands import evaluate as evaluate_cmd
    from app.learning.evaluate import P_AMP_THESIS

    parser = argparse.ArgumentParser()
    evaluate_cmd.add_parser(parser.add_subparsers())
    args = parser.parse_args(["evaluate", "--experiment", "constant"])
    assert tuple(args.p_amp) == P_AMP_THESIS
    assert main(["evaluate", "--experiment", "constant", "--p-amp", "0.1", "-0.1", "0.2"]) == 2
    assert "--p-amp" in capsys.readouterr().err


def test_evaluate_p_amp_scales_the_ee_command() -> None:
    """Half the amplitudes are reported, and the EE follows the smaller (reachable) path closer."""
    run = dict(experiment_name="sinusoidal", terrain="flat", locomotion="kinematic", robot="b1_z1", seed=0)
    full = evaluate(**run, duration_s=3.0)
    half = evaluate(**run, duration_s=3.0, p_amp=(0.15, 0.15, 0.3))
    assert half["p_amp_m"] == [0.15, 0.15, 0.3] and full["p_amp_m"] == [0.3, 0.3, 0.6]
    assert half["p_err_m"] < full["p_err_m"]


def test_held_out_schedules_reorder_the_gaits_and_shift_the_arm() -> None:
    """``cycle`` and ``p_shift_s`` change only what they name; the defaults are Table 6.1's
    schedule exactly."""
    from app.learning.evaluate import CYCLE, experiment
    from lta_control.gait.gait_table import Gait

    for name in ("constant", "sinusoidal"):
        base = experiment(name)
        same = experiment(name, cycle=CYCLE, p_shift_s=0.0)
        held = experiment(name, cycle=(Gait.hop, Gait.trot), p_shift_s=5.0)
        for t in (0.5, 1.2, 2.9, 3.4, 6.0, 10.7):
            (c0, d0), (c1, d1), (c2, d2) = base(t), same(t), held(t)
            assert (c0, d0.tolist()) == (c1, d1.tolist())
            if t < 1.0:
                assert c2.gait is Gait.stand and not d2.any()
                continue
            assert c2.gait is (Gait.hop, Gait.trot)[int((t - 1.0) // 2.0) % 2]
            assert (c2.vx, c2.wz) == (c0.vx, c0.wz)  # the velocity command is untouched
            if t >= 1.5:  # past the 0.5 s ramp: the sinusoids read 5 s later
                np.testing.assert_allclose(d2, base(t + 5.0)[1], atol=1e-12)


def test_evaluate_cycle_is_reported_and_a_bad_gait_exits_2(capsys) -> None:
    r = evaluate("constant", "flat", "lta-m", "b1_z1", seed=0, duration_s=2.0, cycle=("hop",), p_shift_s=1.5)
    assert r["cycle"] == ["hop"] and r["p_shift_s"] == 1.5
    assert r["gaits"][:1] == ["stand"] and set(r["gaits"]) <= {"stand", "hop"}
    assert main(["evaluate", "--experiment", "constant", "--cycle", "trot", "gallop"]) == 2
    err = capsys.readouterr().err
    assert "--cycle" in err and "unknown gait 'gallop'" in err
