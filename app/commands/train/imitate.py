"""``lta-console train imitate``: imitation data for π_LM from the kinematic walker
(:func:`app.learning.imitation.collect`)."""

from __future__ import annotations

import argparse

from app.commands.checks import COUNT, DURATION_S, EXISTING_FILE, FRACTION, NON_NEGATIVE, OUTPUT_FILE, SEED

NAME = "imitate"
HELP = (
    "collect imitation data: the kinematic walker (the expert) walks sampled commands through "
    "the LTA-M stack; writes --out .npz (observations, expert actions)"
)


def add_parser(sub: argparse._SubParsersAction) -> None:
    from lta_control.gait.gait_table import Gait

    p = sub.add_parser(NAME, help=HELP, description=HELP)
    p.add_argument("--episodes", type=COUNT, default=10, help="episodes to record (default 10)")
    p.add_argument("--duration", type=DURATION_S, default=8.0, help="seconds per episode (default 8)")
    p.add_argument("--seed", type=SEED, default=0, help="episode k uses seed * 1000 + k")
    p.add_argument("--out", type=OUTPUT_FILE, required=True, help="the .npz to write (after each episode)")
    p.add_argument("--policy", type=EXISTING_FILE, help="a student policy .npz that acts (DAgger)")
    p.add_argument("--beta", type=FRACTION, default=1.0, help="probability the expert acts (1: always)")
    p.add_argument("--noise", type=NON_NEGATIVE, default=0.02, help="N(0, σ) on the leg targets, rad (DART)")
    p.add_argument("--v-max", type=NON_NEGATIVE, default=1.0, help="forward speed commands up to this, m/s")
    p.add_argument("--wz-max", type=NON_NEGATIVE, default=0.5, help="yaw rate commands up to ±this, rad/s")
    p.add_argument(
        "--gaits",
        nargs="+",
        choices=[g.value for g in Gait],
        metavar="GAIT",
        help="gait pool to sample (default: imitation.GAIT_POOL, standing and the Ch. 6 gaits)",
    )
    p.add_argument(
        "--schedule",
        choices=("sampled", "cycled"),
        default="sampled",
        help="sampled: random segments; cycled: Table 6.1's gait cycle (app/learning/imitation.py)",
    )
    p.add_argument(
        "--arm-amp", type=NON_NEGATIVE, nargs=3, default=(0.15, 0.15, 0.15), help="p_cmd amplitudes x y z, m"
    )
    p.add_argument(
        "--arm-posture",
        type=NON_NEGATIVE,
        help="the loco WBC's arm posture weight during collection (default: LocoWbcConfig's; "
        "0 = off, as under the walker's legs in evaluate)",
    )


def run(args: argparse.Namespace) -> int:
    from app.learning.imitation import GAIT_POOL, ImitationConfig, collect

    cfg = ImitationConfig(
        out=args.out,
        episodes=args.episodes,
        duration_s=args.duration,
        seed=args.seed,
        policy=args.policy,
        beta=args.beta,
        noise=args.noise,
        v_max=args.v_max,
        wz_max=args.wz_max,
        gaits=tuple(args.gaits or (g.value for g in GAIT_POOL)),
        schedule=args.schedule,
        arm_amp=tuple(args.arm_amp),
        arm_posture=args.arm_posture,
    )
    collect(cfg, say=lambda line: print(line, flush=True))
    return 0
