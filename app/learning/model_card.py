"""Write the model card of a shipped π_LM: ``python -m app.learning.model_card POLICY.npz CARD.json
--command "..." [--curve F.json ...] [--eval R.json ...] [--note TEXT]``.

The card holds the sha256 of the file, its dimensions and metadata (samples, epochs,
seed...), the exact command(s) that made it, a summary of each training curve (first,
best and last loss) and any evaluation reports given.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
from pathlib import Path

from lta_control.policies.mlp_policy import MlpPolicy, file_sha256


def _curve_summary(path: Path) -> dict:
    rows = json.loads(path.read_text())
    if isinstance(rows, dict):  # PPO curve.json
        losses = rows.get("losses", [])
        return {"file": path.name, "iterations": len(losses), "first": losses[:1], "last": losses[-1:]}
    vals = [r["val"] for r in rows]
    return {
        "file": path.name,
        "epochs": len(rows),
        "val_first": vals[0],
        "val_best": min(vals),
        "val_last": vals[-1],
        "train_last": rows[-1]["train"],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.learning.model_card")
    p.add_argument("policy", type=Path)
    p.add_argument("card", type=Path)
    p.add_argument("--command", action="append", default=[])
    p.add_argument("--curve", type=Path, action="append", default=[])
    p.add_argument("--eval", type=Path, action="append", default=[])
    p.add_argument("--note", default="")
    a = p.parse_args(argv)
    pol = MlpPolicy.load(a.policy)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    card = {
        "file": a.policy.name,
        "sha256": file_sha256(a.policy),
        "obs_dim": pol.obs_dim,
        "act_dim": pol.act_dim,
        "hidden": [int(W.shape[0]) for W in pol.weights[:-1]],
        "activation": "LeakyReLU(0.01)",
        "meta": pol.meta,
        "commands": a.command,
        "curves": [_curve_summary(c) for c in a.curve],
        "evaluations": [json.loads(e.read_text()) for e in a.eval],
        "code_commit": commit,
        "machine": f"{platform.machine()}, 1 of 2 shared CPU cores, no GPU",
        "note": a.note,
    }
    a.card.write_text(json.dumps(card, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
