"""What the one control loop costs: the same replay ticks through ``ControlLoop`` and
through a hand-written loop with the same parts, interleaved.

    python bench/loop_overhead.py [--ticks 5000] [--runs 3] [--json out/bench_loop_overhead.json]

b1_z1, the sample clip, report metrics in-process (no worker process to overlap), MuJoCo.
Prints µs a tick (wall) for each run and the medians; the difference is the runner's
overhead (its clock calls, the TickRecord, the sink call).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from serve_proc import write_json  # noqa: E402

from app.backends.mujoco_sim import MujocoSim  # noqa: E402
from app.loop.clocks import SimClock  # noqa: E402
from app.loop.runner import ControlLoop  # noqa: E402
from app.replay.metrics import TickInfo  # noqa: E402
from app.replay.metrics_worker import InlineMetrics, MetricsSetup  # noqa: E402
from app.replay.run import _BlockSource, _MetricsSink  # noqa: E402
from lta_control.teleop.controller import TeleopController  # noqa: E402
from mocap_adapters.bvh import load_bvh  # noqa: E402
from mocap_adapters.bvh_source import BvhReplaySource  # noqa: E402
from robots import registry  # noqa: E402

DT = 0.002


def _parts():
    desc = registry.get("b1_z1")
    ctl = TeleopController(desc)
    q0 = ctl.frames.home_q()
    sim = MujocoSim(desc, np.concatenate([q0[:7], ctl.frames.joints_of(q0)]))
    metrics = InlineMetrics(MetricsSetup(robot="b1_z1", wbc=True, period_s=DT, trace=None))
    return ctl, sim, metrics


def through_runner(clip: BvhReplaySource, n: int) -> float:
    ctl, sim, metrics = _parts()
    src = _BlockSource(clip, DT, 1.0, n)
    t0 = time.perf_counter()
    ControlLoop(sim, ctl, src, SimClock(DT, n), [_MetricsSink(metrics, ctl, DT)]).run()
    return (time.perf_counter() - t0) / n * 1e6


def by_hand(clip: BvhReplaySource, n: int) -> float:
    ctl, sim, metrics = _parts()
    src = _BlockSource(clip, DT, 1.0, n)
    t0 = time.perf_counter()
    state = sim.read()
    for i in range(n):
        t = i * DT
        sim.send(ctl.step(t, state, src(t)))
        sim.advance(DT)
        state = sim.read()
        assert ctl.last_tick is not None
        metrics.record(t + DT, state.configuration(), state.dq, TickInfo.of(ctl.last_tick))
    return (time.perf_counter() - t0) / n * 1e6


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=5000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    clip = BvhReplaySource(load_bvh(REPO / "recordings" / "sample_all_strategies.bvh"))
    runner, hand = [], []
    for i in range(args.runs):
        runner.append(through_runner(clip, args.ticks))
        hand.append(by_hand(clip, args.ticks))
        print(f"run {i}: ControlLoop {runner[-1]:.1f} µs/tick, by hand {hand[-1]:.1f} µs/tick", flush=True)
    med_r, med_h = statistics.median(runner), statistics.median(hand)
    print(
        f"median: ControlLoop {med_r:.1f}, by hand {med_h:.1f} µs/tick ({100 * (med_r / med_h - 1):+.1f} %)"
    )
    write_json(args.json, {"runner_us": runner, "by_hand_us": hand, "median_runner_us": med_r,
                           "median_by_hand_us": med_h})  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
