"""The IK-WBC QP of thesis eq 3.1-3.5, solved with daqp.

    min_q̇ ½ q̇ᵀ(AᵀA + εI)q̇ - bᵀA q̇
    s.t.  equality rows (halt, eqs 3.3/3.12), inequality rows (CoM polygon, eq 3.7),
          bounds on actuated joints (velocity, eq 3.4, with the thesis' safety
          factor 2; position, eq 3.5, as a velocity bound over one tick).

Why daqp: a dense active-set solver with warm start that takes the Hessian
directly; OSQP/Clarabel through qpsolvers re-factor every call (2.7-4 ms per
tick measured here, past the 2 ms deadline). Why not placo: placo has no
damping-toward-previous task (eq 3.11) and no task gain K (eq 3.9); emulating K
by moving targets from Python cost ~200 µs/tick. See bench/wbc_tick.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

import daqp
import numpy as np

from lta_control.wbc.constraints import Constraint
from lta_control.wbc.errors import InfeasibleQPError
from lta_control.wbc.kinematics import KinematicModel
from lta_control.wbc.tasks import Task

_INF = 1e30
T = TypeVar("T", bound=Task)
K = TypeVar("K", bound=Constraint)


@dataclass(frozen=True)
class QpProblem:
    """``min ½ xᵀHx + fᵀx`` s.t. ``lower ≤ x ≤ upper`` on the first nv rows (bounds) and
    ``lower ≤ C x ≤ upper`` on the rest; ``sense`` 5 marks an equality row (daqp's code)."""

    H: np.ndarray
    f: np.ndarray
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    sense: np.ndarray


@dataclass
class JointLimits:
    """Actuated-joint limits in q̇ order (length nv - 6).

    lower, upper: position limits (rad); velocity: hardware velocity limit (rad/s).
    margin: distance (rad) kept from the position limits so PD overshoot in the
    simulation never crosses the hardware limit.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    velocity_safety_factor: float = 2.0
    margin: float = 0.03
    position_gain: float = 0.5  # fraction of the remaining range allowed per tick


class WholeBodyIK:
    """Tasks and constraints that can be added and removed every tick; one QP solve per tick."""

    def __init__(self, kin: KinematicModel, limits: JointLimits, dt: float, tikhonov: float = 1e-6) -> None:
        self.kin = kin
        self.limits = limits
        self.dt = float(dt)
        self.tikhonov = float(tikhonov)
        self.tasks: list[Task] = []
        self.constraints: list[Constraint] = []
        nv = kin.nv
        self._eps_I = self.tikhonov * np.eye(nv)
        self._lb = np.full(nv, -_INF)
        self._ub = np.full(nv, _INF)
        self._vmax = limits.velocity / limits.velocity_safety_factor
        self._neg_vmax = -self._vmax
        self._sense_cache: dict[tuple[int, ...], np.ndarray] = {}
        self._qlo = limits.lower + limits.margin
        self._qhi = limits.upper - limits.margin
        self.last_dq = np.zeros(nv)
        self.last_exitflag = 0
        self._locked = np.zeros(nv, dtype=bool)
        self._locked_any = False

    def lock(self, v_indices: np.ndarray | list[int]) -> None:
        """Freeze these q̇ entries at zero (base entries included); ``unlock_all`` undoes it."""
        self._locked[np.asarray(v_indices, dtype=int)] = True
        self._locked_any = bool(self._locked.any())

    def unlock_all(self) -> None:
        self._locked[:] = False
        self._locked_any = False

    # -- composition --------------------------------------------------------
    # Tasks and constraints are held by the objects themselves (typed handles: the caller
    # keeps what ``add_*`` returns), in insertion order: the order stacks the QP's rows.
    def add_task(self, task: T) -> T:
        """Add ``task`` (once; adding it again is a no-op) and return it."""
        if not any(t is task for t in self.tasks):
            self.tasks.append(task)
        return task

    def remove_task(self, task: Task) -> None:
        """Remove ``task`` if present."""
        self.tasks[:] = [t for t in self.tasks if t is not task]

    def has_task(self, task: Task | None) -> bool:
        return task is not None and any(t is task for t in self.tasks)

    def add_constraint(self, c: K) -> K:
        """Add ``c`` (once) and return it."""
        if not any(k is c for k in self.constraints):
            self.constraints.append(c)
        return c

    def replace_constraint(self, old: Constraint | None, new: K) -> K:
        """Put ``new`` where ``old`` is (its rows keep their place); append it if ``old`` is absent."""
        for i, k in enumerate(self.constraints):
            if k is old:
                self.constraints[i] = new
                return new
        return self.add_constraint(new)

    def remove_constraint(self, c: Constraint) -> None:
        """Remove ``c`` if present."""
        self.constraints[:] = [k for k in self.constraints if k is not c]

    def has_constraint(self, c: Constraint | None) -> bool:
        return c is not None and any(k is c for k in self.constraints)

    def clear(self) -> None:
        """Remove every task and constraint and unlock all DoFs."""
        self.tasks.clear()
        self.constraints.clear()
        self.unlock_all()

    # -- solve ----------------------------------------------------------------
    def joint_bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on actuated-joint velocities combining eqs 3.4 and 3.5."""
        lo, hi = np.empty(self._vmax.shape), np.empty(self._vmax.shape)
        self._joint_bounds_into(q, lo, hi)
        return lo, hi

    def _joint_bounds_into(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        qj = q[7:]
        k = self.limits.position_gain / self.dt
        np.subtract(self._qlo, qj, out=lo)
        lo *= k
        np.maximum(lo, self._neg_vmax, out=lo)
        # Outside the margin already (e.g. started there): allow motion back inside only.
        # (lo > 0 exactly when q is below the margin; clamping at 0 keeps lo ≤ 0 ≤ hi.)
        np.minimum(lo, 0.0, out=lo)
        np.subtract(self._qhi, qj, out=hi)
        hi *= k
        np.minimum(hi, self._vmax, out=hi)
        np.maximum(hi, 0.0, out=hi)

    def build_qp(self) -> QpProblem:
        """The QP at the configuration of the last ``kin.update`` (tasks, bounds, rows)."""
        kin = self.kin
        H = self._eps_I.copy()
        f = np.zeros(kin.nv)
        # Row tasks are stacked and multiplied once (one AᵀA beats one small product per
        # task by ~30 µs); structured (diagonal) tasks add to H directly.
        As, bs = [], []
        for t in self.tasks:
            if t.structured:
                t.accumulate(kin, H, f)
            else:
                A, b = t.rows(kin)
                As.append(A)
                bs.append(b)
        if As:
            A = np.concatenate(As)
            b = np.concatenate(bs)
            H += A.T @ A
            f -= A.T @ b
        self._joint_bounds_into(kin.q, self._lb[6:], self._ub[6:])
        self._lb[:6], self._ub[:6] = -_INF, _INF
        if self._locked_any:
            self._lb[self._locked] = 0.0
            self._ub[self._locked] = 0.0
        crow = [c.rows(kin, self.dt) for c in self.constraints]
        if crow:
            C = np.concatenate([r[0] for r in crow])
            bl = np.concatenate([self._lb] + [r[1] for r in crow])
            bu = np.concatenate([self._ub] + [r[2] for r in crow])
            # Row counts per constraint, negative for equalities: the structure changes
            # only when strategies add or remove constraints, so its sense vector is cached.
            key = tuple(
                -len(r[1]) if c.equality else len(r[1]) for c, r in zip(self.constraints, crow, strict=True)
            )
            sense = self._sense_cache.get(key)
            if sense is None:
                sense = np.zeros(bl.shape[0], dtype=np.int32)
                i = kin.nv
                for k in key:
                    if k < 0:
                        sense[i : i - k] = 5
                    i += abs(k)
                self._sense_cache[key] = sense
        else:
            C = np.zeros((0, kin.nv))
            bl, bu = self._lb, self._ub
            sense = np.zeros(kin.nv, dtype=np.int32)
        return QpProblem(H, f, C, bl, bu, sense)

    def solve_qp(self, qp: QpProblem) -> np.ndarray:
        """Solve ``qp`` with daqp; the constraints then advance with the solution.

        Raises:
            InfeasibleQPError: the problem has no solution or the result is not finite.
        """
        x, _, exitflag, _ = daqp.solve(qp.H, qp.f, qp.C, qp.upper, qp.lower, qp.sense)
        self.last_exitflag = int(exitflag)
        InfeasibleQPError.check(np.asarray(x), exitflag, [c.name for c in self.constraints])
        # daqp meets bounds to its primal tolerance (~1e-6): a fuzzed case came out 5e-7 rad/s
        # over a joint's velocity bound. Projecting onto the box makes the joint limits exact;
        # it moves the solution by at most that tolerance.
        x = np.asarray(x)  # daqp's own fresh array: clipped in place, no allocation per tick
        n = x.shape[0]
        np.maximum(x, qp.lower[:n], out=x)
        np.minimum(x, qp.upper[:n], out=x)
        self.last_dq = x
        for c in self.constraints:
            c.advance(self.kin, self.last_dq, self.dt)
        return self.last_dq

    def solve(self) -> np.ndarray:
        """Build and solve the QP at the configuration of the last ``kin.update``; q̇ (nv,).

        Raises:
            InfeasibleQPError: the problem has no solution or the result is not finite.
        """
        return self.solve_qp(self.build_qp())
