"""Per-tick cost of the locomotion building blocks: BGS, metrics, state estimator.

    python bench/gait_tick.py [--ticks 20000] [--json out/bench_gait_tick.json]

First a 4 s trot of b1_z1 at 0.5 m/s is simulated in MuJoCo (walker + estimator in
closed loop) and every tick's inputs are recorded. Then each block is replayed on
those recorded inputs, ``--ticks`` calls after 2000 warm-up calls, timed per call
with ``perf_counter_ns``: ``GaitScheduler.update`` (target ≤ 20 µs median),
``LocomotionMetrics.update`` (≤ 10 µs), ``StateEstimator.update`` (≤ 30 µs) and its
parts (orientation filter, leg odometry, Kalman step). The walker's whole tick (BGS +
IK-WBC solve) during the recording is printed for scale. Medians and p99 in µs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.backends.mujoco_sim import MujocoSim
from lta_control.estimation.base_kalman import BaseKalmanFilter
from lta_control.estimation.state_estimator import StateEstimator
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import GaitScheduler, PlanarBaseState, VelocityCommand
from lta_control.metrics.locomotion_metrics import LocomotionMetrics, LocomotionMetricsConfig
from lta_control.policies.kinematic_walker import KinematicWalker
from lta_control.types import BaseState
from robots import registry

DT = 0.002


def record(seconds: float) -> dict:
    desc = registry.get("b1_z1")
    walker = KinematicWalker(desc)
    q0 = walker.frames.home_q()
    walker.reset(q0)
    sim = MujocoSim(desc, np.concatenate([q0[:7], walker.frames.joints_of(q0)]))
    est = StateEstimator(desc)
    est.reset(q0[:3], q0[3:7])
    rec: dict[str, list] = {
        k: [] for k in ("cmd", "base", "imu", "q", "dq", "contact", "tau", "cref", "wtick")
    }
    ws = BaseState(np.zeros(3), np.zeros(4), np.zeros(3), np.zeros(3))
    for i in range(round(seconds / DT)):
        t = i * DT
        m = sim.read()
        imu = sim.imu()
        e = est.update(imu, m.q, m.dq, m.foot_contact)
        ws.position, ws.quat_xyzw, ws.lin_vel, ws.ang_vel = (
            e.base_pos,
            e.base_quat,
            e.base_lin_vel,
            e.base_ang_vel,
        )
        cmd = VelocityCommand(min(0.5, max(0.0, t - 0.5)), 0.0, 0.0, Gait.trot)
        out = walker.step(t, ws, m.q, cmd)
        sim.send(out)
        sim.advance(DT)
        R = pin.Quaternion(e.base_quat[3], *e.base_quat[:3]).toRotationMatrix()
        rec["cmd"].append(cmd)
        rec["base"].append(
            PlanarBaseState(e.base_pos, float(np.arctan2(R[1, 0], R[0, 0])), e.base_lin_vel, 0.0)
        )
        rec["imu"].append(imu)
        rec["q"].append(m.q)
        rec["dq"].append(m.dq)
        rec["contact"].append(m.foot_contact)
        rec["tau"].append(sim.tau.copy())
        rec["cref"].append(walker.reference.c_ref.copy())
        rec["wtick"].append(walker.tick_us)
    rec["walker"] = walker
    rec["desc"] = desc
    return rec


def timed(fn, n: int, m: int) -> dict[str, float]:
    for k in range(2000):
        fn(k % m)
    ts = np.empty(n)
    clock = time.perf_counter_ns
    for k in range(n):
        i = k % m
        t0 = clock()
        fn(i)
        ts[k] = clock() - t0
    return {"median_us": float(np.median(ts)) / 1e3, "p99_us": float(np.percentile(ts, 99)) / 1e3, "n": n}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=20000)
    ap.add_argument("--seconds", type=float, default=4.0, help="length of the recorded trot")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    rec = record(args.seconds)
    m = len(rec["cmd"])
    walker, desc = rec["walker"], rec["desc"]
    n = args.ticks
    results: dict[str, dict[str, float]] = {}

    sched = GaitScheduler(walker.scheduler.config, walker.ik_feet(), Gait.stand)
    results["bgs_update"] = timed(lambda i: sched.update(rec["cmd"][i], rec["base"][i]), n, m)

    mass = float(pin.computeTotalMass(walker.kin.model))
    metrics = LocomotionMetrics(
        LocomotionMetricsConfig(
            mass_kg=mass,
            tau_lim=np.array([j.effort for j in desc.joints]),
            max_leg_length_m=walker.max_leg_length,
        )
    )
    vcmd = [np.array([c.vx, c.vy, c.wz]) for c in rec["cmd"]]
    vb = [b.velocity_world for b in rec["base"]]

    def metrics_tick(i: int) -> None:
        metrics.update(
            i * DT,
            rec["tau"][i],
            rec["dq"][i],
            vcmd[i],
            vb[i],
            rec["cref"][i],
            rec["contact"][i],
            100.0 + 0.01 * (i % 7),
            300.0,
            i % 200 == 0,
        )

    results["metrics_update"] = timed(metrics_tick, n, m)

    est = StateEstimator(desc)
    est.reset(rec["base"][0].position_world, np.array([0.0, 0.0, 0.0, 1.0]))
    results["estimator_update"] = timed(
        lambda i: est.update(rec["imu"][i], rec["q"][i], rec["dq"][i], rec["contact"][i]), n, m
    )
    ori, odo, kf = est.orientation, est.odometry, est.kalman
    lin = (0.0, 0.0, 0.0)
    results["estimator.orientation"] = timed(
        lambda i: ori.update(rec["imu"][i].gyro, rec["imu"][i].acc, DT, lin), n, m
    )
    results["estimator.leg_odometry"] = timed(lambda i: odo.update(rec["q"][i], rec["dq"][i]), n, m)
    pats = [BaseKalmanFilter.pattern(c) for c in rec["contact"]]
    results["estimator.kalman"] = timed(lambda i: kf.step(pats[i]), n, m)
    w = np.asarray(rec["wtick"][500:])
    results["walker_tick_recorded"] = {
        "median_us": float(np.median(w)),
        "p99_us": float(np.percentile(w, 99)),
        "n": len(w),
    }
    targets = {"bgs_update": 20.0, "metrics_update": 10.0, "estimator_update": 30.0}
    for k, v in results.items():
        tgt = f"(target ≤ {targets[k]:.0f})" if k in targets else ""
        print(f"{k:24s} median {v['median_us']:7.1f} µs   p99 {v['p99_us']:7.1f} µs  {tgt}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
