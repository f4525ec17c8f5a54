"""π_LM's network at run time: MLP 512-256-128 with LeakyReLU (§5.2.3), numpy only.

The shipped file (``.npz``) holds the layers, the observation normaliser (mean, std,
clip) and the action de-normalisation (``a = offset + scale · y``), so a policy carries
its own normalisation. Inference is plain matrix products in preallocated buffers: no
autograd graph exists at all (the training side, ``lta_control/training``, converts to
and from torch). Measured here: see bench/lta_m_tick.py.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lta_control.errors import LtaError

#: LeakyReLU negative slope (torch's default, which the training side uses).
LEAKY_SLOPE = 0.01
HIDDEN = (512, 256, 128)


class PolicyFileError(LtaError, ValueError):
    """A policy file that is missing, malformed or made for another layout (names the file)."""


@dataclass
class MlpPolicy:
    """Weights ``W_i`` (out, in) and biases of each layer; the last layer is linear."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    obs_mean: np.ndarray
    obs_std: np.ndarray
    act_offset: np.ndarray
    act_scale: np.ndarray
    obs_clip: float = 10.0
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.obs_std = np.maximum(self.obs_std, 1e-6)
        # The tick runs in float32 (the file's precision): half the memory traffic of the
        # 512x93 and 256x512 products (measured: ~2x faster per forward at batch 1). At
        # batch 1 numpy's per-call cost (~1 µs an operation) is half a forward, so the tick
        # makes as few calls as it can: each bias is a last column of its layer, multiplied
        # by a constant 1 kept at the end of the layer's input (LeakyReLU leaves 1 as 1),
        # and the action de-normalisation is folded into the last layer.
        f32 = np.float32
        last = len(self.weights) - 1
        self._Wa = []
        for i, (W, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            W, b = np.asarray(W, float), np.asarray(b, float)
            if i == last:
                W, b = W * self.act_scale[:, None], b * self.act_scale + self.act_offset
            self._Wa.append(np.ascontiguousarray(np.hstack([W, b[:, None]]), dtype=f32))
        self._inv_std = 1.0 / self.obs_std
        self._neg_mean_z = (-self.obs_mean * self._inv_std).astype(f32)
        n = self.obs_dim
        self._x_aug = np.ones(n + 1, dtype=f32)  # [z; 1]
        self._z = self._x_aug[:n]
        self._h_aug = [np.ones(W.shape[0] + 1, dtype=f32) for W in self.weights[:-1]]  # [h; 1]
        self._h = [h[:-1] for h in self._h_aug]
        self._t = [np.empty(W.shape[0] + 1, dtype=f32) for W in self.weights[:-1]]  # LeakyReLU scratch
        self._y = np.empty(self.act_dim, dtype=f32)
        self._hidden = list(zip(self._Wa[:-1], self._h, self._h_aug, self._t, strict=True))
        self._out = np.empty(self.act_dim)

    @property
    def obs_dim(self) -> int:
        return int(self.weights[0].shape[1])

    @property
    def act_dim(self) -> int:
        return int(self.weights[-1].shape[0])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """a_LM for one observation (obs_dim,); the returned array is reused next call."""
        z = self._z  # float32 view of [z; 1]: z = clip((obs - mean) / std, ±clip)
        np.multiply(obs, self._inv_std, out=z, casting="same_kind")
        z += self._neg_mean_z
        np.minimum(z, self.obs_clip, out=z)
        np.maximum(z, -self.obs_clip, out=z)
        x = self._x_aug
        for W, h, h_aug, t in self._hidden:
            np.dot(W, x, out=h)
            np.multiply(h_aug, LEAKY_SLOPE, out=t)
            np.maximum(h_aug, t, out=h_aug)  # LeakyReLU (the trailing 1 stays 1)
            x = h_aug
        np.dot(self._Wa[-1], x, out=self._y)
        out = self._out
        out[:] = self._y
        return out

    def act_batch(self, obs: np.ndarray) -> np.ndarray:
        """a_LM for (B, obs_dim) observations (allocates; for tests and evaluation)."""
        x = np.clip((obs - self.obs_mean) / self.obs_std, -self.obs_clip, self.obs_clip)
        for i, (W, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ W.T + b
            if i < len(self.weights) - 1:
                x = np.maximum(x, LEAKY_SLOPE * x)
        return self.act_offset + self.act_scale * x

    # -- files ----------------------------------------------------------------------------
    def save(self, path: Path) -> str:
        """Write the policy to ``path`` (.npz, layers stored as float32: half the size, and
        the training side is float32 anyway); returns its sha256."""
        arrays = {f"W{i}": W.astype(np.float32) for i, W in enumerate(self.weights)}
        arrays |= {f"b{i}": b.astype(np.float32) for i, b in enumerate(self.biases)}
        arrays |= {
            "obs_mean": self.obs_mean,
            "obs_std": self.obs_std,
            "act_offset": self.act_offset,
            "act_scale": self.act_scale,
            "obs_clip": np.array(self.obs_clip),
            "meta": np.array(json.dumps(self.meta, sort_keys=True)),
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)
        return file_sha256(path)

    @classmethod
    def load(cls, path: Path, obs_dim: int | None = None, act_dim: int | None = None) -> MlpPolicy:
        """Read a policy file; PolicyFileError naming the file and field when it is bad."""
        try:
            z = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise PolicyFileError(f"{path}: cannot read policy file ({exc})") from None
        n = sum(1 for k in z.files if k.startswith("W"))
        try:
            weights = [np.asarray(z[f"W{i}"], float) for i in range(n)]
            biases = [np.asarray(z[f"b{i}"], float) for i in range(n)]
            pol = cls(
                weights,
                biases,
                np.asarray(z["obs_mean"], float),
                np.asarray(z["obs_std"], float),
                np.asarray(z["act_offset"], float),
                np.asarray(z["act_scale"], float),
                float(z["obs_clip"]),
                json.loads(str(z["meta"])),
            )
        except KeyError as exc:
            raise PolicyFileError(f"{path}: missing field {exc}") from None
        if n == 0:
            raise PolicyFileError(f"{path}: no layers (W0...)")
        for i in range(1, n):
            if weights[i].shape[1] != weights[i - 1].shape[0]:
                raise PolicyFileError(f"{path}: W{i} shape {weights[i].shape} does not chain")
        if obs_dim is not None and pol.obs_dim != obs_dim:
            raise PolicyFileError(f"{path}: obs_dim {pol.obs_dim}, this robot's o_LM has {obs_dim}")
        if act_dim is not None and pol.act_dim != act_dim:
            raise PolicyFileError(f"{path}: act_dim {pol.act_dim}, this robot's a_LM has {act_dim}")
        return pol


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def random_policy(obs_dim: int, act_dim: int, seed: int = 0, hidden: tuple[int, ...] = HIDDEN) -> MlpPolicy:
    """An untrained policy (He-uniform layers, identity normalisation): for tests."""
    rng = np.random.default_rng(seed)
    dims = (obs_dim, *hidden, act_dim)
    Ws = [rng.uniform(-1, 1, (o, i)) * np.sqrt(6.0 / i) for i, o in itertools.pairwise(dims)]
    bs = [np.zeros(o) for o in dims[1:]]
    return MlpPolicy(Ws, bs, np.zeros(obs_dim), np.ones(obs_dim), np.zeros(act_dim), np.ones(act_dim))
