"""Thesis Table 6.1, seed-averaged: the four experiments × leg sources × seeds, side by side.

    python bench/table61.py [--seeds 0 1 2] [--locomotion lta-m kinematic]
        [--policy P.npz ...] [--p-amp X Y Z] [--cycle GAIT ...] [--p-shift S]
        [--json out/table61.json] [--markdown out/table61.md]

Each cell is ``lta-console evaluate`` (app/learning/evaluate.py) run in this process; a row
gives the mean of each Table 6.1 error over the seeds, its spread (max − min) and the
falls (``k/n``: runs that fell). The thesis' row is printed above ours. A fallen run's
errors are its means up to the fall (shorter runs: compare falls first).

``--policy`` may name several π_LM files (e.g. the shipped one and a retrained one); each
is a source of its own. Runs are ~8 s each on this machine class.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.learning.evaluate import CYCLE, P_AMP_THESIS, SHIPPED, evaluate, parse_cycle

KEYS = ("p_err_m", "theta_err_rad", "v_b_err_mps", "c_err_avg_pct", "omega_b_err_radps")
ROWS = (("constant", "flat"), ("constant", "rough"), ("sinusoidal", "flat"), ("sinusoidal", "rough"))
# Thesis Table 6.1 (π_LM with the IK-WBC): p_err m, θ_err rad, v_B m/s, c_err %, ω_B rad/s.
THESIS = {
    ("constant", "flat"): (0.035, 0.075, 0.13, 6.4, 0.5),
    ("constant", "rough"): (0.039, 0.067, 0.17, 14.0, 0.55),
    ("sinusoidal", "flat"): (0.024, 0.064, 0.19, 6.8, 0.54),
    ("sinusoidal", "rough"): (0.028, 0.062, 0.2, 15.0, 0.64),
}


def run(
    seeds: list[int],
    sources: list[tuple[str, str, Path]],
    p_amp: tuple[float, float, float] = P_AMP_THESIS,
    cycle: tuple = CYCLE,
    p_shift_s: float = 0.0,
) -> list[dict]:
    """One dict per (row, source): per-seed reports, means, spreads and falls."""
    out = []
    for exp, terr in ROWS:
        for name, loco, pol in sources:
            reps = [
                evaluate(
                    exp,
                    terr,
                    loco,
                    "b1_z1",
                    s,
                    policy_path=pol,
                    p_amp=p_amp,
                    cycle=cycle,
                    p_shift_s=p_shift_s,
                )
                for s in seeds
            ]
            vals = {k: [r[k] for r in reps] for k in KEYS}
            out.append(
                {
                    "experiment": exp,
                    "terrain": terr,
                    "source": name,
                    "locomotion": loco,
                    "policy_sha256": reps[0]["policy_sha256"],
                    "seeds": seeds,
                    "falls": sum(r["fell"] for r in reps),
                    "t_fall": [r["t_fall"] for r in reps],
                    "commanded_gait_at_fall": [r["commanded_gait_at_fall"] for r in reps],
                    "mean": {k: float(np.mean(v)) for k, v in vals.items()},
                    "spread": {k: float(np.max(v) - np.min(v)) for k, v in vals.items()},
                    "runs": reps,
                }
            )
            at = [f"{r['t_fall']:.1f} s ({r['commanded_gait_at_fall']})" for r in reps if r["fell"]]
            arm = out[-1]["arm_at_limit_pct"] = float(np.mean([r["arm_at_limit_pct"] for r in reps]))
            print(
                f"{exp:10s} {terr:5s} {name:12s} falls {out[-1]['falls']}/{len(seeds)} {at}"
                f" arm at a limit {arm:.0f} % of ticks",
                flush=True,
            )
    return out


def markdown(rows: list[dict]) -> str:
    cols = ("U_cmd", "terrain", "source", "falls", "p_err [m]", "θ_err [rad]", "v_B_err [m/s]", "c_err [%]",
            "ω_B_err [rad/s]")  # fmt: skip
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    last = None
    for r in rows:
        key = (r["experiment"], r["terrain"])
        if key != last:
            th = THESIS[key]
            cells = " | ".join(f"{v:g}" for v in th)
            lines.append(f"| {key[0]} | {key[1]} | thesis | 0 | {cells} |")
            last = key
        n = len(r["seeds"])
        cells = " | ".join(
            f"{r['mean'][k]:.3g} ± {r['spread'][k] / 2:.2g}" if k != "c_err_avg_pct" else
            f"{r['mean'][k]:.1f} ± {r['spread'][k] / 2:.1f}"
            for k in KEYS
        )  # fmt: skip
        lines.append(f"| {key[0]} | {key[1]} | {r['source']} | {r['falls']}/{n} | {cells} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--locomotion", nargs="+", default=["lta-m", "kinematic"], choices=["lta-m", "kinematic"])
    p.add_argument("--policy", type=Path, nargs="+", default=[SHIPPED], help="π_LM files (lta-m sources)")
    p.add_argument("--p-amp", type=float, nargs=3, default=list(P_AMP_THESIS), help="lta-console evaluate")
    p.add_argument("--cycle", nargs="+", help="held-out gait cycle (lta-console evaluate --cycle)")
    p.add_argument("--p-shift", type=float, default=0.0, help="held-out p_cmd phase, s (evaluate --p-shift)")
    p.add_argument("--json", type=Path)
    p.add_argument("--markdown", type=Path)
    a = p.parse_args()
    sources: list[tuple[str, str, Path]] = []
    for loco in a.locomotion:
        if loco == "kinematic":
            sources.append(("kinematic", loco, SHIPPED))
        else:
            for pol in a.policy:
                sources.append(("π_LM" if pol == SHIPPED else pol.stem, loco, pol))
    rows = run(a.seeds, sources, tuple(a.p_amp), parse_cycle(a.cycle), a.p_shift)
    md = markdown(rows)
    print(md)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        meta = {"seeds": a.seeds, "p_amp_m": a.p_amp, "cycle": a.cycle, "p_shift_s": a.p_shift}
        a.json.write_text(json.dumps(meta | {"rows": rows}, indent=1))
    if a.markdown:
        a.markdown.parent.mkdir(parents=True, exist_ok=True)
        a.markdown.write_text(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
