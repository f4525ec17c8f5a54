"""π_LM in torch for training: the MLP 512-256-128 LeakyReLU and its conversions to and
from the shipped numpy policy (``lta_control.policies.mlp_policy``).

The network maps *normalised* observations to *normalised* actions; the normaliser
(mean, std, clip) and the action de-normalisation (offset, scale) stay fixed numpy arrays
beside it, so the shipped file has them and training never moves them.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from lta_control.policies.mlp_policy import HIDDEN, LEAKY_SLOPE, MlpPolicy


def make_mlp(obs_dim: int, act_dim: int, hidden: tuple[int, ...] = HIDDEN) -> nn.Sequential:
    layers: list[nn.Module] = []
    d = obs_dim
    for h in hidden:
        layers += [nn.Linear(d, h), nn.LeakyReLU(LEAKY_SLOPE)]
        d = h
    layers.append(nn.Linear(d, act_dim))
    return nn.Sequential(*layers)


def linear_layers(net: nn.Module) -> list[nn.Linear]:
    return [m for m in net.modules() if isinstance(m, nn.Linear)]


def to_numpy_policy(net: nn.Module, template: MlpPolicy, meta: dict | None = None) -> MlpPolicy:
    """The numpy policy with ``net``'s layers and ``template``'s normalisation."""
    lin = linear_layers(net)
    return MlpPolicy(
        [m.weight.detach().cpu().double().numpy().copy() for m in lin],
        [m.bias.detach().cpu().double().numpy().copy() for m in lin],
        template.obs_mean.copy(),
        template.obs_std.copy(),
        template.act_offset.copy(),
        template.act_scale.copy(),
        template.obs_clip,
        dict(meta or template.meta),
    )


def load_into(net: nn.Module, pol: MlpPolicy) -> None:
    """Copy a numpy policy's layers into ``net`` (same shapes)."""
    lin = linear_layers(net)
    if len(lin) != len(pol.weights):
        raise ValueError(f"layer count {len(lin)} != policy's {len(pol.weights)}")
    with torch.no_grad():
        for m, W, b in zip(lin, pol.weights, pol.biases, strict=True):
            m.weight.copy_(torch.as_tensor(W, dtype=m.weight.dtype))
            m.bias.copy_(torch.as_tensor(b, dtype=m.bias.dtype))


def normalise_obs(pol: MlpPolicy, obs: np.ndarray) -> np.ndarray:
    return np.clip((obs - pol.obs_mean) / pol.obs_std, -pol.obs_clip, pol.obs_clip)
