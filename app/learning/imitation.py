"""Imitation data for π_LM: the kinematic walker as expert, run through the LTA-M stack.

``lta-console train imitate --episodes N --seed S --out out/bc/data.npz [--policy P --beta B]``
(:func:`collect`; the flags are :class:`ImitationConfig`'s fields).

Each episode samples a command schedule (Table 5.3 style, within what the expert was
validated on): segments of 1.5-3 s with v_x ~ U(0, --v-max) m/s, ω_z ~ U(±--wz-max) rad/s,
a gait from the Ch. 6 pool and a ramp time t_acc ~ U(0, 0.5) s; p_cmd a sinusoid about
the nominal EE (amplitudes U(0, 1) · --arm-amp m per axis, 0.1-0.4 Hz). ``--schedule cycled``
instead switches the gait every 2 s through the pool in the Table 6.1 order (from a random
gait of it, after 1 s standing) under a constant or a sinusoidal v_x / ω_z command: the gait
switches the evaluation makes, which random segments rarely chain. The executed leg targets carry
N(0, 0.02 rad) noise (DART: the expert's labels then cover the states its own errors
lead to); with ``--policy`` and ``--beta`` < 1 the student acts (DAgger).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from app.learning.rollout import CommandFn, RolloutConfig, run_episode
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.policies.mlp_policy import MlpPolicy

GAIT_POOL = (Gait.stand, Gait.trot, Gait.run, Gait.limp, Gait.amble, Gait.hop)


def sampled_commands(
    rng: np.random.Generator,
    duration: float,
    gaits=GAIT_POOL,
    v_max: float = 1.0,
    wz_max: float = 0.5,
    arm_amp: tuple[float, float, float] = (0.15, 0.15, 0.15),
) -> CommandFn:
    segs = []
    t = 0.5
    v0 = np.zeros(2)
    while t < duration:
        T = float(rng.uniform(1.5, 3.0))
        g = gaits[int(rng.integers(len(gaits)))]
        v1 = (
            np.array([rng.uniform(0.0, v_max), rng.uniform(-wz_max, wz_max)])
            if g is not Gait.stand
            else np.zeros(2)
        )
        segs.append((t, T, float(rng.uniform(0.0, 0.5)), v0.copy(), v1, g))
        v0, t = v1, t + T
    amp = rng.uniform(0.0, 1.0, 3) * np.asarray(arm_amp)
    freq = rng.uniform(0.1, 0.4, 3)
    ph = rng.uniform(0, 2 * np.pi, 3)

    def at(t: float) -> tuple[VelocityCommand, np.ndarray]:
        dp = amp * np.sin(2 * np.pi * freq * t + ph) - amp * np.sin(ph)
        for t0, T, tacc, va, vb, g in segs:
            if t0 <= t < t0 + T:
                w = 1.0 if tacc <= 0 else min(1.0, (t - t0) / tacc)
                v = va + w * (vb - va)
                return VelocityCommand(float(v[0]), 0.0, float(v[1]), g), dp
        return VelocityCommand(0.0, 0.0, 0.0, Gait.stand), dp

    return at


def cycled_commands(
    rng: np.random.Generator,
    gaits=GAIT_POOL[1:],
    v_max: float = 1.0,
    wz_max: float = 0.5,
    arm_amp: tuple[float, float, float] = (0.15, 0.15, 0.15),
) -> CommandFn:
    """Table 6.1-like episodes with drawn parameters: 1 s standing, then the gait switched
    every 2 s through ``gaits`` in order (from a random one); half the episodes a constant
    v_x ~ U(0.3, v_max), half v_x = A (1 − cos(2π s / T)) / 2, ω_z = B sin(2π s / T) with
    A ~ U(0.5, v_max), B ~ U(0, wz_max), T ~ U(6, 14) s; p_cmd sinusoids of U(0.5, 1) ·
    ``arm_amp`` at U(0.1, 0.3) Hz. Commands ramp in over 0.5 s, as in the evaluation."""
    start = int(rng.integers(len(gaits)))
    constant = bool(rng.random() < 0.5)
    v_c = float(rng.uniform(0.3, v_max))
    A, B, T = float(rng.uniform(0.5, v_max)), float(rng.uniform(0.0, wz_max)), float(rng.uniform(6.0, 14.0))
    amp = rng.uniform(0.5, 1.0, 3) * np.asarray(arm_amp)
    freq = rng.uniform(0.1, 0.3, 3)
    ph = rng.uniform(0, 2 * np.pi, 3)

    def at(t: float) -> tuple[VelocityCommand, np.ndarray]:
        if t < 1.0:
            return VelocityCommand(0.0, 0.0, 0.0, Gait.stand), np.zeros(3)
        s = t - 1.0
        w = min(1.0, s / 0.5)
        g = gaits[(start + int(s // 2.0)) % len(gaits)]
        if constant:
            vx, wz = v_c, 0.0
        else:
            vx = A * (1.0 - np.cos(2 * np.pi * s / T)) / 2.0
            wz = B * np.sin(2 * np.pi * s / T)
        dp = w * amp * np.sin(2 * np.pi * freq * s + ph) - w * amp * np.sin(ph)
        return VelocityCommand(float(w * vx), 0.0, float(w * wz), g), dp

    return at


@dataclass(frozen=True)
class ImitationConfig:
    """What :func:`collect` records. out: the ``.npz`` written (``obs``, ``expert``).
    episodes of ``duration_s`` s each, seeds ``seed * 1000 + episode``. policy, beta: the
    student acting with probability 1 − beta (DAgger; None: the expert alone). noise: std
    of the N(0, σ) on the executed leg targets, rad (DART). v_max (m/s), wz_max (rad/s),
    gaits, schedule, arm_amp (m per axis): the command schedule (module docstring).
    arm_posture: the loco WBC's arm posture weight (None: LocoWbcConfig's; 0: off)."""

    out: Path
    episodes: int = 10
    duration_s: float = 8.0
    seed: int = 0
    policy: Path | None = None
    beta: float = 1.0
    noise: float = 0.02
    v_max: float = 1.0
    wz_max: float = 0.5
    gaits: tuple[str, ...] = tuple(g.value for g in GAIT_POOL)
    schedule: Literal["sampled", "cycled"] = "sampled"
    arm_amp: tuple[float, float, float] = (0.15, 0.15, 0.15)
    arm_posture: float | None = None


def collect(cfg: ImitationConfig, say: Callable[[str], None] = print) -> int:
    """Run the episodes and write ``cfg.out`` after each (atomically: readers never see a
    half-written file); returns the number of samples. ``say``: one progress line an
    episode. The last 0.5 s before a fall are dropped.

    Raises:
        ValueError: a negative ``arm_posture`` or an unknown gait name.
    """
    if cfg.arm_posture is not None and not cfg.arm_posture >= 0.0:
        raise ValueError(f"--arm-posture {cfg.arm_posture}: a weight >= 0")
    pool = tuple(Gait(g) for g in cfg.gaits)
    pol = MlpPolicy.load(cfg.policy) if cfg.policy else None
    obs, exp = [], []
    n = 0
    t0 = time.time()
    for ep in range(cfg.episodes):
        rng = np.random.default_rng(cfg.seed * 1000 + ep)
        rcfg = RolloutConfig(
            duration_s=cfg.duration_s,
            seed=cfg.seed * 1000 + ep,
            beta=cfg.beta,
            action_noise=cfg.noise,
            record=True,
            arm_posture_weight=cfg.arm_posture,
        )
        if cfg.schedule == "cycled":
            cycle = tuple(g for g in pool if g is not Gait.stand) or GAIT_POOL[1:]
            cmds = cycled_commands(rng, cycle, cfg.v_max, cfg.wz_max, tuple(cfg.arm_amp))
        else:
            cmds = sampled_commands(rng, cfg.duration_s, pool, cfg.v_max, cfg.wz_max, tuple(cfg.arm_amp))
        out = run_episode(rcfg, pol, cmds)
        keep = len(out["obs"]) - (250 if out["fell"] else 0)  # drop the last 0.5 s before a fall
        if keep > 0:
            obs.append(out["obs"][:keep])
            exp.append(out["expert"][:keep])
        n = sum(len(o) for o in obs)
        el = time.time() - t0
        say(
            f"[{ep + 1}/{cfg.episodes}] fell={out['fell']} samples={n} "
            f"elapsed={el:.0f}s eta={el / (ep + 1) * (cfg.episodes - ep - 1):.0f}s"
        )
        if not obs:
            continue
        cfg.out.parent.mkdir(parents=True, exist_ok=True)
        tmp = cfg.out.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, obs=np.concatenate(obs), expert=np.concatenate(exp))
        tmp.replace(cfg.out)  # readers never see a half-written file
    return n
