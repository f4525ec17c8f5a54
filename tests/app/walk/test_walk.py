"""Walking b1_z1 in MuJoCo: BGS + IK-WBC walker + state estimator, closed loop (thesis Ch. 4-5).

The controller sees only the estimator's state (IMU and encoders with seeded noise);
the simulator's ground truth scores the run. Physical claims, checked in simulation:
trot at 0.5 m/s and turns at 0.5 rad/s without falling, the static crawl walks, the
Froude-governed gait ladder runs up and down, the estimator's drift stays bounded.
"""

from __future__ import annotations

import json

import pytest

from app.cli import main
from app.walk.run import WalkConfig, run_walk
from app.walk.velocity_profile import load_csv, parse
from lta_control.policies.kinematic_walker import WalkerConfig


def walk(gait: str, profile: str, duration: float, **kw) -> dict:
    return run_walk(WalkConfig(gait=gait, duration_s=duration, **kw), parse(profile, duration))


def test_trot_reaches_half_a_metre_per_second():
    # 1 s stand, 1 s ramp to 0.5 m/s, 3.5 s hold, 1 s ramp down, 1.5 s rest.
    r = walk("trot", "ramp:0.5:0.5", 8.0, seed=1)
    assert not r["fell"], r
    assert r["qp_failures"] == 0
    # Distance the command asks for: 0.5 m/s x (1 + 3.5) s = 2.25 m.
    assert r["distance_m"] == pytest.approx(2.25, rel=0.15)
    assert r["velocity_tracking_error"]["median"] < 0.1
    assert r["max_roll_rad"] < 0.25 and r["max_pitch_rad"] < 0.25
    assert set(r["gait_time_s"]) <= {"stand", "trot", "transition"}
    assert r["gait_time_s"]["trot"] > 6.0
    # Contact tracking: a kinematic trot lands roughly on time.
    assert r["c_err_avg_mean"] < 0.25
    assert 0.0 < r["tau_pct_mean"] < 1.0


def test_trot_turns_at_half_a_radian_per_second(tmp_path):
    f = tmp_path / "turn.csv"
    f.write_text("t,vx,vy,wz\n0,0,0,0\n1,0,0,0\n2,0,0,0.5\n6,0,0,0.5\n7,0,0,0\n")
    r = run_walk(WalkConfig(gait="trot", duration_s=8.0, seed=2), load_csv(f))
    assert not r["fell"], r
    assert r["yaw_rate_tracking_error"]["median"] < 0.15
    # Commanded: 0.5 rad/s x (0.5 + 4 + 0.5) s = 2.5 rad.
    assert r["heading_change_rad"] == pytest.approx(2.5, rel=0.2)
    assert r["distance_m"] < 0.3  # turning on the spot
    assert r["max_roll_rad"] < 0.25


def test_amble_holds_at_0_75_mps_with_attitude_damping_and_rolls_over_without():
    # Table 5.1's amble stands on two same-side feet for 40 % of each cycle. Without the
    # walker's attitude damping the body rolls in a slow growing oscillation and falls
    # (at ~5.3 s on this seed); with it, it walks the whole ramp level.
    r = walk("amble", "ramp:0.75:0.5", 8.0, seed=0)
    assert not r["fell"], r
    assert r["max_roll_rad"] < 0.2
    # commanded: 0.75 m/s x (1.5 + 2.5) s (the two ramps' halves + the hold) = 3.0 m; the
    # amble outruns it (3.9 m on this seed: its median speed error is 0.16 m/s)
    assert r["distance_m"] == pytest.approx(3.0, rel=0.35)
    off = WalkerConfig(attitude_damping=0.0)
    r0 = walk("amble", "ramp:0.75:0.5", 8.0, seed=0, walker=off)
    assert r0["fell"] and r0["max_roll_rad"] > 0.5, r0


def test_estimator_drift_over_20_s_of_trotting():
    r = walk("trot", "ramp:0.4:0.4", 20.0, seed=3)
    assert not r["fell"]
    se = r["se_drift"]
    # Leg odometry + IMU: position error grows slowly (no absolute reference).
    assert se["position_m"] < 0.5, se
    assert se["velocity_mps"] < 0.15, se


