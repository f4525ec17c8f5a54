"""What the Rerun telemetry logs once: the robot's bodies and the default blueprint.

The robot model comes from the backend's neutral :class:`~app.backends.base.SceneDescription`
(the MJCF's collision primitives, per body), logged as static shapes under
``world/robot/<body>``; the sink then moves each body with a ``Transform3D`` every logged
tick. Quaternions: the scene is w-x-y-z, Rerun takes x-y-z-w.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from app.backends.base import SceneDescription, ScenePrimitive

#: Entity paths the telemetry writes (tests check a saved recording holds them).
ROBOT = "world/robot"
EE_TARGET = "world/ee/target"
EE_MEASURED = "world/ee/measured"
COM = "world/com"
FEET = "world/feet"
SUPPORT = "world/support_polygon"
#: Foot contact forces as arrows up from the measured feet, 1 mm per newton.
CONTACTS = "world/contact_forces"
CONTACT_M_PER_N = 1e-3
HAND = "world/operator/right_hand"
STRATEGY_LOG = "log/strategy"
PLOTS = "plots"


def body_path(name: str) -> str:
    return f"{ROBOT}/{name or 'world'}"


def _xyzw(wxyz: tuple[float, float, float, float]) -> list[float]:
    w, x, y, z = wxyz
    return [x, y, z, w]


def _colors(prims: list[ScenePrimitive]) -> np.ndarray:
    return (np.array([p.rgba for p in prims]) * 255).astype(np.uint8)


def log_robot_model(rec: rr.RecordingStream, scene: SceneDescription, robot: str | None = None) -> None:
    """The robot model, static, under each body's entity (which its transforms move): the
    body's URDF visual meshes merged and decimated (``robots.body_meshes``, as the console
    draws them) where ``robot`` names a description whose meshes load, else its primitives
    grouped per body and shape (one archetype each)."""
    meshed: set[int] = set()
    if robot is not None:
        from robots.body_meshes import body_meshes

        meshes, _problems = body_meshes(robot, list(scene.body_names), max_faces=1500)
        for b, m in meshes.items():
            rec.log(
                f"{body_path(scene.body_names[b])}/mesh",
                rr.Mesh3D(vertex_positions=m.vertices, triangle_indices=m.faces, albedo_factor=(*m.rgb, 255)),
                static=True,
            )
            meshed.add(b)
    groups: dict[tuple[int, str], list[ScenePrimitive]] = defaultdict(list)
    for p in scene.primitives:
        if p.body not in meshed:
            groups[(p.body, p.shape)].append(p)
    for (body, shape), prims in groups.items():
        path = f"{body_path(scene.body_names[body])}/{shape}"
        pos = np.array([p.pos for p in prims])
        quat = [_xyzw(p.quat_wxyz) for p in prims]
        colors = _colors(prims)
        if shape == "box":
            arch = rr.Boxes3D(
                half_sizes=[p.size for p in prims], centers=pos, quaternions=quat, colors=colors
            )
        elif shape in ("sphere", "ellipsoid"):
            half = [(p.size[0],) * 3 if shape == "sphere" else p.size for p in prims]
            arch = rr.Ellipsoids3D(
                half_sizes=half, centers=pos, quaternions=quat, colors=colors, fill_mode="solid"
            )
        elif shape == "capsule":
            # Rerun's capsule runs from its origin along +z; MuJoCo's is centred.
            rot = Rotation.from_quat(quat)
            half = np.array([p.size[1] for p in prims])
            start = pos - rot.apply(np.c_[np.zeros((len(prims), 2)), half])
            arch = rr.Capsules3D(
                lengths=2 * half,
                radii=[p.size[0] for p in prims],
                translations=start,
                quaternions=quat,
                colors=colors,
                fill_mode="solid",
            )
        else:  # cylinder
            arch = rr.Cylinders3D(
                lengths=[2 * p.size[1] for p in prims],
                radii=[p.size[0] for p in prims],
                centers=pos,
                quaternions=quat,
                colors=colors,
                fill_mode="solid",
            )
        rec.log(path, arch, static=True)


def blueprint() -> rrb.Blueprint:
    """3-D view beside time series of errors and timings and the strategy log."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="robot"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin=f"{PLOTS}/errors", name="tracking errors"),
                rrb.TimeSeriesView(origin=f"{PLOTS}/timing", name="tick and QP time"),
                rrb.TimeSeriesView(origin=f"{PLOTS}/teleop", name="strategy and hand codes"),
                rrb.TextLogView(origin="log", name="strategy"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )
