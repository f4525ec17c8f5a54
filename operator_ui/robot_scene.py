"""The robot in the console's 3-D scene: one mesh per body, moved by the snapshots.

Bodies are drawn from the URDF's visual meshes where they load (merged per body,
decimated: ``robots.body_meshes``), else from the backend's primitives merged per body; the
browser then gets ~25 pose updates per redraw instead of one per primitive. Markers: the
EE target, CoM, centre of pressure, support polygon and halted feet.
"""

from __future__ import annotations

import numpy as np
import trimesh
import viser

from app.backends.base import SceneDescription, ScenePrimitive
from app.serve.snapshot import Snapshot
from robots.body_meshes import body_meshes

_NO_SHADOW = {"cast_shadow": False, "receive_shadow": False}


def _primitive(p: ScenePrimitive) -> trimesh.Trimesh | None:
    """Mesh of a scene primitive in its own frame (None: an unsupported shape)."""
    size = np.asarray(p.size, dtype=float)
    if p.shape == "box":
        return trimesh.creation.box(extents=2 * size)
    if p.shape == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=float(size[0]))
    if p.shape == "capsule":
        return trimesh.creation.capsule(height=2 * float(size[1]), radius=float(size[0]), count=[12, 12])
    if p.shape == "cylinder":
        return trimesh.creation.cylinder(radius=float(size[0]), height=2 * float(size[1]), sections=16)
    if p.shape == "ellipsoid":
        m = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        m.apply_scale(size)
        return m
    return None


class RobotScene:
    """Scene nodes for one robot under ``/robot`` and its markers; :meth:`draw` a snapshot
    (call inside ``server.atomic()``)."""

    def __init__(self, s: viser.SceneApi, robot: str, scene: SceneDescription) -> None:
        # One mesh per body, in the body frame: the URDF's visual meshes where they
        # load (merged, decimated: robots.body_meshes), else the body's primitive geoms merged.
        # The browser then gets ~25 pose updates per redraw instead of one per geom.
        try:
            meshes, problems = body_meshes(robot, list(scene.body_names))
        except Exception as exc:  # never let drawing stop the console: primitives instead
            meshes, problems = {}, [f"robot meshes: {type(exc).__name__}: {exc}"]
        for msg in problems:
            print(f"lta-console: mesh skipped, drawn from primitives: {msg}", flush=True)
        self.mesh_bodies = len(meshes)
        parts: dict[int, list[trimesh.Trimesh]] = {}
        colours: dict[int, tuple[int, int, int]] = {}
        for prim in scene.primitives:
            b = prim.body
            if b in meshes:
                continue
            mesh = _primitive(prim)
            if mesh is None:
                continue
            T = np.eye(4)
            T[:3, :3] = trimesh.transformations.quaternion_matrix(prim.quat_wxyz)[:3, :3]
            T[:3, 3] = prim.pos
            mesh.apply_transform(T)
            parts.setdefault(b, []).append(mesh)
            colours.setdefault(b, tuple(int(255 * c) for c in prim.rgba[:3]))
        self._bodies: list[tuple[int, viser.SceneNodeHandle]] = []
        for b, bm in meshes.items():
            h = s.add_mesh_simple(f"/robot/b{b}", bm.vertices, bm.faces, color=bm.rgb, **_NO_SHADOW)
            self._bodies.append((b, h))
        for b, prims in parts.items():
            merged = trimesh.util.concatenate(prims)
            h = s.add_mesh_simple(
                f"/robot/b{b}", merged.vertices, merged.faces, color=colours[b], **_NO_SHADOW
            )
            self._bodies.append((b, h))
        self.ee_target = s.add_frame("/targets/ee", axes_length=0.12, axes_radius=0.006, visible=False)
        self.com_marker = s.add_icosphere("/com", radius=0.025, color=(220, 38, 38))
        self.cop_marker = s.add_box(
            "/cop", dimensions=(0.04, 0.04, 0.004), color=(37, 99, 235), visible=False
        )
        self.polygon = s.add_line_segments(
            "/support", np.zeros((1, 2, 3)), (250, 204, 21), thickness=0.01, visible=False
        )
        self.halt_markers = {
            k: s.add_icosphere(f"/halts/{k}", radius=0.035, color=(239, 68, 68), opacity=0.4, visible=False)
            for k in ("FL", "FR", "RL", "RR")
        }

    def draw(self, snap: Snapshot) -> None:
        for b, h in self._bodies:
            h.position = tuple(snap.body_pos[b])
            h.wxyz = tuple(snap.body_quat_wxyz[b])
        if snap.ee_target is not None:
            self.ee_target.position = tuple(snap.ee_target)
            self.ee_target.visible = True
        else:
            self.ee_target.visible = False
        self.com_marker.position = (float(snap.com[0]), float(snap.com[1]), 0.005)
        self.cop_marker.visible = snap.cop is not None
        if snap.cop is not None:
            self.cop_marker.position = (float(snap.cop[0]), float(snap.cop[1]), 0.003)
        pts = [snap.feet[k] for k in snap.stance if k in snap.feet]
        if len(pts) >= 3:
            seg = np.array([[pts[i], pts[(i + 1) % len(pts)]] for i in range(len(pts))])
            seg[:, :, 2] = 0.005
            self.polygon.points = seg
            self.polygon.visible = True
        for k, h in self.halt_markers.items():
            h.visible = k in snap.stance and k in snap.feet
            if h.visible:
                h.position = tuple(snap.feet[k])
