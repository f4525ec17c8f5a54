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
        # 512x93 and 256x512 products (measured: ~2x faster per forward at batch 1).
        self._W32 = [np.ascontiguousarray(W, dtype=np.float32) for W in self.weights]
        self._b32 = [np.asarray(b, dtype=np.float32) for b in self.biases]
        self._h = [np.empty(W.shape[0], dtype=np.float32) for W in self.weights]
        self._t = [np.empty(W.shape[0], dtype=np.float32) for W in self.weights]  # LeakyReLU scratch
        self._x = np.empty(self.obs_dim, dtype=np.float32)
        self._z = np.empty(self.obs_dim)  # the normalised observation, float64 as before the cast
        self._layers = list(zip(self._W32, self._b32, self._h, self._t, strict=True))
        self._out = np.empty(self.act_dim)

    @property
    def obs_dim(self) -> int:
        return int(self.weights[0].shape[1])

    @property
    def act_dim(self) -> int:
        return int(self.weights[-1].shape[0])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """a_LM for one observation (obs_dim,); the returned array is reused next call."""
        # Every step writes into a preallocated buffer (numpy's per-call cost, ~1 µs an
        # operation, is most of a forward at batch 1 besides the 256x512 product).
        z = self._z
        np.subtract(obs, self.obs_mean, out=z)
        np.divide(z, self.obs_std, out=z)
        np.minimum(z, self.obs_clip, out=z)
        np.maximum(z, -self.obs_clip, out=z)
        x = self._x
        x[:] = z
        layers = self._layers
        for W, b, h, t in layers[:-1]:
            np.matmul(W, x, out=h)
            h += b
            np.multiply(h, LEAKY_SLOPE, out=t)
            np.maximum(h, t, out=h)  # LeakyReLU
            x = h
        W, b, h, _ = layers[-1]
        np.matmul(W, x, out=h)
        h += b
        out = self._out
        np.multiply(self._h[-1], self.act_scale, out=out)
        out += self.act_offset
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
