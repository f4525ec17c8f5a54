"""Observation and action layouts of the loco-manipulation policy π_LM (thesis §6.2.3).

``o_LM = [β_L, s, v_B^cmd, p_B^EE, ṗ_B^EE]`` with
``s = [α R_Bᵀ, q, ω_B, q̇, v_B, z_B, τ, c]`` (§5.2.4), every entry from the state
estimator and the sensors, never the simulator's truth. Named slices (``layout.q``,
``layout.beta_L``...) index one flat vector; nothing else knows the offsets.

Frames and units (all base-relative quantities use the *estimated* base pose):

* β_L (16): the BGS' ``[c_ref (4), p_ref x (4), y (4), z (4)]`` with the foot references
  expressed in the base frame, ``R_Bᵀ (p_ref - p_B)`` (m). The scheduler gives them in the
  world; a policy seeing world positions would have to learn translation invariance.
* α R_Bᵀ (3): gravity's up axis in the base frame (α = [0, 0, 1]).
* q, q̇, τ (n each): the ``n`` legs + arm joints (rad, rad/s, N m), description order,
  the gripper excluded (it is commanded directly, §3).
* ω_B, v_B (3 each): base angular and linear velocity, base axes (rad/s, m/s).
* z_B (1): base height above the estimator's ground (m). c (4): measured contacts (0/1).
* v_B^cmd (3): [v_x, v_y, ω_z] command, base-yaw frame (m/s, rad/s).
* p_B^EE, ṗ_B^EE (3 each): EE position relative to the base and its rate, base axes.

For B1 + Z1 (n = 18): 16 + (3 + 18 + 3 + 18 + 3 + 1 + 18 + 4 = 68) + 3 + 3 + 3 = **93**.
The thesis quotes R^100; it does not list the extra 7 (its s for B1 alone is 50 = this
formula with n = 12, so its β_L and s are these; the difference is unexplained there).

``a_LM = [q_ref (legs, 12, rad, description order), Δp_ref (3, m, base-yaw frame)]`` ∈ R^15,
as the thesis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ObservationLayout:
    """Named slices of ``o_LM`` for a robot with ``n_joints`` observed joints."""

    n_joints: int
    n_feet: int = 4

    def _offsets(self) -> dict[str, tuple[int, int]]:
        n, f = self.n_joints, self.n_feet
        sizes = (
            ("beta_L", 4 * f),
            ("up", 3),
            ("q", n),
            ("omega", 3),
            ("dq", n),
            ("v", 3),
            ("z", 1),
            ("tau", n),
            ("contact", f),
            ("v_cmd", 3),
            ("p_ee", 3),
            ("dp_ee", 3),
        )
        out, i = {}, 0
        for name, k in sizes:
            out[name] = (i, i + k)
            i += k
        return out

    def __post_init__(self) -> None:
        for name, (a, b) in self._offsets().items():
            object.__setattr__(self, name, slice(a, b))  # layout.q, layout.beta_L, ...

    def __getattr__(self, name: str) -> slice:  # for type checkers; __post_init__ sets them
        raise AttributeError(name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._offsets())

    @property
    def dim(self) -> int:
        return max(b for _, b in self._offsets().values())

    @property
    def state(self) -> slice:
        """The slice of ``s`` (§5.2.4): from α R_Bᵀ to c."""
        offs = self._offsets()
        return slice(offs["up"][0], offs["contact"][1])


@dataclass(frozen=True)
class ActionLayout:
    """Named slices of ``a_LM``: ``q_ref`` (leg joints) then ``dp_ref`` (3)."""

    n_legs: int = 12

    @property
    def q_ref(self) -> slice:
        return slice(0, self.n_legs)

    @property
    def dp_ref(self) -> slice:
        return slice(self.n_legs, self.n_legs + 3)

    @property
    def dim(self) -> int:
        return self.n_legs + 3


@dataclass
class ObservationInputs:
    """What one tick's observation is made of (estimator + sensors + commands); see the
    module docstring for frames. Arrays are read, never kept."""

    c_ref: np.ndarray  # (4,) bool
    p_ref_world: np.ndarray  # (4, 3) m
    base_pos: np.ndarray  # (3,) m, world
    R_base: np.ndarray  # (3, 3) world <- base
    q: np.ndarray  # (n,) rad
    dq: np.ndarray  # (n,) rad/s
    tau: np.ndarray  # (n,) N m
    omega_world: np.ndarray  # (3,) rad/s
    v_world: np.ndarray  # (3,) m/s
    z: float  # m above ground
    contact: np.ndarray  # (4,) bool
    v_cmd: np.ndarray  # (3,) [vx, vy, wz] base-yaw frame
    p_ee_world: np.ndarray  # (3,) m
    v_ee_world: np.ndarray  # (3,) m/s


def build_observation(layout: ObservationLayout, x: ObservationInputs, out: np.ndarray) -> np.ndarray:
    """Fill ``out`` (layout.dim,) with o_LM from ``x``; returns ``out``."""
    R = x.R_base
    RT = R.T
    nf = layout.n_feet
    b = out[layout.beta_L]
    b[:nf] = x.c_ref
    rel = (x.p_ref_world - x.base_pos) @ R  # rows: R_Bᵀ (p - p_B)
    b[nf : 2 * nf] = rel[:, 0]
    b[2 * nf : 3 * nf] = rel[:, 1]
    b[3 * nf :] = rel[:, 2]
    out[layout.up] = R[2]  # α R_B: the world z axis in base coordinates (row 2 of R)
    out[layout.q] = x.q
    out[layout.omega] = RT @ x.omega_world
    out[layout.dq] = x.dq
    out[layout.v] = RT @ x.v_world
    out[layout.z] = x.z
    out[layout.tau] = x.tau
    out[layout.contact] = x.contact
    out[layout.v_cmd] = x.v_cmd
    out[layout.p_ee] = RT @ (x.p_ee_world - x.base_pos)
    out[layout.dp_ee] = RT @ (x.v_ee_world - x.v_world)
    return out
