"""The serve loop's wall-clock figures that tests no longer assert (issue 16).

    python bench/serve_guard.py [--runs 3] [--json out/bench_serve_guard.json]

Three measurements, each repeated ``--runs`` times:

- **guard**: the loop in-process on real MuJoCo physics, rest 0 and a 0.7 CPU-share
  ceiling, for 5 s: the first window's share (``cpu_share_max``, ~1.0 when it spins),
  the rest the guard settled on (``rest_us``), the last window's share (``cpu_share``,
  aimed at 0.69) and the ticks per second meanwhile (500 when it keeps up).
- **rate**: the same loop at the defaults, real-time off (sleeping through the slack),
  for 5 s: ticks per second.
- **exit**: ``lta-console serve`` as a subprocess, SIGINT once it printed its URL: the
  seconds until it exited, and its exit code.

Medians over the runs, with min and max (this VM's speed moves by ±40 %).
"""

from __future__ import annotations

import argparse
import signal
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from serve_proc import start_serve, write_json  # noqa: E402

from app.serve.service import ControlService, ServeConfig  # noqa: E402


def guard(seconds: float) -> dict:
    svc = ControlService(ServeConfig(duration_s=seconds, rest_s=0.0, max_cpu_share=0.7))
    svc.run_here()
    t = svc.timing()
    return {
        "cpu_share_max": t["cpu_share_max"],
        "cpu_share_last": t["cpu_share"],
        "rest_us": t["rest_us"],
        "ticks_per_s": svc.ticks / seconds,
    }


def rate(seconds: float) -> dict:
    svc = ControlService(ServeConfig(duration_s=seconds, realtime=False))
    svc.run_here()
    return {"ticks_per_s": svc.ticks / seconds, "deadline_misses": svc.deadline_misses}


def exit_time() -> dict:
    proc, _, _ = start_serve()
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    rc = proc.wait(60)
    return {"exit_s": time.monotonic() - t0, "rc": rc}


def _summary(rows: list[dict]) -> dict:
    out = {}
    for k in rows[0]:
        v = sorted(float(r[k]) for r in rows)
        out[k] = {"median": statistics.median(v), "min": v[0], "max": v[-1]}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    runs: dict[str, list[dict]] = {"guard": [], "rate": [], "exit": []}
    for i in range(args.runs):  # interleaved, so a slow phase of the host hits every case
        runs["guard"].append(guard(args.seconds))
        runs["rate"].append(rate(args.seconds))
        runs["exit"].append(exit_time())
        print(f"run {i}: " + "  ".join(f"{k} {v[-1]}" for k, v in runs.items()), flush=True)
    summary = {k: _summary(v) for k, v in runs.items()}
    for case, s in summary.items():
        print(
            case
            + ": "
            + ", ".join(f"{k} {v['median']:.4g} [{v['min']:.4g}, {v['max']:.4g}]" for k, v in s.items())
        )
    write_json(args.json, {"runs": runs, "summary": summary})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
