"""Behaviour cloning of π_LM from imitation data: ``python -m app.learning.behaviour_cloning --data A.npz
[B.npz ...] --out DIR [--epochs N] [--init P.npz]`` writes DIR/policy.npz, DIR/bc_curve.json
and TensorBoard event files (loss/train, loss/val); one line of progress per epoch."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter

from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.training.behaviour_cloning import BcConfig, fit


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.learning.behaviour_cloning")
    p.add_argument("--data", type=Path, nargs="+", required=True)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--init", type=Path, help="start from this policy (keeps its normaliser)")
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    obs = np.concatenate([np.load(f)["obs"] for f in a.data])
    act = np.concatenate([np.load(f)["expert"] for f in a.data])
    a.out.mkdir(parents=True, exist_ok=True)
    writer = SummaryWriter(str(a.out))
    t0 = time.time()

    def progress(ep: int, tr: float, vl: float) -> None:
        el = time.time() - t0
        print(
            f"epoch {ep}/{a.epochs} train {tr:.4f} val {vl:.4f} elapsed {el:.0f}s "
            f"eta {el / ep * (a.epochs - ep):.0f}s",
            flush=True,
        )

    init = MlpPolicy.load(a.init) if a.init else None
    pol, curve = fit(obs, act, BcConfig(epochs=a.epochs, seed=a.seed), init, writer, progress)
    writer.close()
    pol.meta = {
        "trained": "behaviour cloning of the kinematic walker (app.learning.imitation)",
        "samples": len(obs),
        "epochs": a.epochs,
        "seed": a.seed,
        "data": [f.name for f in a.data],
        "bc_wall_s": round(time.time() - t0, 1),
        "final_val_mse": curve[-1]["val"],
    }
    sha = pol.save(a.out / "policy.npz")
    (a.out / "bc_curve.json").write_text(json.dumps(curve, indent=1))
    print(json.dumps({"sha256": sha, "samples": len(obs), "val": curve[-1]["val"]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
