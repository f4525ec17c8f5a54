"""Closed-loop replay real-time factor of the sample clip on b1_z1 (issue 2: ≥ 5).

    python bench/replay_rtf.py [--runs 3] [--duration S] [--json out/bench_replay_rtf.json]

Each run replays ``recordings/sample_all_strategies.bvh`` (controller 500 Hz,
MuJoCo 1 kHz, report metrics) twice: with the report metrics in their worker
process (the default of ``lta-console replay``) and in-process. Runs alternate
so that a drift in host speed hits both alike. Before each pair a fixed
reference workload is timed (pinocchio kinematics + a small dense QP + numpy
small-array operations, the mix of a controller tick), so figures from hosts or
moments of different speed can be compared: ``rtf × ref_us`` is roughly
invariant. Prints medians over runs; ``--json`` writes every run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.replay.run import ReplayConfig, run_replay  # noqa: E402

CLIP = ROOT / "recordings" / "sample_all_strategies.bvh"


def reference_us(n: int = 2000) -> float:
    """Median µs of one fixed 'tick-like' workload (machine-speed yardstick)."""
    import daqp
    import pinocchio as pin

    from lta_control.wbc.kinematics import KinematicModel
    from robots import registry

    kin = KinematicModel(registry.get("b1_z1").urdf_xml)
    q = pin.neutral(kin.model)
    rng = np.random.default_rng(0)
    A = rng.normal(size=(30, kin.nv))
    H = A.T @ A + np.eye(kin.nv)
    f = rng.normal(size=kin.nv)
    lb, ub = -np.ones(kin.nv), np.ones(kin.nv)
    C = np.zeros((0, kin.nv))
    sense = np.zeros(kin.nv, dtype=np.int32)
    v = np.zeros(3)
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        kin.update(q)
        for fid in (10, 20, 30, 40):
            kin.jacobian(fid)
        daqp.solve(H, f, C, ub, lb, sense)
        for _ in range(40):
            v = v + 1e-9
        out.append(time.perf_counter() - t0)
    return float(np.median(out) * 1e6)


def placo_us() -> float:
    """Median µs of placo's TS1a tick from bench/wbc_tick.py (the issue's own yardstick:
    26 µs on the host of the previous stop), measured now, in this process."""
    sys.path.insert(0, str(ROOT / "bench"))
    from wbc_tick import bench_placo

    return float(bench_placo("TS1a", 1000)["median_us"])


def one(metrics_process: bool, duration: float | None) -> dict:
    r = run_replay(ReplayConfig(CLIP, duration_s=duration, metrics_process=metrics_process))
    return {
        "rtf": r["realtime_factor"],
        "tick_us_median": r["tick_us"]["median"],
        "tick_us_p99": r["tick_us"]["p99"],
        "fell": r["fell"],
        "sim_time_s": r["sim_time_s"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds (default: whole clip)")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    runs = []
    for i in range(args.runs):
        ref = reference_us()
        pl = placo_us()
        worker = one(True, args.duration)
        inline = one(False, args.duration)
        runs.append({"ref_us": ref, "placo_us": pl, "worker": worker, "inline": inline})
        print(
            f"run {i}: ref {ref:6.1f} µs, placo {pl:5.1f} µs"
            f" | RTF worker {worker['rtf']:.2f} (tick {worker['tick_us_median']:.0f} µs)"
            f" | RTF inline {inline['rtf']:.2f} (tick {inline['tick_us_median']:.0f} µs)",
            flush=True,
        )

    def med(key: str, sub: str) -> float:
        return float(np.median([r[key][sub] for r in runs]))

    summary = {
        "runs": runs,
        "median": {
            "ref_us": float(np.median([r["ref_us"] for r in runs])),
            "placo_us": float(np.median([r["placo_us"] for r in runs])),
            "rtf_worker": med("worker", "rtf"),
            "rtf_inline": med("inline", "rtf"),
            "tick_us_median_worker": med("worker", "tick_us_median"),
            "tick_us_p99_worker": med("worker", "tick_us_p99"),
        },
    }
    m = summary["median"]
    print(
        f"median over {args.runs} runs: RTF {m['rtf_worker']:.2f} with the metrics worker, "
        f"{m['rtf_inline']:.2f} in-process; controller tick {m['tick_us_median_worker']:.0f} / "
        f"{m['tick_us_p99_worker']:.0f} µs (median/p99); reference workload {m['ref_us']:.1f} µs, "
        f"placo TS1a tick {m['placo_us']:.1f} µs"
    )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=2))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
