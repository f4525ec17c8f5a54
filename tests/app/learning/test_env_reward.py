"""The training environment's reward reads this tick's state (app/learning/env.py)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import torch

from app.learning.env import EnvConfig, _One
from app.learning.evaluate import SHIPPED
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


def test_one_env_step_is_five_ticks_with_the_action_held() -> None:
    """The vectorised env trains at 100 Hz (§6.2.3): one step holds the action for
    ``decimation`` 500 Hz ticks and its reward is dt · Σ r_LM over them. A twin
    environment stepped tick by tick with the same seed gives the same reward and state."""
    pol = MlpPolicy.load(SHIPPED)
    from app.learning.env import LtaMVecEnv

    cfg = EnvConfig(num_envs=1, seed=2)
    venv = LtaMVecEnv(cfg, pol)
    twin = _One(cfg, pol, seed=cfg.seed * 100_003)
    o = twin.reset()
    np.testing.assert_array_equal(o, venv._obs[0])
    y = np.zeros((1, venv.num_actions))
    a = pol.act_offset + pol.act_scale * y[0]
    for _ in range(3):
        _, rew, done, _ = venv.step(torch.as_tensor(y, dtype=torch.float32))
        expect = 0.0
        for _ in range(cfg.decimation):
            o, r, fell, _, _ = twin.step(a.copy())
            expect += cfg.dt * r
        assert not fell and not bool(done[0])
        assert abs(float(rew[0]) - expect) < 1e-5 * max(1.0, abs(expect))
        np.testing.assert_allclose(venv._obs[0], o, rtol=0, atol=1e-12)
    assert venv.envs[0].k == 3 * cfg.decimation
    assert venv.max_episode_length == round(cfg.episode_s / cfg.dt / cfg.decimation)


def test_table61_share_runs_the_benchmark_schedule() -> None:
    """``table61_share = 1``: the episode follows ``lta_m_evaluate.experiment`` (the U_cmd
    and the p_cmd offset of that time); the default (0) never does."""
    from app.learning.evaluate import P_AMP_THESIS, experiment

    pol = MlpPolicy.load(SHIPPED)
    env = _One(EnvConfig(table61_share=1.0), pol, seed=4)
    o = env.reset()
    assert env.table61 is not None
    names = {n: experiment(n, P_AMP_THESIS) for n in ("constant", "sinusoidal")}
    for _ in range(700):  # 1.4 s: past the 1 s stand into the first gait
        o, _, fell, _, _ = env.step(pol.act(o).copy())
        assert not fell
    matches = []
    for fn in names.values():
        cmd, dp = fn(env.t)
        matches.append(
            (cmd.vx, cmd.wz, cmd.gait) == (env.cmd.vx, env.cmd.wz, env.cmd.gait)
            and np.allclose(env.ctl.p_cmd, env.p_nom + dp, atol=1e-12)
        )
    assert sum(matches) == 1 and env.cmd.vx > 0.0
    plain = _One(EnvConfig(), pol, seed=4)
    for _ in range(3):
        plain.reset()
        assert plain.table61 is None


def test_rough_share_walks_unseen_fractal_terrain() -> None:
    """``rough_share = 1``: the episode's floor is a fractal height field from a seed
    outside evaluation's range, with the episode's friction; the policy stands and steps
    on it; the default (0) keeps the flat floor."""
    import mujoco

    from app.learning.env import ROUGH_SEED_BASE

    pol = MlpPolicy.load(SHIPPED)
    env = _One(EnvConfig(rough_share=1.0), pol, seed=5)
    o = env.reset()
    assert env.terrain_seed is not None and env.terrain_seed >= ROUGH_SEED_BASE
    m = env.sim.model
    hf = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_HFIELD]
    assert len(hf) == 1
    assert m.geom_friction[hf[0], 0] == pytest.approx(env.dr.friction)
    h = m.hfield_data
    assert float(h.max() - h.min()) > 0.5  # normalised heights: a real relief, not a plane
    seeds = {env.terrain_seed}
    for _ in range(200):
        o, _, fell, _, _ = env.step(pol.act(o).copy())
        assert not fell
    env.reset()
    seeds.add(env.terrain_seed)
    assert len(seeds) == 2  # a terrain of its own per episode
    plain = _One(EnvConfig(), pol, seed=5)
    for _ in range(3):
        plain.reset()
        assert plain.terrain_seed is None
        types = plain.sim.model.geom_type
        assert mujoco.mjtGeom.mjGEOM_HFIELD not in set(types.tolist())


def test_the_height_term_reads_the_legs_not_the_ground_under_them() -> None:
    """r_stab's height is the base above its feet' mean: lifting the whole robot (the same
    stance on higher ground) leaves it; bending the knees lowers it."""
    env = _One(EnvConfig(), MlpPolicy.load(SHIPPED), seed=0)
    f = env.ctl.frames
    q = f.home_q()
    assert env._height_above_feet(q) == pytest.approx(env.z_nom)
    up = q.copy()
    up[2] += 0.3
    assert env._height_above_feet(up) == pytest.approx(env.z_nom)
    bent = q.copy()
    legs = env.ctl.leg_joints
    bent[f.iq[legs[1::3]]] += 0.2  # thighs
    bent[f.iq[legs[2::3]]] -= 0.4  # calves (more flexed)
    assert env._height_above_feet(bent) < env.z_nom - 0.02
