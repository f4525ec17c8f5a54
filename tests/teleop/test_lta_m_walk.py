"""TS4 walking with π_LM (``TeleopConfig.ts4_locomotion = "lta-m"``) on real MuJoCo, and the
``[teleop]`` table of the serve/replay ``--config`` TOML that selects it.

The claims: the right hand's forward offset walks the base forward with the shipped π_LM
(no fall, no QP failure), the EE holds its TS4-entry pose in the M_cmd frames (x, y in the
base-yaw frame, z a world height; orientation in the base-yaw frame) while the base trots,
and releasing TS4 comes back to stance — four feet down, the hand-over to TS0 without a
torque step, the robot not creeping away after.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from app.backends.mujoco_sim import MujocoSim
from app.cli import main
from app.commands.teleop_toml import TeleopTomlError, load_teleop_toml
from app.learning.ts4_policy import load_ts4_policy
from lta_control.teleop.config import TeleopConfig, TeleopConfigError
from lta_control.teleop.controller import TeleopController
from lta_control.teleop.lta_m_walk import LtaMWalk
from lta_control.types import HandPose, MeasuredState, OperatorFrame
from robots import registry

DT = 0.002


def _flex(code: str) -> np.ndarray:
    return np.array([1.3 if c == "1" else 0.0 for c in code])


def _ee_in_mcmd_frames(ctl: TeleopController, m: MeasuredState, data) -> tuple[np.ndarray, np.ndarray]:
    """The measured EE (true base, measured joints) as [x, y base-yaw frame, z world] and
    its rotation in the base-yaw frame."""
    q = pin.neutral(ctl.kin.model)
    q[:3], q[3:7] = m.base_pos, m.base_quat
    q[ctl.frames.iq] = m.q
    pin.framesForwardKinematics(ctl.kin.model, data, q)
    Me = data.oMf[ctl.frames.ee]
    R = pin.Quaternion(m.base_quat[3], *m.base_quat[:3]).toRotationMatrix()
    yaw = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    d = Me.translation - m.base_pos
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], Me.translation[2]]), Rz.T @ Me.rotation


def test_ts4_walks_with_pi_lm_holding_the_ee_and_settles_on_four_feet():
    desc = registry.get("b1_z1")
    cfg = TeleopConfig(ts4_gait="trot", ts4_locomotion="lta-m")
    ctl = TeleopController(desc, cfg, ts4_policy=load_ts4_policy(cfg))
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    data = ctl.kin.model.createData()
    hand0 = np.array([0.35, -0.25, 0.25])
    left = HandPose(np.array([0.35, 0.25, 0.25]), np.eye(3))
    x0 = sim.read().base_pos[0]
    entry = None
    p_err, r_err = [], []
    tau_prev = None
    handover_step = None
    x_stop = None
    for i in range(round(9.0 / DT)):
        t = i * DT
        ts4 = 0.5 <= t < 5.5
        dp = np.array([0.3, 0.0, 0.0]) if 1.0 <= t < 5.0 else np.zeros(3)
        codes = ("10110", "11111") if ts4 else ("00000", "00000")
        frame = OperatorFrame(
            t, HandPose(hand0 + dp, np.eye(3)), left, None, _flex(codes[0]), _flex(codes[1])
        )
        m = sim.read()
        before = ctl.strategy_name
        jc = ctl.step(t, m, frame)
        tau = jc.kp * (jc.q - m.q) + jc.kd * (jc.dq - m.dq) + jc.tau_ff  # what the PD applies
        if before == "TS4" and ctl.strategy_name == "TS0":
            handover_step = float(np.max(np.abs(tau - tau_prev)))
        tau_prev = tau
        sim.send(jc)
        sim.advance(DT)
        assert m.base_pos[2] > 0.35, f"fell at t={t:.2f}"
        if ctl.strategy_name == "TS4":
            assert isinstance(ctl.strategy, LtaMWalk)
            p, R = _ee_in_mcmd_frames(ctl, m, data)
            if entry is None:
                entry = (p, R)
            p_err.append(np.linalg.norm(p - entry[0]))
            r_err.append(np.linalg.norm(pin.log3(entry[1].T @ R)))
        if abs(t - 7.0) < 1e-9:
            x_stop = sim.read().base_pos[0]
    assert ctl.qp_failures == 0, ctl.last_error
    names = [n for n, _ in ctl.transitions]
    assert names == ["TS0", "TS4", "TS0"], ctl.transitions
    m = sim.read()
    # 0.29 m/s (0.3 m less the 1 cm deadband) for 4 s = 1.16 m; measured 1.30 m.
    assert m.base_pos[0] - x0 > 0.8
    # The EE holds its entry pose in the M_cmd frames while the base trots (measured: at
    # most 3.6 cm and 0.06 rad, median 1.7 cm; the welded kinematic walker: 5.0 cm, 0.08 rad).
    assert len(p_err) > 2000
    assert max(p_err) < 0.05 and float(np.median(p_err)) < 0.025, (max(p_err), np.median(p_err))
    assert max(r_err) < 0.12, max(r_err)
    # Back to stance: four feet down, in TS0 within 1.5 s of letting go, the hand-over
    # without a torque step (measured 1.9 N m; handing over π_LM's set-points: 33 N m).
    assert m.foot_contact.all()
    assert ctl.transitions[-1][1] < 7.0, ctl.transitions
    assert handover_step is not None and handover_step < 6.0, handover_step
    assert x_stop is not None and abs(m.base_pos[0] - x_stop) < 0.05
    assert np.linalg.norm(m.base_lin_vel[:2]) < 0.1


def test_without_a_measurement_ts4_lta_m_holds():
    """IK only (no sensors): nothing for π_LM to act on; TS4 holds the IK state, then leaves."""
    cfg = TeleopConfig(ts4_gait="trot", ts4_locomotion="lta-m")
    ctl = TeleopController(registry.get("b1_z1"), cfg, ts4_policy=load_ts4_policy(cfg))
    hand = HandPose(np.array([0.65, -0.25, 0.25]), np.eye(3))
    q_before = None
    for i in range(500):
        t = i * DT
        codes = ("10110", "11111") if i < 300 else ("00000", "00000")
        ctl.step(t, None, OperatorFrame(t, hand, hand, None, _flex(codes[0]), _flex(codes[1])))
        if ctl.strategy_name == "TS4" and q_before is None:
            q_before = ctl.q.copy()
    assert q_before is not None
    assert [n for n, _ in ctl.transitions] == ["TS0", "TS4", "TS0"]
    np.testing.assert_array_equal(ctl.q, q_before)


def test_the_teleop_table_selects_ts4_locomotion_and_names_bad_fields(tmp_path: Path):
    f = tmp_path / "c.toml"
    f.write_text('realtime = false\n[teleop]\nts4_gait = "trot"\nts4_locomotion = "lta-m"\n')
    cfg = load_teleop_toml(f)
    assert (cfg.ts4_gait, cfg.ts4_locomotion) == ("trot", "lta-m")
    assert load_teleop_toml(tmp_path / "c.toml").ts4_velocity_gain == TeleopConfig().ts4_velocity_gain
    f.write_text('[teleop]\nts4_gait = "trot"\nts4_locomotion = "learned"\n')
    with pytest.raises(TeleopTomlError, match=r"c\.toml: teleop\.ts4_locomotion 'learned'.*kinematic.*lta-m"):
        load_teleop_toml(f)
    f.write_text('[teleop]\nts4_locomotion = "lta-m"\n')  # ts4_gait stays "crawl"
    with pytest.raises(TeleopTomlError, match=r"c\.toml: teleop\.ts4_locomotion .*ts4_gait is \"crawl\""):
        load_teleop_toml(f)
    f.write_text('[teleop]\nts4_locomotoin = "lta-m"\n')
    with pytest.raises(TeleopTomlError, match=r"unknown key teleop\.'ts4_locomotoin'"):
        load_teleop_toml(f)
    f.write_text("[teleop\n")
    with pytest.raises(TeleopTomlError, match=r"c\.toml"):
        load_teleop_toml(f)
    with pytest.raises(TeleopConfigError, match="ts4_policy"):
        TeleopController(registry.get("b1_z1"), TeleopConfig(ts4_gait="trot", ts4_locomotion="lta-m"))


def test_serve_and_replay_read_ts4_locomotion_from_config(tmp_path: Path, capsys):
    from app.commands import serve

    f = tmp_path / "serve.toml"
    f.write_text('[teleop]\nts4_gait = "trot"\nts4_locomotion = "lta-m"\n')
    parser = argparse.ArgumentParser()
    serve.add_parser(parser.add_subparsers(dest="command"))
    cfg = serve.load_serve_config(parser.parse_args(["serve", "--config", str(f)]))
    assert (cfg.teleop.ts4_gait, cfg.teleop.ts4_locomotion) == ("trot", "lta-m")
    f.write_text('[teleop]\nts4_gait = "trot"\nts4_locomotion = "fast"\n')
    with pytest.raises(ValueError, match=r"serve\.toml: teleop\.ts4_locomotion 'fast'"):
        serve.load_serve_config(parser.parse_args(["serve", "--config", str(f)]))
    clip = Path(__file__).resolve().parents[2] / "recordings" / "sample_all_strategies.bvh"
    assert main(["replay", str(clip), "--config", str(f), "--duration", "0.1"]) == 2
    assert "teleop.ts4_locomotion 'fast'" in capsys.readouterr().err
    # go2_z1 has no shipped π_LM: refused at start, not when TS4 is entered.
    f.write_text('[teleop]\nts4_gait = "trot"\nts4_locomotion = "lta-m"\n')
    assert main(["replay", str(clip), "--robot", "go2_z1", "--config", str(f), "--duration", "0.1"]) == 2
    assert "go2_z1" in capsys.readouterr().err
