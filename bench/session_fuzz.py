"""Random operator sessions replayed with every strategy's promise checked (issue 31).

    python bench/session_fuzz.py [--sessions 200] [--seed 0] [--robot b1_z1] [--workers 2]
                                 [--failures DIR] [--json PATH]

Session ``seed + i`` is drawn by ``recordings/operator_sessions.py`` (Table 3.1 gestures in
random order and hold times, TS0 pauses, hand translations and turns, drift, tremor), written
as BVH and replayed on the simulated clock in MuJoCo with :class:`app.replay.promises.PromiseChecker`
watching. Each failing session's BVH is kept under ``--failures`` (default
``out/session_fuzz/<robot>``): ``lta-console replay FILE`` replays the failure. The JSON has
``sessions``, ``falls``, ``limit_violations``, ``qp_failures``, ``broken_promises`` (by strategy
and kind), ``give_ups`` (by strategy and reason), ``named_limits`` (promises not kept whose
reason the strategy named), ``ts3`` (episodes, lifted, gave up), ``ts0_latency_s`` (the
distribution over every TS0 of every session) and one row per session.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.replay.promises import check_session  # noqa: E402
from app.replay.strategy_outcomes import reason_kind  # noqa: E402
from recordings.operator_sessions import describe, write_session  # noqa: E402


def run_one(seed: int, robot: str, failures: Path) -> dict:
    """Session ``seed`` on ``robot``: its row (and its BVH under ``failures`` if it failed)."""
    with tempfile.TemporaryDirectory() as tmp:
        clip = Path(tmp) / f"session_{robot}_{seed}.bvh"
        segments = write_session(clip, seed)
        t0 = time.perf_counter()
        out = check_session(clip, robot)
        wall = time.perf_counter() - t0
        r = out.report
        if out.failed:
            failures.mkdir(parents=True, exist_ok=True)
            shutil.copy(clip, failures / clip.name)
    names = [s["name"] for s in r["strategies"]]
    return {
        "seed": seed,
        "session": describe(segments),
        "sim_s": r["sim_time_s"],
        "wall_s": round(wall, 2),
        "fell": r["fell"],
        "limit_violations": r["joint_limit_violations"],
        "qp_failures": r["qp_failures"],
        "broken": [
            {"strategy": b.strategy, "kind": b.kind, "t": b.t, "detail": b.detail} for b in out.broken
        ],
        "named": [{"strategy": s, "said": w} for s, w in out.named],
        "give_ups": r["give_ups"]["events"],
        "ts0_latencies": r["ts0_latency_s"],
        "ts3_episodes": sum(1 for n in names if n.startswith("TS3")),
        "failed": out.failed,
    }


def summarise(rows: list[dict], robot: str) -> dict:
    broken: dict[str, Counter] = {}
    gave: dict[str, Counter] = {}
    named: dict[str, Counter] = {}
    for row in rows:
        for b in row["broken"]:
            broken.setdefault(b["strategy"], Counter())[b["kind"]] += 1
        for g in row["give_ups"]:
            gave.setdefault(g["strategy"], Counter())[reason_kind(g["reason"])] += 1
        for n in row["named"]:
            named.setdefault(n["strategy"], Counter())[reason_kind(n["said"])] += 1
    lat = [v for row in rows for v in row["ts0_latencies"]["values"]]
    return {
        "robot": robot,
        "sessions": len(rows),
        "failed_sessions": sum(row["failed"] for row in rows),
        "falls": sum(row["fell"] for row in rows),
        "limit_violations": sum(row["limit_violations"] for row in rows),
        "qp_failures": sum(row["qp_failures"] for row in rows),
        "broken_promises": {k: dict(v) for k, v in sorted(broken.items())},
        "give_ups": {k: dict(v) for k, v in sorted(gave.items())},
        "named_limits": {k: dict(v) for k, v in sorted(named.items())},
        "ts3": {
            "episodes": sum(row["ts3_episodes"] for row in rows),
            "gave_up": sum(1 for row in rows for g in row["give_ups"] if g["strategy"].startswith("TS3")),
        },
        "ts0_latency_s": {
            "count": len(lat),
            "median": float(np.median(lat)) if lat else None,
            "p90": float(np.percentile(lat, 90)) if lat else None,
            "p99": float(np.percentile(lat, 99)) if lat else None,
            "max": float(max(lat)) if lat else None,
            "over_1s": sum(v > 1.0 for v in lat),
        },
        "sim_s": round(sum(row["sim_s"] for row in rows), 1),
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sessions", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--robot", default="b1_z1")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--failures", type=Path, default=None, help="where failing sessions' BVH files go")
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args(argv)
    failures = a.failures or ROOT / "out" / "session_fuzz" / a.robot
    seeds = list(range(a.seed, a.seed + a.sessions))
    rows: list[dict] = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=a.workers) as pool:
        for row in pool.map(run_one, seeds, [a.robot] * len(seeds), [failures] * len(seeds)):
            rows.append(row)
            mark = "FAIL" if row["failed"] else "ok"
            print(
                f"[{len(rows)}/{len(seeds)} {time.perf_counter() - t0:.0f}s] seed {row['seed']} {mark}",
                flush=True,
            )
            for b in row["broken"]:
                print(f"    {b['strategy']} {b['kind']} at {b['t']} s: {b['detail']}", flush=True)
    out = summarise(rows, a.robot)
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    brief = {k: v for k, v in out.items() if k != "rows"}
    print(json.dumps(brief, indent=2))
    if a.json is not None:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
