"""The console's robot meshes: URDF visuals per MuJoCo body, decimated, cached, with fallbacks."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

import robots.body_meshes as rm
from robots import registry
from robots.visuals import visual_meshes


def _bodies(robot: str) -> list[str]:
    m = mujoco.MjModel.from_xml_string(registry.get(robot).mjcf_xml)
    return [m.body(i).name for i in range(m.nbody)]


@pytest.mark.parametrize("robot", registry.names())
def test_every_visual_mesh_belongs_to_a_simulated_body(robot: str) -> None:
    vis = visual_meshes(robot)
    bodies = set(_bodies(robot))
    assert len(vis) >= 20
    assert all(v.link in bodies for v in vis)
    assert all(v.path.is_file() for v in vis)


def test_b1_meshes_are_decimated_cached_and_keep_their_size(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(rm, "_CACHE", tmp_path)
    names = _bodies("b1_z1")
    built, problems = rm.body_meshes("b1_z1", names, max_faces=1500)
    assert problems == []
    assert len(built) == 22  # every link with a visual: trunk, 12 leg links, Z1 links, gripper
    trunk = built[names.index("trunk")]
    # the B1 trunk is ~0.97 m long: decimation (250 k -> ~10 k faces) must keep the shape
    assert np.ptp(trunk.vertices[:, 0]) == pytest.approx(0.974, abs=0.02)
    assert len(trunk.faces) < 20_000
    assert sum(len(b.faces) for b in built.values()) < 150_000  # from ~1 M in the .dae files
    assert list(tmp_path.glob("b1_z1-*.npz"))
    cached, _ = rm.body_meshes("b1_z1", names, max_faces=1500)
    assert cached.keys() == built.keys()
    assert all(np.array_equal(cached[b].faces, built[b].faces) for b in built)


def test_a_mesh_that_does_not_load_leaves_its_body_to_the_primitives(tmp_path, monkeypatch) -> None:
    bad = tmp_path / "broken.dae"
    bad.write_text("<COLLADA>not a mesh</COLLADA>")
    vis = visual_meshes("go2_z1")
    broken = tuple(dataclasses.replace(v, path=bad) if i == 0 else v for i, v in enumerate(vis))
    monkeypatch.setattr(rm, "visual_meshes", lambda robot: broken)
    monkeypatch.setattr(rm, "_CACHE", tmp_path / "cache")
    names = _bodies("go2_z1")
    built, problems = rm.body_meshes("go2_z1", names)
    assert any("broken.dae" in p for p in problems)
    assert names.index(vis[0].link) not in built  # drawn from primitives instead
    assert len(built) >= len({v.link for v in vis}) - 1
