"""Behaviour cloning of π_LM from imitation data (:func:`clone`, run by ``lta-console train
clone --data A.npz [B.npz ...] --out DIR [--epochs N] [--init P.npz]``): writes
DIR/policy.npz, DIR/bc_curve.json and TensorBoard event files (loss/train, loss/val); one
line of progress per epoch."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter

from lta_control.policies.mlp_policy import MlpPolicy
from lta_control.training.behaviour_cloning import BcConfig, fit


def clone(
    data: Sequence[Path],
    out: Path,
    epochs: int = 30,
    seed: int = 0,
    init: Path | None = None,
    say: Callable[[str], None] = print,
) -> dict:
    """Fit π_LM to the ``obs`` → ``expert`` pairs of the ``data`` files (made by ``lta-console
    train imitate``), from ``init`` (keeping its normaliser) or from scratch; writes under
    ``out``. Returns {"sha256": of policy.npz, "samples": n, "val": the last validation MSE}."""
    torch.set_num_threads(1)
    obs = np.concatenate([np.load(f)["obs"] for f in data])
    act = np.concatenate([np.load(f)["expert"] for f in data])
    out.mkdir(parents=True, exist_ok=True)
    writer = SummaryWriter(str(out))
    t0 = time.time()

    def progress(ep: int, tr: float, vl: float) -> None:
        el = time.time() - t0
        say(
            f"epoch {ep}/{epochs} train {tr:.4f} val {vl:.4f} elapsed {el:.0f}s "
            f"eta {el / ep * (epochs - ep):.0f}s"
        )

    start = MlpPolicy.load(init) if init else None
    pol, curve = fit(obs, act, BcConfig(epochs=epochs, seed=seed), start, writer, progress)
    writer.close()
    pol.meta = {
        "trained": "behaviour cloning of the kinematic walker (lta-console train imitate)",
        "samples": len(obs),
        "epochs": epochs,
        "seed": seed,
        "data": [f.name for f in data],
        "bc_wall_s": round(time.time() - t0, 1),
        "final_val_mse": curve[-1]["val"],
    }
    sha = pol.save(out / "policy.npz")
    (out / "bc_curve.json").write_text(json.dumps(curve, indent=1))
    return {"sha256": sha, "samples": len(obs), "val": curve[-1]["val"]}
