"""Rough terrain for the Table 6.1 experiments: fractal noise as a MuJoCo height field.

Fractal (fBm) value noise: 4 octaves, base wavelength 2 m, persistence 0.5, on a 0.05 m
grid over 24 m × 8 m; heights scaled to [0, h_max] with h_max = 54 % of the robot's
nominal base height (§6.3.1). The start (a 1 m disc about the origin) is blended to a
plateau placed at z = 0, so the robot starts on level ground where the flat floor was.
Seeded: one seed, one terrain.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from app.backends.mujoco_sim import MujocoSim
from robots.description import RobotDescription

_FLOOR = '<geom name="floor" size="0 0 0.05" type="plane" />'


def fractal_heights(
    seed: int,
    nx: int,
    ny: int,
    cell: float,
    octaves: int = 4,
    wavelength: float = 2.0,
    persistence: float = 0.5,
) -> np.ndarray:
    """(ny, nx) fBm value noise in [0, 1] (bilinear value noise per octave)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((ny, nx))
    amp, lam, total = 1.0, wavelength, 0.0
    ys, xs = np.arange(ny) * cell, np.arange(nx) * cell
    for _ in range(octaves):
        gx, gy = int(xs[-1] / lam) + 2, int(ys[-1] / lam) + 2
        g = rng.uniform(0, 1, (gy, gx))
        fx, fy = xs / lam, ys / lam
        ix, iy = fx.astype(int), fy.astype(int)
        tx, ty = fx - ix, fy - iy
        a = g[np.ix_(iy, ix)] * (1 - tx)[None, :] + g[np.ix_(iy, ix + 1)] * tx[None, :]
        b = g[np.ix_(iy + 1, ix)] * (1 - tx)[None, :] + g[np.ix_(iy + 1, ix + 1)] * tx[None, :]
        out += amp * (a * (1 - ty)[:, None] + b * ty[:, None])
        total += amp
        amp *= persistence
        lam /= 2.0
    out /= total
    return (out - out.min()) / max(out.max() - out.min(), 1e-9)


def rough_sim_factory(
    seed: int, ratio: float = 0.54, size: tuple[float, float] = (24.0, 8.0), cell: float = 0.05
) -> Callable[[RobotDescription, np.ndarray], MujocoSim]:
    """A MujocoSim factory whose floor is the seeded fractal terrain (see module docstring)."""

    def make(desc: RobotDescription, q0: np.ndarray) -> MujocoSim:
        h_max = ratio * desc.home_base_height
        nx, ny = int(size[0] / cell) + 1, int(size[1] / cell) + 1
        h = fractal_heights(seed, nx, ny, cell)
        x = np.linspace(-size[0] / 2, size[0] / 2, nx)
        y = np.linspace(-size[1] / 2, size[1] / 2, ny)
        # the robot starts at x = 0 and walks +x: centre the field 10 m ahead of it
        X, Y = np.meshgrid(x + 10.0, y)
        r = np.hypot(X, Y)
        plateau = float(np.median(h))
        w = np.clip((r - 0.6) / 0.6, 0.0, 1.0)
        h = plateau + w * (h - plateau)
        field = (
            f'<hfield name="terrain" nrow="{ny}" ncol="{nx}" '
            f'size="{size[0] / 2} {size[1] / 2} {h_max} 0.1" />'
        )
        geom = f'<geom name="floor" type="hfield" hfield="terrain" pos="10 0 {-plateau * h_max}" />'
        xml = desc.mjcf_xml
        if _FLOOR not in xml:
            raise ValueError(f"{desc.name}: MJCF has no flat floor geom to replace with terrain")
        xml = xml.replace(_FLOOR, geom)
        xml = xml.replace("<worldbody>", f"<asset>{field}</asset>\n  <worldbody>", 1)
        sim = MujocoSim(dataclasses.replace(desc, mjcf_xml=xml), q0)
        sim.model.hfield_data[:] = h.ravel()
        sim.set_state(q0)
        return sim

    return make
