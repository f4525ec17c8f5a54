"""The training environment's reward reads this tick's state (app/lta_m_env.py)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from app.lta_m_env import EnvConfig, _One
from app.lta_m_evaluate import SHIPPED
from lta_control.policies.mlp_policy import MlpPolicy
from robots.description import FOOT_ORDER


def test_foot_term_uses_the_feet_of_this_tick() -> None:
    """r_f = |c_err| + Σ‖p_i − p_i^ref‖² with p_i the feet on the estimated base *now*: the
    shipped policy walks 1.6 s and at every 100th tick the term equals that sum recomputed
    from a fresh forward kinematics of the same configuration."""
    pol = MlpPolicy.load(SHIPPED)
    env = _One(EnvConfig(), pol, seed=0)
    o = env.reset()
    q_est = pin.neutral(env.ctl.kin.model)
    data = env.ctl.kin.model.createData()
    checked = 0
    for k in range(800):
        ctl = env.ctl
        qm = ctl._qm.copy()  # what observe placed: measured joints on the estimated base
        p_ref, c_ref = ctl.reference.p_ref.copy(), np.asarray(ctl.reference.c_ref, bool).copy()
        contact = np.asarray(env.sensors.contact, bool).copy()  # the tick the reward scores
        o, _, fell, _, terms = env.step(pol.act(o).copy())
        assert not fell
        if k % 100 == 99:
            q_est[:] = qm
            pin.framesForwardKinematics(ctl.kin.model, data, q_est)
            feet = np.array([data.oMf[ctl.frames.feet[i]].translation for i in FOOT_ORDER])
            expect = np.count_nonzero(contact != c_ref) + float(np.sum(np.square(feet - p_ref)))
            assert abs(terms["f"] - expect) < 1e-9
            checked += 1
    assert checked == 8
