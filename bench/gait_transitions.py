"""Gait-transition methods compared, mirroring thesis §4.3.2, on b1_z1 in MuJoCo.

    python bench/gait_transitions.py [--seeds 10] [--profiles ramp:1.5:0.4 ramp:1.5:1.0]
                                     [--workers 2] [--json out/bench_gait_transitions.json]

For each profile (forward ramp up to VMAX at ACC and back to rest) and each method
(hard switching, linear interpolation of the gait parameters, the bio-inspired blending
of eqs 4.4-4.8) the walker runs with Froude-governed gait selection ("auto", Table 4.2
ladder) for N seeds (floor friction, sensor noise, start pose). The controller sees
only the state estimator. Prints, per method: success rate (no fall), max roll/pitch
(median and worst over seeds), CoT (eq 5.11 and eq 4.3, mean over seeds), median
velocity tracking error and the number of transitions. A reference row runs the
same profile and seeds in a fixed trot (no transitions): it separates failures of
the transitions from failures of the walker at that speed and acceleration.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.walk.run import WalkConfig, run_walk
from app.walk.velocity_profile import parse

METHODS = ("hard", "linear", "bio")
#: Reference row: the same profile in a fixed trot (no transitions), same seeds.
REFERENCE = "trot-only"


def _duration(profile: str) -> float:
    _, vmax, acc = profile.split(":")
    return 1.0 + 1.5 + 2.0 * float(vmax) / float(acc) + 2.0  # lead, tail, ramps, 2 s hold


def one(job: tuple[str, str, int]) -> dict:
    profile, method, seed = job
    d = _duration(profile)
    if method == REFERENCE:
        cfg = WalkConfig(gait="trot", duration_s=d, seed=seed)
    else:
        cfg = WalkConfig(gait="auto", duration_s=d, seed=seed, method=method)
    r = run_walk(cfg, parse(profile, d))
    return {
        "profile": profile,
        "method": method,
        "seed": seed,
        "fell": r["fell"],
        "t_fall": r["t_fall"],
        "max_roll_rad": r["max_roll_rad"],
        "max_pitch_rad": r["max_pitch_rad"],
        "cot_mean": r["cot_mean"],
        "cot_ch4_mean": r["cot_ch4_mean"],
        "vel_err_median": r["velocity_tracking_error"]["median"],
        "transitions": len(r["transitions"]),
    }


def summarise(rows: list[dict]) -> dict:
    roll = np.array([r["max_roll_rad"] for r in rows])
    pitch = np.array([r["max_pitch_rad"] for r in rows])
    return {
        "runs": len(rows),
        "success_rate": float(np.mean([not r["fell"] for r in rows])),
        "max_roll_rad": {"median": float(np.median(roll)), "max": float(np.max(roll))},
        "max_pitch_rad": {"median": float(np.median(pitch)), "max": float(np.max(pitch))},
        "cot_mean": float(np.nanmean([r["cot_mean"] for r in rows])),
        "cot_ch4_mean": float(np.nanmean([r["cot_ch4_mean"] for r in rows])),
        "vel_err_median": float(np.median([r["vel_err_median"] for r in rows])),
        "transitions_median": float(np.median([r["transitions"] for r in rows])),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--profiles", nargs="+", default=["ramp:1.5:0.4", "ramp:1.5:1.0"])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    methods = (*METHODS, REFERENCE)
    jobs = [(p, m, s) for p in args.profiles for m in methods for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as ex:
        rows = list(ex.map(one, jobs))
    table = {}
    print(
        f"{'profile':14s} {'method':7s} {'success':>7s} {'roll med/max':>13s} {'pitch med/max':>14s} "
        f"{'CoT5.11':>8s} {'CoT4.3':>7s} {'v err':>6s} {'trans':>5s}"
    )
    for p in args.profiles:
        for m in methods:
            s = summarise([r for r in rows if r["profile"] == p and r["method"] == m])
            table[f"{p} {m}"] = s
            print(
                f"{p:14s} {m:9s} {s['success_rate']:7.0%} "
                f"{s['max_roll_rad']['median']:6.3f}/{s['max_roll_rad']['max']:.3f} "
                f"{s['max_pitch_rad']['median']:7.3f}/{s['max_pitch_rad']['max']:.3f} "
                f"{s['cot_mean']:8.2f} {s['cot_ch4_mean']:7.2f} {s['vel_err_median']:6.3f} "
                f"{s['transitions_median']:5.0f}"
            )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"summary": table, "runs": rows}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
