"""PPO (rsl_rl) on the real LTA-M environment, smoke-sized: finite losses, and the
exported numpy policy gives the trained actor's actions."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from app.learning.train import TrainConfig, export_checkpoint, train
from lta_control.policies.mlp_policy import MlpPolicy, file_sha256, random_policy


def test_ppo_smoke_losses_finite_and_export_matches(tmp_path: Path, monkeypatch) -> None:
    shell = random_policy(93, 15, seed=3)
    shell.obs_std[:] = 10.0  # the untrained layers see small inputs
    shell.act_scale[:] = 0.05
    from app.backends.mujoco_sim import MujocoSim  # noqa: F401  (the env builds real MuJoCo sims)
    from lta_control.policies.lta_m_controller import LtaMController
    from robots import registry

    ctl = LtaMController(registry.get("b1_z1"), None)
    shell.act_offset[:12] = ctl.q_home[ctl.frames.iq[ctl.leg_joints]]  # stand-still targets
    path = tmp_path / "init.npz"
    shell.save(path)
    s = train(TrainConfig(out=tmp_path / "run", init=str(path), iterations=1, envs=2, steps_per_env=8))
    assert s["losses"], "no PPO update ran"
    for row in s["losses"]:
        assert all(math.isfinite(v) for v in row.values()), row
    assert (tmp_path / "run" / "policy.pt").is_file()
    assert list((tmp_path / "run").glob("events.out.tfevents.*"))
    assert list((tmp_path / "run").glob("model_*.pt"))
    exported = MlpPolicy.load(tmp_path / "run" / "policy.npz", obs_dim=93, act_dim=15)
    runner, env = s["runner"], s["env"]
    obs_td = env.get_observations()
    with torch.inference_mode():
        y = runner.alg.get_policy()(obs_td).double().numpy()
    a_torch = shell.act_offset + shell.act_scale * y
    for i in range(env.num_envs):
        np.testing.assert_allclose(exported.act(env._obs[i]), a_torch[i], atol=1e-4)
    jit = torch.jit.load(str(tmp_path / "run" / "policy.pt"))
    with torch.inference_mode():
        yj = jit(obs_td["policy"]).double().numpy()
    np.testing.assert_allclose(yj, y, atol=1e-5)
    # --export: the last checkpoint's actor is the exported policy, layer for layer
    last = max((tmp_path / "run").glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    out, sha = export_checkpoint(last)
    assert out.name == f"policy_{last.stem.split('_')[1]}.npz" and len(sha) == 64
    from_ckpt = MlpPolicy.load(out, obs_dim=93, act_dim=15)
    for a, b in zip(from_ckpt.weights + from_ckpt.biases, exported.weights + exported.biases, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(from_ckpt.act_scale, shell.act_scale)  # the run's normaliser
    (tmp_path / "run" / "init_policy.npz").unlink()
    with pytest.raises(FileNotFoundError, match=r"init_policy\.npz"):
        export_checkpoint(last)


def test_train_export_is_the_cli_of_export_checkpoint(tmp_path: Path, capsys) -> None:
    """``lta-console train export RUN/model_N.pt``: the file it names and its sha256; a run
    without its start policy is refused by name (no traceback), a missing file at parse."""
    import json

    from app.cli import main
    from lta_control.training.torch_policy import make_mlp

    shell = random_policy(93, 15, seed=6)
    run = tmp_path / "run"
    run.mkdir()
    shell.save(run / "init_policy.npz")
    net = make_mlp(shell.obs_dim, shell.act_dim)
    torch.save({"actor_state_dict": {f"mlp.{k}": v for k, v in net.state_dict().items()}, "iter": 7},
               run / "model_7.pt")  # fmt: skip
    assert main(["train", "export", str(run / "model_7.pt")]) == 0
    said = json.loads(capsys.readouterr().out)
    assert said == {"policy": str(run / "policy_7.npz"), "sha256": file_sha256(run / "policy_7.npz")}
    (run / "init_policy.npz").unlink()
    assert main(["train", "export", str(run / "model_7.pt")]) == 2
    err = capsys.readouterr().err
    assert "init_policy.npz" in err and "Traceback" not in err
    assert main(["train", "export", str(run / "model_8.pt")]) == 2
    assert "RUN/model_N.pt" in capsys.readouterr().err


def test_critic_warmup_leaves_the_actor_as_loaded(tmp_path: Path) -> None:
    """``critic_warmup`` updates fit the critic alone: after them the actor's layers are the
    warm start's exactly, the critic got gradients, and the learning rate is the initial one
    (the adaptive schedule sees KL = 0 meanwhile and would have raised it)."""
    shell = random_policy(93, 15, seed=4)
    shell.obs_std[:] = 10.0
    shell.act_scale[:] = 0.05
    path = tmp_path / "init.npz"
    shell.save(path)
    cfg = TrainConfig(
        out=tmp_path / "run",
        init=str(path),
        iterations=2,
        envs=2,
        steps_per_env=4,
        critic_warmup=2,
        reward=(("sigma_z", 0.05), ("sigma_p", 0.3)),
        init_std=0.1,
        min_std=0.05,
    )
    s = train(cfg)
    w = s["env"].cfg.weights  # --reward reaches the environment and the policy's metadata
    assert (w.sigma_z, w.sigma_p, w.sigma_up) == (0.05, 0.3, None)
    assert [row["actor_frozen"] for row in s["losses"]] == [1.0, 1.0]
    alg = s["runner"].alg
    exported = MlpPolicy.load(tmp_path / "run" / "policy.npz", obs_dim=93, act_dim=15)
    assert exported.meta["ppo"]["reward"]["sigma_z"] == 0.05
    assert exported.meta["ppo"]["std"] == {"init": 0.1, "min": 0.05}  # --init-std / --min-std
    dist = s["runner"].alg.actor.distribution
    assert dist.std_range[0] == 0.05
    assert float(dist.std_param.detach().mean()) == pytest.approx(0.1)  # the actor was frozen
    for W, W0 in zip(exported.weights, shell.weights, strict=True):
        np.testing.assert_array_equal(W.astype(np.float32), W0.astype(np.float32))
    assert alg.learning_rate == 1e-4  # the fine-tune rate (ppo_config)
    assert any(p.grad is not None for p in alg.critic.parameters())
    assert all(p.requires_grad for p in alg.actor.parameters())


@pytest.mark.parametrize(
    "item, says",
    [
        ("sigma_z", "NAME=VALUE"),
        ("w_fly=1", "unknown weight 'w_fly'"),
        ("literal_psi=1", "unknown weight"),
        ("sigma_p=wide", "not a number"),
        ("sigma_z=0", "sigma_z must be > 0"),
    ],
)
def test_a_bad_reward_flag_is_refused_by_name(item: str, says: str, capsys) -> None:
    from app.cli import main

    assert main(["train", "ppo", "--reward", item, "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert says in err and f"--reward {item!r}" in err, err


@pytest.mark.parametrize(
    "argv, says",
    [
        (["--min-std", "0"], "--min-std 0: an action std"),
        (["--init-std", "0.1", "--min-std", "0.2"], "min_std <= init_std"),
        (["--init-std", "3"], "--init-std 3: an action std"),
    ],
)
def test_a_bad_policy_std_is_refused(argv: list[str], says: str, capsys) -> None:
    from app.cli import main

    assert main(["train", "ppo", *argv, "--out", "unused"]) == 2
    assert says in capsys.readouterr().err
