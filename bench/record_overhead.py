"""What recording costs the serve loop: tick work p99 and missed deadlines with a dataset
episode (two cameras at 30 fps, rendered and encoded in the encoder process) and Rerun
telemetry (saved to an .rrd) on, against the same loop with both off, interleaved.

    python bench/record_overhead.py [--ticks 5000] [--runs 3] [--realtime] [--no-cameras]
        [--only rerun|dataset] [--json out/bench_record_overhead.json]

Runs :class:`app.serve.service.ControlService` in this process (the serve loop: ``PacedClock``,
2 ms period) on the shipped sample clip for ``--ticks`` ticks per run. ``--realtime`` uses
the real-time loop with ``serve``'s scheduling (``app.serve.process``: SCHED_FIFO, the
loop pinned to the last CPU with the idle filler beside it, the helper processes — Rerun
sender, encoder — on the other CPUs at nice +10; needs the privilege, takes a whole CPU);
the default sleeps through each tick's slack, as the tests do, which misses more on a
busy host. Reports per case the median over runs of: tick work median / p99 (µs, 10 µs
bins), missed deadlines, skipped periods; and the p99 ratio on / off.
Issue 15's target: < 10 % higher p99 and no added misses at 500 Hz. ``--no-cameras``
records the dataset without videos (the loop-side cost alone, without the rendering
process competing for the CPUs).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from serve_proc import write_json

from app.backends.mujoco_sim import MujocoSim
from app.dataset.frame_sink import DatasetSink
from app.dataset.writer import DatasetWriter
from app.serve import idle_filler
from app.serve.process import _loop_cpus, _realtime_priority
from app.serve.service import ControlService, ServeConfig

REPO = Path(__file__).resolve().parents[1]
CLIP = REPO / "recordings" / "sample_all_strategies.bvh"
CAMERAS, W, H, FPS = ("front", "wrist"), 256, 192, 30


def run_once(
    on: bool,
    ticks: int,
    realtime: bool,
    tmp: Path,
    k: int,
    cameras: tuple[str, ...],
    parts=("rerun", "dataset"),
) -> dict:
    cfg = ServeConfig(
        mocap=f"replay:{CLIP}", max_ticks=ticks, realtime=realtime, pin_cpus=False, idle_filler=False
    )
    if on and "rerun" in parts:
        cfg.rerun = (f"save={tmp / f'run{k}.rrd'}",)
    svc = ControlService(cfg)
    writer = None
    if on and "dataset" in parts:
        desc = svc.desc
        writer = DatasetWriter(
            tmp / f"ds{k}", desc.name, FPS, [j.name for j in desc.joints], cameras, W, H,
            camera_spec=MujocoSim.camera_spec_of(desc, cameras, W, H),
        )  # fmt: skip
        ep = writer.begin_episode("bench", int(ticks * cfg.teleop.dt * FPS) + 4)
        sink = DatasetSink(writer, ep, svc.backend, cfg.teleop.dt, desc.ee_frame, cameras, W, H)
        sink.capture(svc.backend.read())
        svc.extra_sinks.append(sink)
    svc.run_here()
    timing = svc.timing()
    if writer is not None:
        summary = writer.end_episode(ep)
        writer.close()
    out = {
        "work_median_us": timing["work_us"]["median"],
        "work_p99_us": timing["work_us"]["p99"],
        "deadline_misses": svc.deadline_misses,
        "skipped_periods": svc.skipped_periods,
        "ticks": svc.ticks,
    }
    if writer is not None:
        out["frames"] = summary["frames"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=5000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--realtime", action="store_true")
    ap.add_argument("--no-cameras", dest="cameras", action="store_false")
    ap.add_argument(
        "--only", choices=("rerun", "dataset"), default=None, help="turn on only this part (default: both)"
    )
    ap.add_argument("--switch-us", type=float, default=None, help="GIL switch interval, µs")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    scheduling, filler = "sleeps through the slack", None
    if args.realtime:  # as serve's control process does (app.serve.process._serve)
        split = _loop_cpus()
        if split is not None:
            filler = idle_filler.start(min(split[0]))
        scheduling = _realtime_priority()
        if split is not None:
            os.sched_setaffinity(0, split[0])
            scheduling += f", CPU {min(split[0])}" + (", idle filler" if filler is not None else "")
    if args.switch_us is not None:
        sys.setswitchinterval(args.switch_us * 1e-6)
    gil = f"(GIL switch interval {sys.getswitchinterval() * 1e6:.0f} µs)"
    print("scheduling:", scheduling, gil, flush=True)
    runs: dict[str, list[dict]] = {"off": [], "on": []}
    cameras = CAMERAS if args.cameras else ()
    with tempfile.TemporaryDirectory() as d:
        for k in range(args.runs):
            for case in ("off", "on"):
                parts = ("rerun", "dataset") if args.only is None else (args.only,)
                r = run_once(case == "on", args.ticks, args.realtime, Path(d), k, cameras, parts)
                runs[case].append(r)
                print(case, r, flush=True)
    if filler is not None:
        filler.stop()
    med = {c: {m: statistics.median(r[m] for r in rs) for m in rs[0]} for c, rs in runs.items()}
    result = {
        "ticks_per_run": args.ticks,
        "runs": args.runs,
        "realtime": args.realtime,
        "scheduling": scheduling,
        "cameras": list(cameras),
        "parts": ["rerun", "dataset"] if args.only is None else [args.only],
        "camera_px": [W, H],
        "fps": FPS,
        "median": med,
        "p99_ratio_on_off": med["on"]["work_p99_us"] / med["off"]["work_p99_us"],
        "added_misses": med["on"]["deadline_misses"] - med["off"]["deadline_misses"],
        "all": runs,
    }
    print({k: result[k] for k in ("median", "p99_ratio_on_off", "added_misses")})
    write_json(args.json, result)


if __name__ == "__main__":
    main()
