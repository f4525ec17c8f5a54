"""TeleopController end to end on b1_z1: synthetic operator frames in, joint commands out.

No MuJoCo (measured=None): the IK model is the robot. Positions are read by forward
kinematics of the commanded configuration on a separate pinocchio model.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.controller import TeleopController
from lta_control.teleop.direct_controller import DirectController
from lta_control.types import HandPose, JointCommand, OperatorFrame
from lta_control.wbc.constraints import HaltConstraint
from robots import registry
from robots.description import FOOT_ORDER

DT = 0.002
HAND0 = HandPose(np.array([0.35, -0.25, 0.25]), np.eye(3))
LEFT_HAND = HandPose(np.array([0.35, 0.25, 0.25]), np.eye(3))
CODES = {
    "TS0": ("00000", "00000"),
    "TS1a": ("00000", "11111"),
    "TS1b": ("00000", "00111"),
    "TS1c": ("00000", "01111"),
    "TS2a": ("11111", "01111"),
    "TS3a": ("01111", "00111"),
    "TS5": ("11111", "11111"),
}


@pytest.fixture(scope="module")
def desc():
    return registry.get("b1_z1")


@pytest.fixture(scope="module")
def model(desc) -> tuple[pin.Model, pin.Data]:
    m = pin.buildModelFromXML(desc.urdf_xml, pin.JointModelFreeFlyer())
    return m, m.createData()


def flexion(code: str) -> np.ndarray:
    return np.array([1.3 if c == "1" else 0.0 for c in code])


def moved(dp=(0.0, 0.0, 0.0), yaw: float = 0.0, base: HandPose = HAND0) -> HandPose:
    R = pin.exp3(np.array([0.0, 0.0, yaw])) @ base.rotation
    return HandPose(base.position + np.asarray(dp, dtype=float), R)


class Driver:
    """Steps a controller at 500 Hz and keeps every command."""

    def __init__(self, ctl: TeleopController, model) -> None:
        self.ctl = ctl
        self.model, self.data = model
        self.t = 0.0
        self.i = 0
        self.cmds: list[JointCommand] = []
        self.names: list[str] = []

    def tick(self, frame: OperatorFrame | None) -> JointCommand:
        cmd = self.ctl.step(self.t, None, frame)
        self.cmds.append(cmd)
        self.names.append(self.ctl.strategy_name)
        self.i += 1
        self.t = self.i * DT
        return cmd

    def run(
        self,
        seconds: float,
        strategy: str,
        hand: HandPose | Callable[[float], HandPose] = HAND0,
        every: Callable[[Driver], None] | None = None,
    ) -> None:
        left, right = CODES[strategy]
        for _ in range(round(seconds / DT)):
            h = hand(self.t) if callable(hand) else hand
            self.tick(OperatorFrame(self.t, h, LEFT_HAND, None, flexion(right), flexion(left)))
            if every is not None:
                every(self)

    def fk(self, frame: str) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, self.ctl.q)
        return self.data.oMf[self.model.getFrameId(frame)].copy()

    def feet(self) -> dict[str, np.ndarray]:
        return {k: self.fk(self.ctl.desc.foot_frames[k]).translation for k in FOOT_ORDER}


def enter(drv: Driver, strategy: str, seconds: float = 0.3) -> None:
    drv.run(seconds, strategy)
    assert drv.ctl.strategy_name == strategy


@pytest.fixture
def drv(desc, model) -> Driver:
    return Driver(TeleopController(desc), model)


def max_foot_motion(drv: Driver, feet0: dict[str, np.ndarray]) -> float:
    return max(float(np.linalg.norm(p - feet0[k])) for k, p in drv.feet().items())


# -- TS0 ---------------------------------------------------------------------------------------


def test_ts0_holds_the_command(drv, desc):
    drv.run(0.5, "TS0", hand=lambda t: moved((0.3 * t, 0.1 * t, 0.0), yaw=t))
    q0 = drv.cmds[0].q
    assert all(np.array_equal(c.q, q0) for c in drv.cmds)
    assert all(np.all(c.dq == 0.0) for c in drv.cmds)
    home = np.array([desc.gripper_open if j.name == desc.gripper_joint else j.home for j in desc.joints])
    assert np.allclose(q0, home)
    assert set(drv.names) == {"TS0"}


# -- TS1 ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("mu", [1.0, 0.5])
def test_ts1a_hand_forward_moves_ee_feet_stay(desc, model, mu):
    drv = Driver(TeleopController(desc, TeleopConfig(mu_position=mu)), model)
    enter(drv, "TS1a")
    M0, feet0 = drv.fk(desc.ee_frame), drv.feet()
    drv.run(0.6, "TS1a", hand=moved((0.05, 0.0, 0.0)))
    M = drv.fk(desc.ee_frame)
    assert np.allclose(M.translation - M0.translation, [0.05 * mu, 0.0, 0.0], atol=1e-3)
    assert np.linalg.norm(pin.log3(M.rotation @ M0.rotation.T)) < 1e-2
    assert max_foot_motion(drv, feet0) < 5e-4


def test_ts1b_rotates_ee_and_keeps_its_position(drv, desc):
    enter(drv, "TS1b")
    M0, feet0 = drv.fk(desc.ee_frame), drv.feet()
    drv.run(0.6, "TS1b", hand=moved((0.05, 0.03, 0.0), yaw=0.3))  # translation is ignored in TS1b
    M = drv.fk(desc.ee_frame)
    assert np.linalg.norm(M.translation - M0.translation) < 1e-3
    assert np.allclose(pin.log3(M.rotation @ M0.rotation.T), [0.0, 0.0, 0.3], atol=1e-2)
    assert max_foot_motion(drv, feet0) < 5e-4


def test_ts1c_moves_ee_and_keeps_its_orientation(drv, desc):
    enter(drv, "TS1c")
    M0, feet0 = drv.fk(desc.ee_frame), drv.feet()
    drv.run(0.6, "TS1c", hand=moved((0.0, 0.05, 0.03), yaw=0.4))  # rotation is ignored in TS1c
    M = drv.fk(desc.ee_frame)
    assert np.allclose(M.translation - M0.translation, [0.0, 0.05, 0.03], atol=1e-3)
    assert np.linalg.norm(pin.log3(M.rotation @ M0.rotation.T)) < 1e-3
    assert max_foot_motion(drv, feet0) < 5e-4


def test_reentering_ts1a_after_ts0_does_not_jump(drv, desc):
    enter(drv, "TS1a")
    p0 = drv.fk(desc.ee_frame).translation
    drv.run(0.5, "TS1a", hand=moved((0.05, 0.0, 0.0)))
    drv.run(0.4, "TS0", hand=moved((0.05, 0.0, 0.0)))  # open the hand first ...
    assert drv.ctl.strategy_name == "TS0"
    drv.run(0.4, "TS0", hand=moved((0.15, 0.1, 0.0)))  # ... then reposition it
    p_held = drv.fk(desc.ee_frame).translation
    assert np.allclose(p_held - p0, [0.05, 0.0, 0.0], atol=1e-3)
    n = len(drv.cmds)
    drv.run(0.5, "TS1a", hand=moved((0.15, 0.1, 0.0)))  # back to TS1a, hand still
    assert drv.ctl.strategy_name == "TS1a"
    assert np.linalg.norm(drv.fk(desc.ee_frame).translation - p_held) < 1e-3
    assert max(np.abs(c.q - drv.cmds[n - 1].q).max() for c in drv.cmds[n:]) < 0.01
    drv.run(0.5, "TS1a", hand=moved((0.18, 0.1, 0.0)))  # relative motion from the new anchor
    assert np.allclose(drv.fk(desc.ee_frame).translation - p_held, [0.03, 0.0, 0.0], atol=1e-3)


# -- TS2 ---------------------------------------------------------------------------------------


def test_ts2a_moves_base_ee_position_stays(desc, model):
    # Without the stance shanks' orientation holds: with them (default) a lateral base
    # command is mostly resisted in the bare IK (4 of 20 mm), a known limitation
    # reported in the issue note; the strategy's own job is what is checked here.
    drv = Driver(TeleopController(desc, TeleopConfig(w_foot_orientation=0.0)), model)
    enter(drv, "TS2a")
    B0, M0, feet0 = drv.fk(desc.base_frame), drv.fk(desc.ee_frame), drv.feet()
    drv.run(1.0, "TS2a", hand=moved((0.03, 0.02, -0.03)))
    B, M = drv.fk(desc.base_frame), drv.fk(desc.ee_frame)
    assert np.allclose(B.translation - B0.translation, [0.03, 0.02, -0.03], atol=3e-3)
    assert np.linalg.norm(M.translation - M0.translation) < 5e-4
    assert max_foot_motion(drv, feet0) < 5e-4


# -- TS5 ---------------------------------------------------------------------------------------


def test_ts5_drives_joints_home(desc, model):
    ctl = TeleopController(desc)
    q = ctl.frames.home_q()
    arm_iq = ctl.frames.arm_iv + 1
    q[arm_iq] += np.array([0.4, -0.3, 0.3, 0.3, -0.4, 0.5])
    ctl.reset(q)
    drv = Driver(ctl, model)
    home = ctl.frames.home_q()
    err = []
    drv.run(1.5, "TS5", every=lambda d: err.append(float(np.linalg.norm(d.ctl.q[arm_iq] - home[arm_iq]))))
    assert drv.ctl.strategy_name == "TS5"
    err = np.array(err)
    switched = int(np.argmax(np.array(drv.names) == "TS5"))
    assert np.allclose(err[:switched], err[0])  # TS0 before the debounce: nothing moves
    assert np.all(np.diff(err[switched:]) <= 1e-9)
    assert err[-1] < 0.15 * err[0]


# -- TS3 ---------------------------------------------------------------------------------------


def test_posture_change_in_ts3_lowers_foot_before_next_strategy(desc, model):
    # Phase logic under test, without MuJoCo. From the home pose the stance shanks'
    # orientation holds stall the default-weight CoM shift short of the lift-off
    # depth in the bare IK (a known limitation, see the issue note); a stiffer CoM
    # task gets the foot up so the lowering can be checked.
    drv = Driver(TeleopController(desc, TeleopConfig(w_com=10.0)), model)
    ctl = drv.ctl
    foot_frame = desc.foot_frames["FR"]
    z_ground = drv.fk(foot_frame).translation[2]
    drv.run(3.0, "TS3a")
    assert ctl.strategy_name == "TS3a" and ctl.strategy.phase == "teleop"
    assert drv.fk(foot_frame).translation[2] - z_ground == pytest.approx(ctl.config.foot_clearance, abs=2e-3)
    drv.run(0.3, "TS3a", hand=moved((0.04, 0.0, 0.02)))  # foot follows the hand
    assert drv.fk(foot_frame).translation[2] - z_ground > ctl.config.foot_clearance + 0.01
    log: list[tuple[str, float, str]] = []
    drv.run(
        2.5,
        "TS1a",
        every=lambda d: log.append(
            (
                d.ctl.strategy_name,
                d.fk(foot_frame).translation[2],
                d.ctl.strategy.phase if d.ctl.strategy_name == "TS3a" else "",
            )
        ),
    )
    names = [n for n, _, _ in log]
    assert names[-1] == "TS1a"
    first = names.index("TS1a")
    assert all(n == "TS3a" for n in names[:first])
    phases = [p for _, _, p in log[:first]]
    assert "lower" in phases and "recenter" not in phases  # four feet down: the switch goes on
    # The foot is down (at the height it left) before TS1a starts, and stays there.
    assert log[first - 1][1] == pytest.approx(z_ground, abs=1e-3)
    assert all(abs(z - z_ground) < 1e-3 for _, z, _ in log[first:])
    assert ctl.stance == FOOT_ORDER


# -- command format, stream loss, failures -----------------------------------------------------


def test_joint_commands_finite_in_limits_and_in_description_order(drv, desc, model):
    m, _ = model
    idx = np.array([m.idx_qs[m.getJointId(j.name)] for j in desc.joints])
    lower = np.array([j.lower for j in desc.joints])
    upper = np.array([j.upper for j in desc.joints])
    drv.run(0.5, "TS1a", hand=lambda t: moved((0.2 * t, -0.1 * t, 0.1 * t), yaw=0.5 * t))
    drv.run(0.5, "TS2a", hand=lambda t: moved((0.0, 0.05 * np.sin(t), -0.03)))
    drv.run(0.5, "TS5")
    assert {"TS1a", "TS2a", "TS5"} <= set(drv.names)
    n = len(desc.joints)
    for cmd in drv.cmds:
        for arr in (cmd.q, cmd.dq, cmd.tau_ff, cmd.kp, cmd.kd):
            assert arr.shape == (n,) and np.all(np.isfinite(arr))
        assert np.all(cmd.q >= lower) and np.all(cmd.q <= upper)
        assert np.all(np.abs(cmd.dq) <= np.array([j.velocity for j in desc.joints]) / 2 + 1e-9)
    assert np.array_equal(drv.cmds[-1].q, drv.ctl.q[idx])
    assert np.array_equal(drv.cmds[-1].kp, [j.kp for j in desc.joints])
    assert np.array_equal(drv.cmds[-1].kd, [j.kd for j in desc.joints])


def test_dropped_stream_goes_to_ts0_within_timeout(drv, desc):
    enter(drv, "TS1a")
    drv.run(0.2, "TS1a", hand=moved((0.02, 0.0, 0.0)))
    t_last = drv.t - DT
    timeout = drv.ctl.config.stream_timeout_s
    while drv.ctl.strategy_name != "TS0":
        drv.tick(None)
        assert drv.t - t_last <= timeout + 2 * DT + 1e-9
    q_hold = drv.cmds[-1].q
    for _ in range(100):
        cmd = drv.tick(None)
        assert np.array_equal(cmd.q, q_hold) and np.all(cmd.dq == 0.0)


def test_invalid_frames_go_to_ts0_within_timeout(drv, desc):
    enter(drv, "TS1a")
    t_last = drv.t - DT
    left, right = CODES["TS1a"]
    while drv.ctl.strategy_name != "TS0":
        drv.tick(OperatorFrame(drv.t, HAND0, LEFT_HAND, None, flexion(right), flexion(left), valid=False))
        assert drv.t - t_last <= drv.ctl.config.stream_timeout_s + 2 * DT + 1e-9


def test_failed_qp_holds_last_command(drv, desc):
    enter(drv, "TS1a")
    ctl = drv.ctl
    a = ctl.ik.add_constraint(
        HaltConstraint(ctl.kin, desc.ee_frame, np.array([1, 1, 1, 0, 0, 0], bool), name="x")
    )
    b = ctl.ik.add_constraint(
        HaltConstraint(ctl.kin, desc.ee_frame, np.array([1, 1, 1, 0, 0, 0], bool), name="y")
    )
    b.p_lock = a.p_lock + np.array([0.0, 0.0, 0.01])  # contradictory: the QP is infeasible
    q_before = drv.cmds[-1].q
    cmd = drv.tick(
        OperatorFrame(drv.t, moved((0.05, 0, 0)), LEFT_HAND, None, flexion("11111"), flexion("00000"))
    )
    assert ctl.qp_failures == 1 and ctl.last_error and "infeasible" in ctl.last_error
    assert np.array_equal(cmd.q, q_before) and np.all(cmd.dq == 0.0)


# -- DirectController (thesis Fig. 3.5 baseline) ------------------------------------------------------


def test_direct_ts1a_moves_only_arm_joints(desc, model):
    drv = Driver(DirectController(desc), model)
    enter(drv, "TS1a")
    q0, p0 = drv.ctl.q.copy(), drv.fk(desc.ee_frame).translation
    drv.run(0.6, "TS1a", hand=moved((0.05, 0.0, 0.03)))
    q = drv.ctl.q
    arm_iq = drv.ctl.frames.arm_iv + 1
    others = np.setdiff1d(np.arange(7, q.size), np.append(arm_iq, drv.ctl.frames.gripper_iq))
    assert np.abs(q[:7] - q0[:7]).max() < 1e-12  # base
    assert np.abs(q[others] - q0[others]).max() < 1e-12  # legs
    assert np.abs(q[arm_iq] - q0[arm_iq]).max() > 0.01
    assert np.allclose(drv.fk(desc.ee_frame).translation - p0, [0.05, 0.0, 0.03], atol=2e-3)


def test_strategies_hand_their_problem_to_the_controller(desc, model):
    """TS1a returns its problem (base hold + EE task on top of the joint task and the four
    halted feet); the direct baseline installs only the commanded limb's task."""
    wbc = Driver(TeleopController(desc), model)
    enter(wbc, "TS1a")
    ik, prob = wbc.ctl.ik, wbc.ctl.problem
    frames_of = {getattr(t, "frame", None) for t in ik.tasks}
    assert {desc.ee_frame, desc.base_frame} <= frames_of
    assert sorted(prob.halts) == sorted(FOOT_ORDER) and prob.polygon is not None
    assert all(ik.has_constraint(h) for h in prob.halts.values())
    assert wbc.ctl.ee_target is not None and not prob.ee_halted
    direct = Driver(DirectController(desc), model)
    enter(direct, "TS1a")
    assert [getattr(t, "frame", None) for t in direct.ctl.ik.tasks] == [desc.ee_frame]
    assert direct.ctl.ik.constraints == []
    enter(wbc, "TS2a")
    assert wbc.ctl.problem.ee_halted and wbc.ctl.ee_target is None
