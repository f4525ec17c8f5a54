"""Per-tick IK-WBC build + solve time on b1_z1, ours vs placo, in one process.

    python bench/wbc_tick.py [--ticks 2000] [--json out/bench_wbc_tick.json]

For each configuration (TS1a, TS2b, TS3a) the teleoperation controller is driven
into the strategy with synthetic hand frames in closed loop with the MuJoCo
simulation (as in a replay), then ``kin.update`` + ``ik.solve``
(the tick's WBC work: kinematics, every task and constraint, the daqp solve; timed
inside the controller tick) is timed over ``--ticks`` ticks while the right hand moves on a small circle.
placo gets the closest equivalent problem on the same URDF (hard foot position
tasks, EE/base frame tasks, CoM polygon, joint and velocity limits) and is timed
the same way (``update_kinematics`` + ``solve``). Also timed: the whole
controller tick (strategy logic, feed-forward, hand decoding) for our side.
Prints medians and p99 in µs; ``--json`` writes the figures.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.backends.mujoco_sim import MujocoSim
from lta_control.teleop.config import TeleopConfig
from lta_control.teleop.controller import TeleopController
from lta_control.teleop.hand_code import STRATEGY_CODES
from lta_control.types import HandPose, OperatorFrame
from robots import registry
from robots.description import FOOT_ORDER

CONFIGS = ("TS1a", "TS2b", "TS3a")
HAND0 = np.array([0.30, -0.20, 0.15])


def _flexion(code: tuple[int, ...]) -> np.ndarray:
    return np.array([(1.0 if i == 0 else 1.4) if c else 0.05 for i, c in enumerate(code)])


def _codes(strategy: str) -> tuple[np.ndarray, np.ndarray]:
    (left, right) = next(k for k, v in STRATEGY_CODES.items() if v == strategy)
    return _flexion(left), _flexion(right)


def _hand(i: int) -> HandPose:
    a = 2 * np.pi * i / 1000.0
    return HandPose(HAND0 + 0.02 * np.array([np.cos(a) - 1.0, np.sin(a), 0.5 * np.sin(a)]), np.eye(3))


def _stats(samples_s: list[float]) -> dict[str, float]:
    a = np.asarray(samples_s) * 1e6
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": len(a)}


def drive_into(ctl: TeleopController, sim: MujocoSim, strategy: str) -> float:
    """Closed loop with MuJoCo until ``strategy`` is active (and TS3 has lifted its foot)."""
    lf, rf = _codes(strategy)
    t = 0.0
    for _ in range(10000):
        cmd = ctl.step(
            t, sim.read(), OperatorFrame(t, _hand(0), HandPose(np.zeros(3), np.eye(3)), None, rf, lf)
        )
        sim.send(cmd)
        sim.advance(ctl.config.dt)
        t += ctl.config.dt
        s = ctl.strategy
        if s.name == strategy and getattr(s, "phase", "teleop") == "teleop":
            return t
    raise RuntimeError(f"could not reach {strategy} (at {ctl.strategy_name})")


def controller_ticks(strategy: str) -> Iterator[tuple[float, float]]:
    """Our controller in ``strategy``, one closed-loop tick per ``next``: (whole controller
    tick, kin.update + ik.solve inside it), s. Raises if the controller leaves ``strategy``."""
    desc = registry.get("b1_z1")
    # From the home pose the default CoM weight stalls the TS3 shift short of lift-off
    # (known limitation, issue note); a stiffer CoM task gets the foot up. Timing is
    # the point here, and the problem's size is the same.
    ctl = TeleopController(desc, TeleopConfig(w_com=3.0) if strategy == "TS3a" else None)
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    t = drive_into(ctl, sim, strategy)
    lf, rf = _codes(strategy)
    i = 0
    while True:
        frame = OperatorFrame(t, _hand(i), HandPose(np.zeros(3), np.eye(3)), None, rf, lf)
        measured = sim.read()
        t0 = time.perf_counter()
        cmd = ctl.step(t, measured, frame)
        t1 = time.perf_counter()
        sim.send(cmd)
        sim.advance(ctl.config.dt)
        if ctl.strategy_name != strategy:
            raise RuntimeError(f"left {strategy} during the benchmark ({ctl.strategy_name})")
        t += ctl.config.dt
        i += 1
        yield t1 - t0, (ctl.kin_update_us + ctl.qp_solve_us) * 1e-6  # the latter timed inside the tick


def bench_ours(strategy: str, ticks: int) -> dict[str, dict[str, float]]:
    ts = controller_ticks(strategy)
    tick, wbc = zip(*(next(ts) for _ in range(ticks)), strict=True)
    return {"wbc_build_solve": _stats(list(wbc)), "controller_tick": _stats(list(tick))}


def bench_placo(strategy: str, ticks: int) -> dict[str, float]:
    import placo

    desc = registry.get("b1_z1")
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "robot.urdf"
        urdf.write_text(desc.urdf_xml)
        robot = placo.RobotWrapper(str(urdf), placo.Flags.ignore_collisions)
    ctl = TeleopController(desc)
    q0 = ctl.frames.home_q()
    # same configuration, by joint name (placo orders joints its own way)
    robot.set_T_world_frame(desc.base_frame, np.eye(4))
    for j in desc.joints:
        robot.set_joint(j.name, q0[ctl.kin.joints[j.name].iq])
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, desc.home_base_height]
    robot.set_T_world_frame(desc.base_frame, T)
    robot.update_kinematics()
    solver = placo.KinematicsSolver(robot)
    solver.dt = 0.002
    solver.enable_velocity_limits(True)
    solver.enable_joint_limits(True)
    moving = 1 if strategy == "TS3a" else None
    for k in FOOT_ORDER:
        if strategy == "TS3a" and k == "FR":
            continue
        ft = solver.add_position_task(
            desc.foot_frames[k], robot.get_T_world_frame(desc.foot_frames[k])[:3, 3]
        )
        ft.configure(f"foot_{k}", "hard", 1.0)
    T_ee = robot.get_T_world_frame(desc.ee_frame)
    T_base = robot.get_T_world_frame(desc.base_frame)
    ee = solver.add_frame_task(desc.ee_frame, T_ee)
    base = solver.add_frame_task(desc.base_frame, T_base)
    if strategy == "TS1a":
        ee.configure("ee", "soft", 1.0, 1.0)
        base.configure("base", "soft", 0.05, 0.05)
    else:
        ee.configure("ee", "hard", 1.0, 1.0)
        base.configure("base", "soft", 1.0, 1.0)
    foot = None
    if moving:
        foot = solver.add_position_task(
            desc.foot_frames["FR"], robot.get_T_world_frame(desc.foot_frames["FR"])[:3, 3]
        )
        foot.configure("foot_FR", "soft", 1.0)
    feet_xy = [
        robot.get_T_world_frame(desc.foot_frames[k])[:2, 3] for k in FOOT_ORDER if not (moving and k == "FR")
    ]
    solver.add_com_polygon_constraint(feet_xy, 0.03)
    solver.add_regularization_task(1e-4)
    samples = []
    for i in range(ticks):
        d = _hand(i).position - HAND0
        target = T_ee.copy() if strategy == "TS1a" else T_base.copy()
        target[:3, 3] += d
        if strategy == "TS1a":
            ee.T_world_frame = target
        elif strategy == "TS2b":
            base.T_world_frame = target
        elif foot is not None:
            foot.target_world = robot.get_T_world_frame(desc.foot_frames["FR"])[:3, 3] * 0 + target[:3, 3]
        t0 = time.perf_counter()
        robot.update_kinematics()
        solver.solve(True)
        samples.append(time.perf_counter() - t0)
    return _stats(samples)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--json", type=Path, help="write the figures here")
    args = ap.parse_args(argv)
    out: dict[str, dict] = {}
    print(f"{'config':6} {'ours WBC med/p99 µs':>22} {'ours tick med/p99 µs':>22} {'placo med/p99 µs':>20}")
    for s in CONFIGS:
        ours = bench_ours(s, args.ticks)
        pl = bench_placo(s, args.ticks)
        out[s] = {**ours, "placo_build_solve": pl}
        w, tk = ours["wbc_build_solve"], ours["controller_tick"]
        print(
            f"{s:6} {w['median_us']:10.1f} / {w['p99_us']:7.1f}"
            f"   {tk['median_us']:10.1f} / {tk['p99_us']:7.1f}"
            f"   {pl['median_us']:8.1f} / {pl['p99_us']:7.1f}"
        )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
