"""Per-tick cost of the LTA-M control path at 500 Hz, beside the teleop controller's tick.

    python bench/lta_m_tick.py [--ticks 2000] [--policy P.npz] [--clock wall|thread]
        [--json out/bench_lta_m_tick.json]

In closed loop with MuJoCo (trot at 0.5 m/s, EE held at its nominal pose), each tick
times: the state estimator update, the BGS + o_LM assembly (``observe``), π_LM's
forward pass alone, the Kalman filter + loco WBC + set-points (``apply``), and their sum
(the whole control tick, simulation excluded). The reference, in the same run and
process: the teleoperation controller's tick (TS1a, the default strategy, standing),
as bench/wbc_tick.py drives it. Medians and p99 in µs (these machines are noisy: ±40 %).
The two are timed in alternating blocks of 100 ticks (after 500 warm-up ticks of LTA-M),
so that a host whose speed drifts during the run slows both alike; ``ratio_to_reference``
is the median tick over the reference's median tick.

``--clock thread`` times with this thread's CPU time instead of the wall clock (every timer
in the process, the reference's too): on a shared host, time the process spends preempted
by others is then not counted. Run it with ``OPENBLAS_NUM_THREADS=1`` so that π_LM's
matrix products, too, run on the timed thread.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.backends.mujoco_sim import MujocoSim
from app.learning.evaluate import SHIPPED
from lta_control.estimation.state_estimator import EstimatorConfig, StateEstimator
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.policies.lta_m_controller import LtaMController, SensorInputs
from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.types import BaseState
from robots import registry


def _stats(samples_s: list[float]) -> dict[str, float]:
    a = np.asarray(samples_s) * 1e6
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": len(a)}


NAMES = ("estimator", "bgs_observe", "policy", "kalman_wbc_apply", "tick")
WARM = 500  # ticks before timing: standing, then trot from tick 250
BLOCK = 100  # ticks of one side before the other's: both see the same host, minute by minute


def lta_m_ticks(policy: Path) -> Iterator[tuple[float, ...]]:
    """One closed-loop LTA-M tick per ``next``: its five timings (s), in NAMES order."""
    desc = registry.get("b1_z1")
    pol = MlpPolicy.load(policy)
    ctl = LtaMController(desc, pol)
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    est = StateEstimator(desc, EstimatorConfig())
    est.reset(q0[:3].copy(), q0[3:7].copy())
    ws = BaseState(np.zeros(3), np.zeros(4), np.zeros(3), np.zeros(3))
    p_cmd = ctl.p_cmd.copy()
    k = 0
    while True:
        cmd = VelocityCommand(0.5 if k > 250 else 0.0, 0.0, 0.0, Gait.trot if k > 250 else Gait.stand)
        m = sim.read()
        t0 = time.perf_counter()
        e = est.update(m.imu, m.q, m.dq, m.foot_contact)
        ws.position, ws.quat_xyzw, ws.lin_vel, ws.ang_vel = (
            e.base_pos,
            e.base_quat,
            e.base_lin_vel,
            e.base_ang_vel,
        )
        sens = SensorInputs(m.q, m.dq, m.tau, m.foot_contact)
        t1 = time.perf_counter()
        obs = ctl.observe(ws, sens, cmd, p_cmd)
        t2 = time.perf_counter()
        a = pol.act(obs)
        t3 = time.perf_counter()
        jc = ctl.apply(ws, sens, a)
        t4 = time.perf_counter()
        sim.send(jc)
        sim.advance(0.002)
        k += 1
        yield (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0)


def teleop_ticks() -> Iterator[float]:
    """The teleop controller's whole tick in TS1a, as bench/wbc_tick.py drives it."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from wbc_tick import controller_ticks

    for tick, _ in controller_ticks("TS1a"):
        yield tick


def bench(ticks: int, policy: Path) -> dict:
    """Both ticks, ``ticks`` each, timed in alternating blocks of BLOCK ticks."""
    lta, ref = lta_m_ticks(policy), teleop_ticks()
    for _ in range(WARM):
        next(lta)
    out: dict[str, list[float]] = {k: [] for k in NAMES}
    ref_s: list[float] = []
    done = 0
    while done < ticks:
        n = min(BLOCK, ticks - done)
        for _ in range(n):
            for name, dt in zip(NAMES, next(lta), strict=True):
                out[name].append(dt)
        ref_s.extend(next(ref) for _ in range(n))
        done += n
    return {"lta_m": {k: _stats(v) for k, v in out.items()}, "teleop_tick_reference": _stats(ref_s)}


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--policy", type=Path, default=SHIPPED)
    p.add_argument("--clock", choices=("wall", "thread"), default="wall", help="see the module docstring")
    p.add_argument("--json", type=Path)
    a = p.parse_args()
    if a.clock == "thread":
        time.perf_counter = time.thread_time  # this bench's timers and bench/wbc_tick.py's
    res = bench(a.ticks, a.policy)
    res["target_median_us"] = 300.0
    res["ratio_to_reference"] = res["lta_m"]["tick"]["median_us"] / res["teleop_tick_reference"]["median_us"]
    res["clock"] = a.clock
    for k, v in res["lta_m"].items():
        print(f"lta_m {k:18s} median {v['median_us']:8.1f} us   p99 {v['p99_us']:8.1f} us")
    r = res["teleop_tick_reference"]
    print(f"teleop tick (TS1a)       median {r['median_us']:8.1f} us   p99 {r['p99_us']:8.1f} us")
    print(f"LTA-M tick / teleop tick (medians): {res['ratio_to_reference']:.2f}")
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
