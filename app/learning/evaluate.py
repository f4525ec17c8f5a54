"""``lta-console evaluate``: the thesis Table 6.1 experiments (§6.3.1) in MuJoCo.

``--experiment constant``: U_cmd = [0.75, 0, 0] m/s, the gait cycled through the pool
[trot, run, limp, amble, hop] every 2 s (π_G not used, as in the thesis); ``sinusoidal``:
v_x = 1.1 (1 − cos(2π t / 10)) / 2 m/s (0 to 1.1: the training range of Table 5.3 is
v_x ∈ [0, 1.5], so the thesis' "amplitude 1.1" is read as forward speeds up to 1.1) and
ω_z = 0.5 sin(2π t / 10) rad/s, with the same gait cycle.
Both with p_cmd = nominal EE + [0.3 sin(2π 0.2 t), 0.3 sin(2π 0.25 t), 0.6 sin(2π 0.15 t)] m
(x, y in the base-yaw frame, z world; the thesis gives amplitudes, not frequencies).
The first second is standing (commands ramp in over it). Duration 11 s.

``--locomotion lta-m``: legs from the shipped π_LM; ``kinematic``: legs from the
model-based kinematic walker (its set-points as pure-PD targets) — both through the same
Kalman filter + loco-manipulation WBC for the arm, so the rows differ in the legs and in
one setting: under the walker's legs the WBC's arm posture task is off
(``KINEMATIC_ARM_POSTURE``).

Report keys (means over the run, truth from the simulator): ``fell``, ``p_err_m``
(‖p_EE − p_cmd‖), ``theta_err_rad`` (‖log(R_cmd R_EEᵀ)‖), with M_cmd placed on the *true*
base (its x, y are base-relative, its z a world height: eqs 6.1-6.3);
``p_err_est_frame_m`` / ``theta_err_est_frame_rad`` are the same errors against M_cmd placed
on the *estimated* base, where the controller puts it (they add the estimator's drift in
the world to the EE's error, ~0.06 m by 11 s of walking); ``v_b_err_mps``
(‖[v_x, v_y] − command‖, base-yaw frame), ``c_err_avg_pct`` (foot-ticks whose contact
differs from the BGS' c_ref, %), ``omega_b_err_radps`` (‖ω_B − [0, 0, ω_z^cmd]‖),
``gaits`` (deployed, in order), ``policy_sha256``; for a fallen run, ``gait_at_fall``
(the BGS' gait at the fall, or "transition") and ``commanded_gait_at_fall`` (the
experiment's gait then): Table 6.1's falls here come mostly in the last gait of the cycle.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from app.learning.rollout import RolloutConfig, quat_matrix, run_episode
from lta_control.gait.gait_table import Gait
from lta_control.gait.scheduler import VelocityCommand
from lta_control.policies.mlp_policy import MlpPolicy, file_sha256
from robots import registry

CYCLE = (Gait.trot, Gait.run, Gait.limp, Gait.amble, Gait.hop)
DURATION_S = 11.0
SHIPPED = Path(__file__).resolve().parents[2] / "lta_control" / "policies" / "weights" / "lta_m_b1_z1.npz"
#: p_cmd amplitudes (x, y, z), m, as §6.3.1 writes them. Read as peaks about the nominal EE,
#: 13 % of the z sinusoid's path (z from 0.29 to 1.49 m on b1_z1) lies beyond the Z1's reach
#: from its shoulder (0.87 m at most), pointing or not; read as peak-to-peak (half of these),
#: every point is within 0.69 m. ``--p-amp`` chooses; the default is the text as written.
P_AMP_THESIS = (0.3, 0.3, 0.6)
ARM_LIMIT_BAND = 0.05  # rad: an arm joint this close to a limit counts as at it
#: The loco WBC's arm posture weight under the kinematic walker's legs: off. Over Table 6.1
#: seeds 0-5 the walker fell in 23 of 24 runs with π_LM's default (0.3; all six constant /
#: flat runs in hop at 9.9-10.0 s), 8 with 0.1, and 9 with none (measured 2026-12-18).
#: Why the posture's arm motion upsets the walker's hop is not understood (its IK keeps the
#: arm welded at the start pose either way); π_LM's falls did not rise with it (16 vs 20).
KINEMATIC_ARM_POSTURE = 0.0


def experiment(
    name: str,
    p_amp: tuple[float, float, float] = P_AMP_THESIS,
    cycle: tuple[Gait, ...] = CYCLE,
    p_shift_s: float = 0.0,
):
    """The schedule t ↦ (U_cmd, p_cmd offset). ``cycle`` and ``p_shift_s`` (the p_cmd
    sinusoids read ``p_shift_s`` later, their 0.5 s ramp kept) give held-out variants of
    Table 6.1's schedule: where a policy falls moves with both (see the notes)."""
    if name not in ("constant", "sinusoidal"):
        raise ValueError(f"--experiment {name!r}: choose constant or sinusoidal")
    if not cycle:
        raise ValueError("--cycle: name at least one gait")
    if not math.isfinite(p_shift_s):
        raise ValueError(f"--p-shift {p_shift_s}: a finite time, s")
    ax, ay, az = (float(v) for v in p_amp)

    def at(t: float):
        if t < 1.0:
            return VelocityCommand(0.0, 0.0, 0.0, Gait.stand), np.zeros(3)
        s = t - 1.0
        gait = cycle[int(s // 2.0) % len(cycle)]
        w = min(1.0, s / 0.5)
        if name == "constant":
            vx, wz = 0.75 * w, 0.0
        else:
            vx = 0.55 * (1.0 - np.cos(2 * np.pi * s / 10.0))
            wz = 0.5 * np.sin(2 * np.pi * s / 10.0)
        sp = s + p_shift_s
        dp = w * np.array(
            [
                ax * np.sin(2 * np.pi * 0.2 * sp),
                ay * np.sin(2 * np.pi * 0.25 * sp),
                az * np.sin(2 * np.pi * 0.15 * sp),
            ]
        )
        return VelocityCommand(float(vx), 0.0, float(wz), gait), dp

    return at


def parse_cycle(names: list[str] | None) -> tuple[Gait, ...]:
    """``--cycle`` names → gaits (default: Table 6.1's cycle); an unknown name is a ValueError."""
    if names is None:
        return CYCLE
    known = {g.value for g in Gait}
    bad = [n for n in names if n not in known]
    if bad:
        raise ValueError(
            f"--cycle {' '.join(names)}: unknown gait {bad[0]!r} (known: {', '.join(sorted(known))})"
        )
    return tuple(Gait(n) for n in names)


def score(tr: dict) -> dict:
    """Table 6.1's mean errors from a run's traces (see the module docstring)."""

    def pose_errors(p_cmd: np.ndarray, R_cmd: np.ndarray) -> tuple[float, float]:
        p = np.linalg.norm(tr["p_ee"] - p_cmd, axis=1)
        th = [np.linalg.norm(pin.log3(Rc @ Re.T)) for Rc, Re in zip(R_cmd, tr["R_ee"], strict=True)]
        return float(p.mean()), float(np.mean(th))

    p_err, th_err = pose_errors(tr["p_cmd_true"], tr["R_cmd_true"])
    p_err_est, th_err_est = pose_errors(tr["p_cmd_w"], tr["R_cmd_w"])
    v_err, w_err = [], []
    for q, v, w, c in zip(tr["base_quat"], tr["base_vel"], tr["base_omega"], tr["v_cmd"], strict=True):
        R = quat_matrix(q)
        yaw = np.arctan2(R[1, 0], R[0, 0])
        cy, sy = np.cos(yaw), np.sin(yaw)
        v_err.append(np.hypot(cy * v[0] + sy * v[1] - c[0], -sy * v[0] + cy * v[1] - c[1]))
        w_err.append(np.linalg.norm(w - [0.0, 0.0, c[2]]))
    c_err = 100.0 * float(np.mean(tr["contact"] != tr["c_ref"]))
    gaits: list[str] = []
    for g in tr["gait"]:
        if g != "transition" and (not gaits or gaits[-1] != g):
            gaits.append(g)
    return {
        "p_err_m": p_err,
        "theta_err_rad": th_err,
        "p_err_est_frame_m": p_err_est,
        "theta_err_est_frame_rad": th_err_est,
        "v_b_err_mps": float(np.mean(v_err)),
        "c_err_avg_pct": c_err,
        "omega_b_err_radps": float(np.mean(w_err)),
        "gaits": gaits,
        # share of ticks with an arm joint within ARM_LIMIT_BAND of a limit: a policy whose
        # run leaves the arm stuck there (and so still) falls less without controlling better
        "arm_at_limit_pct": 100.0 * float(np.mean(tr["arm_limit_margin"] < ARM_LIMIT_BAND)),
    }


def evaluate(
    experiment_name: str,
    terrain: str,
    locomotion: str,
    robot: str,
    seed: int,
    policy_path: Path = SHIPPED,
    duration_s: float = DURATION_S,
    p_amp: tuple[float, float, float] = P_AMP_THESIS,
    cycle: tuple[Gait | str, ...] = CYCLE,
    p_shift_s: float = 0.0,
) -> dict:
    registry.get(robot)
    cycle = parse_cycle([str(g) for g in cycle])  # names or Gait members
    if locomotion not in ("lta-m", "kinematic"):
        raise ValueError(f"--locomotion {locomotion!r}: choose lta-m or kinematic")
    sim_factory = None
    if terrain == "rough":
        from app.backends.terrain import rough_sim_factory

        sim_factory = rough_sim_factory(seed)
    elif terrain != "flat":
        raise ValueError(f"--terrain {terrain!r}: choose flat or rough")
    pol = MlpPolicy.load(policy_path) if locomotion == "lta-m" else None
    cfg = RolloutConfig(
        robot=robot,
        duration_s=duration_s,
        seed=seed,
        beta=1.0 if pol is None else 0.0,
        sim_factory=sim_factory,
        arm_posture_weight=None if pol is not None else KINEMATIC_ARM_POSTURE,
    )
    if len(p_amp) != 3 or min(p_amp) < 0.0:
        raise ValueError(f"--p-amp {list(p_amp)}: three amplitudes x y z in m, none negative")
    schedule = experiment(experiment_name, p_amp, cycle, p_shift_s)
    tr = run_episode(cfg, pol, schedule)
    out = {
        "experiment": experiment_name,
        "terrain": terrain,
        "locomotion": locomotion,
        "robot": robot,
        "seed": seed,
        "fell": bool(tr["fell"]),
        "t_fall": tr["t_fall"],
        "gait_at_fall": tr["gait"][-1] if tr["fell"] else None,
        "commanded_gait_at_fall": schedule(tr["t_fall"])[0].gait.value if tr["fell"] else None,
        "duration_s": float(tr["t"][-1] + cfg.dt),
        "qp_failures": int(tr["qp_failures"]),
        "policy_sha256": file_sha256(policy_path) if pol is not None else None,
        "p_amp_m": [float(v) for v in p_amp],
        "cycle": [g.value for g in cycle],
        "p_shift_s": float(p_shift_s),
    }
    return out | score(tr)


def cmd_evaluate(args) -> int:
    try:
        rep = evaluate(
            args.experiment,
            args.terrain,
            args.locomotion,
            args.robot,
            args.seed,
            args.policy or SHIPPED,
            p_amp=tuple(args.p_amp),
            cycle=tuple(args.cycle) if args.cycle else CYCLE,  # names: evaluate parses them
            p_shift_s=args.p_shift,
        )
    except (ValueError, KeyError) as exc:
        print(f"lta-console evaluate: {exc}", file=sys.stderr)
        return 2
    if args.report:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text(json.dumps(rep, indent=2))
    print(json.dumps(rep, indent=2))
    return 0