def test_static_crawl_walks_at_0_15_mps():
    # The command at walk's default 10 s: 1 s stand, 1.5 s ramp to 0.15 m/s, 4.5 s
    # hold, 1.5 s ramp down, 1.5 s rest. The crawl overlaps its CoM motion with the shifts
    # and swings (0.35 + 0.25 s per leg, ~0.36 m steps at 0.15 m/s); the old one (CoM parked
    # per shift and swing) made 0.13 m in 10 s.
    r = walk("crawl", "ramp:0.15:0.1", 10.0, seed=4)
    assert not r["fell"], r
    assert r["max_roll_rad"] < 0.15 and r["max_pitch_rad"] < 0.15
    # Distance the command asks for: 0.15 m/s x (1.5 + 4.5) s = 0.9 m.
    assert r["distance_m"] == pytest.approx(0.9, rel=0.1)
    # The goal. Mostly the sideways sway, which MovingCrawlConfig.com_margin sizes
    # (measured: 0.041-0.046 m/s over seeds 0-5; 0.085-0.09 at the old 0.04 m margin).
    assert r["velocity_tracking_error"]["median"] <= 0.05
    assert r["crawl_max_speed"] >= 0.15  # scored against the command itself, not a lower cap
    # Its reference is com_margin inside every swing's triangle (tests/gait/test_moving_crawl.py);
    # the simulated CoM is inside the simulated stance triangle for most swing ticks only:
    # not fully static in MuJoCo.
    assert r["crawl_swing_com_margin_m"]["median"] > 0.0


def test_static_crawl_turns(tmp_path):
    f = tmp_path / "crawl_turn.csv"
    f.write_text("t,vx,vy,wz\n0,0,0,0\n1,0.03,0,0.1\n")
    r = run_walk(WalkConfig(gait="crawl", duration_s=12.0, seed=6), load_csv(f))
    assert not r["fell"], r
    assert r["heading_change_rad"] > 0.2
    assert r["max_roll_rad"] < 0.15


def test_static_crawl_walks_backward_sideways_and_turns_in_place(tmp_path):
    # Each at its cap (MovingCrawlConfig: backward 0.05 m/s, sideways 0.04 m/s, 0.1 rad/s).
    # Without the CoM velocity damping each of these fell within ~3-7 s, even at 0.03 m/s.
    f = tmp_path / "crawl_omni.csv"
    f.write_text(
        "t,vx,vy,wz\n0,0,0,0\n1,0,0,0\n1.5,-0.05,0,0\n4,-0.05,0,0\n4.5,0,0.04,0\n7,0,0.04,0\n"
        "7.5,0,0,0.1\n10,0,0,0.1\n10.5,0,0,0\n"
    )
    r = run_walk(WalkConfig(gait="crawl", duration_s=11.0, seed=2), load_csv(f))
    assert not r["fell"], r
    assert r["max_roll_rad"] < 0.15 and r["max_pitch_rad"] < 0.15
    # Commanded: ~0.15 m back, ~0.12 m sideways (0.19 m net), then 0.3 rad of turn.
    assert 0.12 < r["distance_m"] < 0.3
    assert r["heading_change_rad"] == pytest.approx(0.3, abs=0.06)


def test_trot_on_go2_z1():
    r = walk("trot", "ramp:0.5:0.5", 7.0, seed=7, robot="go2_z1")
    assert not r["fell"], r
    assert r["distance_m"] == pytest.approx(0.5 * 3.5, rel=0.2)
    assert r["velocity_tracking_error"]["median"] < 0.1


def test_froude_ladder_up_and_down_with_bio_transitions():
    r = walk("auto", "ramp:1.2:0.4", 11.0, seed=5, method="bio")
    assert not r["fell"], r
    up = [(t["from"], t["to"]) for t in r["transitions"]]
    assert up[:3] == [("stand", "amble_ch4"), ("amble_ch4", "walking_trot"), ("walking_trot", "trot")]
    assert ("trot", "walking_trot") in up and up[-1][1] in ("stand", "amble_ch4")
    # Every transition finished except, possibly, one still running when the run ended.
    done = r["transitions"][:-1] if r["transitions"][-1]["t_end"] is None else r["transitions"]
    assert all(t["t_end"] >= t["t_start"] for t in done)


