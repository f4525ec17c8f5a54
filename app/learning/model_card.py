"""Write the model card of a shipped π_LM (:func:`write_card`, run by ``lta-console train card
POLICY.npz CARD.json --command "..." [--curve F.json ...] [--eval R.json ...] [--note TEXT]``).

The card holds the sha256 of the file, its dimensions and metadata (samples, epochs,
seed...), the exact command(s) that made it, a summary of each training curve (first,
best and last loss) and any evaluation reports given.
"""

from __future__ import annotations

import json
import platform
import subprocess
from collections.abc import Sequence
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


def write_card(
    policy: Path,
    card: Path,
    commands: Sequence[str] = (),
    curves: Sequence[Path] = (),
    evals: Sequence[Path] = (),
    note: str = "",
) -> dict:
    """Write ``card`` (JSON) for the policy file ``policy``; returns the card. ``commands``:
    the exact commands that made it; ``curves``: training curve files (BC ``bc_curve.json``
    or PPO ``curve.json``), summarised; ``evals``: evaluation report files, included whole."""
    pol = MlpPolicy.load(policy)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    out = {
        "file": policy.name,
        "sha256": file_sha256(policy),
        "obs_dim": pol.obs_dim,
        "act_dim": pol.act_dim,
        "hidden": [int(W.shape[0]) for W in pol.weights[:-1]],
        "activation": "LeakyReLU(0.01)",
        "meta": pol.meta,
        "commands": list(commands),
        "curves": [_curve_summary(c) for c in curves],
        "evaluations": [json.loads(e.read_text()) for e in evals],
        "code_commit": commit,
        "machine": f"{platform.machine()}, 1 of 2 shared CPU cores, no GPU",
        "note": note,
    }
    card.write_text(json.dumps(out, indent=1))
    return out
