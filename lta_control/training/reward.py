"""The loco-manipulation reward r_LM, thesis eqs 6.19-6.21 with 5.5-5.9.

``r_LM = w_η r_η + w_v r_v + w_f r_f + w_stab r_stab + w_e r_e`` with the thesis weights
w_η = −1.5, w_v = 15, w_f = −10, w_stab = −5, w_e = 15 and ψ(x) = 1 − tanh(x²).

* r_η (6.21)   = k_jerk‖q̈‖² + k_τ‖τ‖² + ‖q*_t − q*_{t−1}‖ + ‖Δp_t − Δp_{t−1}‖
* r_v (5.7)    = ψ(‖v_B − v_B^cmd‖ / σ_v), v_B = [v_x, v_y, ω_z] (base-yaw frame)
* r_f (5.8)    = |c_err| + Σ_i ‖p_i − p_i^ref‖²
* r_stab (5.9) = Σ_stance ‖ṗ_i‖² + ‖ω_xy‖² + (1 − ψ(‖αR_B − αR_B^des‖²))
                 − ψ((z_B − z_nom)²) + ‖q_hip‖²
* r_e (6.20)   = ψ(‖p_EE − p_cmd‖ / σ_p) + ψ(‖θ_EE − θ_cmd‖ / σ_θ) (world; θ error as the
  log map)

Choices where the thesis is vague (say so, never hide it):

* ‖q̈‖² and ‖τ‖² in SI units are 10⁴-10⁶ on a 100 kg robot and would drown every other
  term; they carry scales ``k_jerk``, ``k_τ`` (defaults bring a nominal trot to O(1)).
* eq 5.9 writes ``+ψ(‖αR_B − αR_B^des‖²)`` with w_stab < 0, which would *penalise* a level
  base (ψ is 1 at zero error); the orientation term is taken as the error ``1 − ψ``.
* q_hip is measured from the home hip angles (zero hip angle is the home pose on B1).
* The tracking kernels. Eqs 5.7 and 6.20 write ψ(‖e‖²) with ψ(x) = 1 − tanh(x²), which
  is 1 − tanh(‖e‖⁴) in SI units: flat where the errors of Table 6.1 live (r_e moves by
  1e-4 between 0 and 0.1 m, by 0.8 % at 0.3 m; r_v by 0.8 % at 0.3 m/s), so the terms
  barely grade a policy by its tracking. Here ψ takes the error norm over a scale,
  ψ(‖e‖/σ) = 1 − tanh(‖e‖²/σ²) (a Gaussian-like kernel, slope ∝ e near zero):
  σ_v = 0.5 m/s, σ_p = 0.15 m, σ_θ = 0.5 rad (≈ 4× the thesis' errors).
  ``literal_psi=True`` restores the thesis' form (every PPO run before this change used
  it). The stability term's ψ(‖αR_B − αR_B^des‖²) and ψ((z_B − z_nom)²) stay as written
  by default.
* The same flatness hides a crouch: ψ((z_B − z_nom)²) = 1 − tanh(Δz⁴) moves by 2e-6 at
  Δz = 37 mm and the orientation term by 1e-6 at 0.033 rad of pitch, so a PPO fine-tune
  could sit 37 mm lower and pitched at no cost (issue 14's notes). ``sigma_z``
  and ``sigma_up`` (None: as written) scale them as the tracking kernels are:
  ψ(|Δz|/σ_z) and 1 − ψ(‖Δα‖/σ_up).
  Measured with it (3 Table 6.1 seeds, PPO fine-tunes of the shipped policy): θ_err
  0.19-0.22 rad against the shipped 0.23-0.26, v_B_err and falls worse (see the notes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def psi(x: np.ndarray | float) -> np.ndarray | float:
    """ψ(x) = 1 − tanh(x²): 1 at 0, → 0 for |x| ≫ 1."""
    return 1.0 - np.tanh(np.square(x))


@dataclass(frozen=True)
class RewardWeights:
    w_eta: float = -1.5
    w_v: float = 15.0
    w_f: float = -10.0
    w_stab: float = -5.0
    w_e: float = 15.0
    k_jerk: float = 1e-7
    k_tau: float = 1e-5
    sigma_v: float = 0.5  # m/s (rad/s for ω_z)
    sigma_p: float = 0.15  # m
    sigma_theta: float = 0.5  # rad
    literal_psi: bool = False  # True: ψ(‖e‖²) as eqs 5.7 / 6.20 are written (module docstring)
    sigma_z: float | None = None  # m; None: ψ((z_B − z_nom)²) as eq 5.9 is written
    sigma_up: float | None = None  # (unit vector); None: ψ(‖Δα‖²) as eq 5.9 is written

    def __post_init__(self) -> None:
        for name in ("sigma_v", "sigma_p", "sigma_theta", "sigma_z", "sigma_up"):
            v = getattr(self, name)
            if v is not None and not v > 0.0:
                raise ValueError(f"RewardWeights.{name} must be > 0, got {v}")
        for name in ("k_jerk", "k_tau"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"RewardWeights.{name} must be >= 0, got {getattr(self, name)}")


@dataclass
class RewardInputs:
    """One tick of one environment (frames in the module docstring)."""

    ddq: np.ndarray  # (n,) rad/s², joint accelerations
    tau: np.ndarray  # (n,) N m
    q_ref: np.ndarray  # (12,) this action's leg targets
    q_ref_prev: np.ndarray
    dp_ref: np.ndarray  # (3,) this action's Δp_ref
    dp_ref_prev: np.ndarray
    v_b: np.ndarray  # (3,) [v_x, v_y, ω_z] base-yaw frame
    v_cmd: np.ndarray  # (3,)
    contact: np.ndarray  # (4,) bool measured
    c_ref: np.ndarray  # (4,) bool scheduled
    p_feet: np.ndarray  # (4, 3) m
    p_feet_ref: np.ndarray  # (4, 3) m
    v_feet: np.ndarray  # (4, 3) m/s
    omega_xy: np.ndarray  # (2,) roll/pitch rates, rad/s
    up_base: np.ndarray  # (3,) αR_B: world up in base axes
    up_des: np.ndarray  # (3,) αR_B^des
    z: float  # m, the base's height above its feet' mean (reads the same on rough ground)
    z_nom: float  # m, the same at the home pose
    q_hip: np.ndarray  # (4,) hip angles from home, rad
    p_ee: np.ndarray  # (3,) world
    p_cmd: np.ndarray  # (3,) world
    rot_err: np.ndarray  # (3,) log-map EE orientation error, rad


def reward_terms(x: RewardInputs, w: RewardWeights) -> dict[str, float]:
    """The five grouped terms (unweighted) of eq 6.19."""
    r_eta = (
        w.k_jerk * float(x.ddq @ x.ddq)
        + w.k_tau * float(x.tau @ x.tau)
        + float(np.linalg.norm(x.q_ref - x.q_ref_prev))
        + float(np.linalg.norm(x.dp_ref - x.dp_ref_prev))
    )
    dv = x.v_b - x.v_cmd
    dp = x.p_ee - x.p_cmd
    if w.literal_psi:
        r_v = float(psi(dv @ dv))
        r_e = float(psi(dp @ dp)) + float(psi(x.rot_err @ x.rot_err))
    else:
        r_v = float(psi(np.sqrt(dv @ dv) / w.sigma_v))
        r_e = float(psi(np.sqrt(dp @ dp) / w.sigma_p)) + float(
            psi(np.sqrt(x.rot_err @ x.rot_err) / w.sigma_theta)
        )
    c_err = np.count_nonzero(np.asarray(x.contact, bool) != np.asarray(x.c_ref, bool))
    r_f = float(c_err) + float(np.sum(np.square(x.p_feet - x.p_feet_ref)))
    stance = np.asarray(x.c_ref, bool)
    du = x.up_base - x.up_des
    dz = x.z - x.z_nom
    tilt = float(psi(du @ du)) if w.sigma_up is None else float(psi(np.sqrt(du @ du) / w.sigma_up))
    height = float(psi(dz * dz)) if w.sigma_z is None else float(psi(abs(dz) / w.sigma_z))
    r_stab = (
        float(np.sum(np.square(x.v_feet[stance])))
        + float(x.omega_xy @ x.omega_xy)
        + (1.0 - tilt)
        - height
        + float(x.q_hip @ x.q_hip)
    )
    return {"eta": r_eta, "v": r_v, "f": r_f, "stab": r_stab, "e": r_e}


def total_reward(terms: dict[str, float], w: RewardWeights) -> float:
    """Eq 6.19."""
    return (
        w.w_eta * terms["eta"]
        + w.w_v * terms["v"]
        + w.w_f * terms["f"]
        + w.w_stab * terms["stab"]
        + w.w_e * terms["e"]
    )