def test_profile_gait_column_drives_arbitrary_transitions(tmp_path):
    """Ch. 5 transitions between gaits named in the profile (eqs 5.2-5.3), walking at 0.3 m/s."""
    f = tmp_path / "gaits.csv"
    f.write_text(
        "t,vx,vy,wz,gait\n0,0,0,0,stand\n1,0.3,0,0,trot\n3,0.3,0,0,walking_trot\n5,0.3,0,0,run\n7,0.3,0,0,\n"
    )
    r = run_walk(WalkConfig(gait="trot", duration_s=7.5, seed=8, method="arbitrary"), load_csv(f))
    assert not r["fell"], r
    pairs = [(t["from"], t["to"]) for t in r["transitions"]]
    assert pairs == [("stand", "trot"), ("trot", "walking_trot"), ("walking_trot", "run")]
    assert all(t["t_end"] is not None for t in r["transitions"])
    assert r["gait_time_s"]["run"] > 1.5 and r["gait_time_s"]["walking_trot"] > 1.0


def test_cli_rejects_bad_gait_and_profile_with_named_errors(tmp_path, capsys):
    assert main(["walk", "--gait", "gallop", "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert "gallop" in err and "trot" in err and "crawl" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,vx,vy,wz\n0,0,0,0\n1,fast,0,0\n")
    assert main(["walk", "--profile", str(bad), "--duration", "1"]) == 2
    assert f"{bad}:3" in capsys.readouterr().err
    assert main(["walk", "--method", "smooth", "--duration", "1"]) == 2
    assert "bio" in capsys.readouterr().err


def test_cli_writes_the_report(tmp_path):
    out = tmp_path / "r.json"
    args = ["walk", "--gait", "stand", "--profile", "ramp:0:1", "--duration", "3", "--report", str(out)]
    assert main(args) == 0
    r = json.loads(out.read_text())
    for key in (
        "fell",
        "gait_time_s",
        "transitions",
        "velocity_tracking_error",
        "max_roll_rad",
        "max_pitch_rad",
        "c_err_avg_mean",
        "cot_mean",
        "tau_pct_mean",
        "w_ext_mean",
        "stride_cv",
        "se_drift",
    ):
        assert key in r
    assert r["fell"] is False and r["gait_time_s"] == {"stand": pytest.approx(3.0)}


def test_ts4_trots_after_the_right_hand_and_stops_on_four_feet():
    """TS4 with ts4_gait="trot": the hand's 0.3 m forward offset is U_cmd = 0.3 m/s."""
    import numpy as np

    from app.backends.mujoco_sim import MujocoSim
    from lta_control.teleop.config import TeleopConfig
    from lta_control.teleop.controller import TeleopController
    from lta_control.types import HandPose, OperatorFrame
    from robots import registry

    def flex(code: str) -> np.ndarray:
        return np.array([1.3 if c == "1" else 0.0 for c in code])

    desc = registry.get("b1_z1")
    ctl = TeleopController(desc, TeleopConfig(ts4_gait="trot"))
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    hand0 = np.array([0.35, -0.25, 0.25])
    left = HandPose(np.array([0.35, 0.25, 0.25]), np.eye(3))
    x0 = sim.read().base_pos[0]
    x_stop = None
    for i in range(round(9.0 / 0.002)):
        t = i * 0.002
        ts4 = 0.5 <= t < 5.5
        dp = np.array([0.3, 0.0, 0.0]) if 1.0 <= t < 5.0 else np.zeros(3)
        hand = HandPose(hand0 + dp, np.eye(3))
        codes = ("10110", "11111") if ts4 else ("00000", "00000")
        frame = OperatorFrame(t, hand, left, None, flex(codes[0]), flex(codes[1]))
        m = sim.read()
        sim.send(ctl.step(t, m, frame))
        sim.advance(0.002)
        if abs(t - 7.0) < 1e-9:
            x_stop = sim.read().base_pos[0]
        assert m.base_pos[2] > 0.35, f"fell at t={t:.2f}"
    names = [n for n, _ in ctl.transitions]
    assert "TS4" in names and names[-1] == "TS0"
    m = sim.read()
    # 0.3 m/s for 4 s (less the ramp of the gait start): well over a metre.
    assert m.base_pos[0] - x0 > 0.8
    assert m.foot_contact.all()
    t_ts0 = ctl.transitions[-1][1]
    assert t_ts0 < 7.0, ctl.transitions  # the trot came back to stand within 1.5 s
    # Standing in TS0 the body sways fore-aft on its lightly damped PD legs (B1 Kd 8:
    # ±3 cm, 1.3 s period, decaying) but does not creep away.
    assert x_stop is not None and abs(m.base_pos[0] - x_stop) < 0.05, (ctl.transitions, x_stop)
    assert np.linalg.norm(m.base_lin_vel[:2]) < 0.1


def test_shipped_sample_profile_walks_turns_and_changes_gait():
    from pathlib import Path

    f = Path(__file__).resolve().parents[3] / "recordings" / "profiles" / "walk_turn_gaits.csv"
    r = run_walk(WalkConfig(gait="trot", duration_s=20.0, seed=9, method="arbitrary"), load_csv(f))
    assert not r["fell"], r
    pairs = [(t["from"], t["to"]) for t in r["transitions"]]
    assert pairs == [("stand", "trot"), ("trot", "walking_trot"), ("walking_trot", "run"), ("run", "stand")]
    # ω_z ramps 0 -> 0.4 rad/s over 3 s, holds 3 s, ramps down over 1 s: 2.0 rad.
    assert r["heading_change_rad"] == pytest.approx(2.0, rel=0.2)
    assert r["max_roll_rad"] < 0.25


def test_ts4_walk_after_ts1_keeps_the_arm_where_teleop_left_it():
    """IK only: TS1a moves the EE 10 cm, then TS4 trots in place; the arm stays welded there."""
    import numpy as np

    from lta_control.teleop.config import TeleopConfig
    from lta_control.teleop.controller import TeleopController
    from lta_control.types import HandPose, OperatorFrame
    from robots import registry

    def flex(code: str) -> np.ndarray:
        return np.array([1.3 if c == "1" else 0.0 for c in code])

    desc = registry.get("b1_z1")
    ctl = TeleopController(desc, TeleopConfig(ts4_gait="trot"))
    hand0 = np.array([0.35, -0.25, 0.25])
    left = HandPose(np.array([0.35, 0.25, 0.25]), np.eye(3))
    phases = [(1.5, "11111", "00000", 0.10), (0.8, "00000", "00000", 0.10), (2.0, "10110", "11111", 0.10)]
    t = 0.0
    rel = []
    for dur, right_code, left_code, dx in phases:
        for _ in range(round(dur / 0.002)):
            ramp = min(1.0, t / 1.0)
            hand = HandPose(hand0 + np.array([dx * ramp, 0.0, 0.0]), np.eye(3))
            ctl.step(t, None, OperatorFrame(t, hand, left, None, flex(right_code), flex(left_code)))
            t += 0.002
            if ctl.strategy_name == "TS4":
                M_b = ctl.kin.placement(ctl.frames.base)
                M_e = ctl.kin.placement(ctl.frames.ee)
                rel.append(M_b.rotation.T @ (M_e.translation - M_b.translation))
    assert ctl.qp_failures == 0, ctl.last_error
    assert len(rel) > 500
    rel = np.array(rel)
    # EE in the base frame: constant while trotting (welded), and not back at home.
    assert np.max(np.linalg.norm(rel - rel[0], axis=1)) < 0.005
    home = TeleopController(desc)
    M_b, M_e = home.kin.placement(home.frames.base), home.kin.placement(home.frames.ee)
    assert np.linalg.norm(rel[0] - M_b.rotation.T @ (M_e.translation - M_b.translation)) > 0.05


def test_crawl_step_runs_whatever_ts4_gait_is_configured():
    import numpy as np

    from lta_control.teleop.config import TeleopConfig
    from lta_control.teleop.controller import TeleopController
    from robots import registry

    ctl = TeleopController(registry.get("b1_z1"), TeleopConfig(ts4_gait="trot"))
    for i in range(50):
        cmd = ctl.crawl_step(i * 0.002, None, np.array([0.05, 0.0]), 0.0)
    assert ctl.strategy_name == "TS4" and np.all(np.isfinite(cmd.q))
