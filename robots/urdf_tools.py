"""Generic URDF clean-up for pinocchio and MuJoCo (no robot-specific code here).

:class:`Urdf` wraps an ``xml.etree`` tree and applies the repairs every model
needs. Each repair appends a line to :attr:`Urdf.log` so the processing of a
robot can be reviewed.

Repairs:

* **dummy root** (:meth:`remove_dummy_root`): a massless root link without
  collision geometry, fixed to exactly one child (``base`` → ``trunk`` in
  b1-z1, ``world`` → ``link00`` in z1), is removed so the real body becomes the
  root. Pinocchio's free-flyer body and MuJoCo's free-joint body are then the
  same body.
* **massless parent** (:meth:`absorb_inertial_leaves`): a massless link whose
  inertia lives in a fixed, geometry-free leaf child (ANYmal ``base`` /
  ``base_inertia``) receives that inertia and the child is removed.
* **name collisions** (:meth:`fix_name_collisions`): a joint named like a link
  (``gripperStator`` in z1) is renamed ``<name>_joint``; pinocchio would
  otherwise have two frames with one name.
* **inertias** (:meth:`repair_inertias`): a zero mass inertial is removed (legal
  only for fixed links); a non positive-definite tensor or one violating the
  triangle inequality is replaced by the nearest valid principal moments.
* **meshes** (:meth:`drop_mesh_visuals`, :meth:`mesh_collisions_to_primitives`):
  visual meshes are dropped; a collision STL becomes its axis-aligned bounding
  box in the mesh frame; a collision mesh MuJoCo cannot read (``.dae``) becomes
  the solid box with the link's mass and principal inertia (``a² = 6 (I₂ + I₃ -
  I₁) / m`` etc.), centred at the centre of mass along the principal axes. Hollow
  links give boxes smaller than the shell, which is fine for floor contacts.
* **limits** (:meth:`normalise_limits`): ``continuous`` joints, revolute joints
  without ``lower``/``upper`` and ranges wider than one turn become revolute
  ±π (a teleoperated joint never needs more than one turn).
"""

from __future__ import annotations

import copy
import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from robots.errors import RobotDataError
from robots.package_data import resolve_uri
from robots.urdf_geometry import (  # the helpers are re-exported from here
    _floats,
    _fmt,
    _read_inertia,
    _write_inertia,
    equivalent_box,
    inertia_is_valid,
    load_stl_vertices,
    matrix_to_rpy,
    read_origin,
    rpy_to_matrix,
    write_origin,
)
from robots.urdf_tree import UrdfJoint, UrdfTree  # UrdfJoint re-exported

#: Links lighter than this (kg) count as massless (URDF placeholders use 1e-6).
MASSLESS_KG = 1e-4


class Urdf(UrdfTree):
    """A mutable URDF tree with the repairs listed in the module docstring."""

    # ---------------------------------------------------------------- repairs

    def strip_tags(self, tags: Iterable[str] = ("transmission", "gazebo", "mujoco")) -> None:
        for tag in tags:
            for e in self.root.findall(tag):
                self.root.remove(e)

    def drop_mesh_visuals(self) -> None:
        n = 0
        for link in self.root.findall("link"):
            for v in link.findall("visual"):
                if v.find("geometry/mesh") is not None:
                    link.remove(v)
                    n += 1
        used = {m.get("name") for v in self.root.iter("visual") for m in v.findall("material")}
        for m in self.root.findall("material"):  # top-level definitions no visual refers to
            if m.get("name") not in used:
                self.root.remove(m)
        if n:
            self.log.append(f"dropped {n} visual meshes")

    def remove_dummy_root(self) -> None:
        """Remove massless, collision-free roots fixed to a single child (repeatedly)."""
        while True:
            root = self.root_link()
            link = self.link(root)
            children = self.child_joints(root)
            if (
                self.mass(root) >= MASSLESS_KG
                or link.find("collision") is not None
                or len(children) != 1
                or children[0].get("type") != "fixed"
            ):
                return
            child = children[0].find("child").get("link")
            self.root.remove(link)
            self.root.remove(children[0])
            self.log.append(
                f"removed dummy root link {root!r} (fixed joint {children[0].get('name')!r}); "
                f"root is {child!r}"
            )

    def absorb_inertial_leaves(self) -> None:
        """Move the inertia of geometry-free fixed leaves into their massless parent."""
        for j in list(self.root.findall("joint")):
            if j.get("type") != "fixed":
                continue
            parent, child = j.find("parent").get("link"), j.find("child").get("link")
            child_el = self.link(child)
            if (
                self.mass(parent) >= MASSLESS_KG
                or self.child_joints(child)
                or child_el.find("collision") is not None
                or child_el.find("visual") is not None
                or child_el.find("inertial") is None
            ):
                continue
            m, com, inertia = _read_inertia(child_el.find("inertial"))
            p, R = read_origin(j)
            parent_el = self.link(parent)
            inertial = parent_el.find("inertial")
            if inertial is None:
                inertial = ET.SubElement(parent_el, "inertial")
            _write_inertia(inertial, m, p + R @ com, R @ inertia @ R.T)
            self.root.remove(child_el)
            self.root.remove(j)
            self.log.append(f"moved inertia of {child!r} ({m:.3f} kg) into massless parent {parent!r}")

    def fix_name_collisions(self) -> None:
        """Rename joints that share a name with a link to ``<name>_joint``."""
        link_names = set(self.links())
        joint_names = [j.get("name") for j in self.root.findall("joint")]
        if len(set(joint_names)) != len(joint_names) or len(link_names) != len(self.root.findall("link")):
            raise RobotDataError(f"{self.source}: duplicate link or joint names")
        for j in self.root.findall("joint"):
            name = j.get("name")
            if name in link_names:
                new = f"{name}_joint"
                while new in link_names or new in joint_names:
                    new += "_"
                j.set("name", new)
                joint_names.append(new)
                self.log.append(f"renamed joint {name!r} -> {new!r} (same name as a link)")

    def repair_inertias(self) -> None:
        for link in self.root.findall("link"):
            inertial = link.find("inertial")
            if inertial is None:
                continue
            name = link.get("name")
            m, com, inertia = _read_inertia(inertial)
            if m <= 0.0:
                pj = self.parent_joint(name)
                if pj is not None and pj.get("type") != "fixed":
                    raise RobotDataError(f"{self.source}: moving link {name!r} has zero mass")
                link.remove(inertial)
                self.log.append(f"removed zero-mass inertial of {name!r}")
            elif not inertia_is_valid(inertia):
                e, V = np.linalg.eigh(0.5 * (inertia + inertia.T))
                e = np.maximum(e, 1e-9)
                e[0] = max(e[0], e[2] - e[1])  # triangle inequality
                _write_inertia(inertial, m, com, V @ np.diag(e) @ V.T)
                self.log.append(f"repaired invalid inertia of {name!r}")

    def normalise_limits(self, overrides: Mapping[str, tuple[float, float]] | None = None) -> None:
        """Continuous / missing / wider-than-one-turn limits → ±π; then apply ``overrides``."""
        overrides = dict(overrides or {})
        joints = self.joints()
        for name in overrides:
            if name not in joints:
                raise RobotDataError(f"{self.source}: limit override for unknown joint {name!r}")
        for name, j in joints.items():
            if j.get("type") not in ("revolute", "continuous"):
                continue
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit")
            lo, hi = float(lim.get("lower", "nan")), float(lim.get("upper", "nan"))
            reason = None
            if j.get("type") == "continuous" or not (math.isfinite(lo) and math.isfinite(hi)):
                reason = f"{j.get('type')} joint without limits"
            elif hi - lo > 2.0 * math.pi + 1e-6:
                reason = f"range [{lo:g}, {hi:g}] wider than one turn"
            if reason:
                lo, hi = -math.pi, math.pi
                self.log.append(f"{name}: {reason} -> [-pi, pi]")
            if name in overrides:
                lo, hi = overrides[name]
                self.log.append(f"{name}: limits overridden -> [{lo:g}, {hi:g}]")
            if not lo < hi:
                raise RobotDataError(f"{self.source}: joint {name!r} has empty range [{lo}, {hi}]")
            j.set("type", "revolute")
            lim.set("lower", repr(float(lo)))
            lim.set("upper", repr(float(hi)))

    def foot_sphere(self, link: str) -> tuple[np.ndarray, float]:
        """Centre (link frame) and radius of the sole sphere of foot ``link``.

        A sphere collision is used as is. A mesh foot (Go2) becomes a sphere
        centred at the link origin whose radius reaches the lowest mesh vertex
        (the sole), replacing the mesh.
        """
        link_el = self.link(link)
        for col in link_el.findall("collision"):
            s = col.find("geometry/sphere")
            if s is not None:
                return read_origin(col)[0], float(s.get("radius"))
        for col in link_el.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is None:
                continue
            v = self._mesh_vertices_in_link(col, mesh)
            radius = float(-v[:, 2].min())
            if radius <= 0.0:
                raise RobotDataError(f"{self.source}: foot mesh of {link!r} lies above the link origin")
            for c in link_el.findall("collision"):
                link_el.remove(c)
            new = ET.SubElement(link_el, "collision")
            ET.SubElement(new, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(ET.SubElement(new, "geometry"), "sphere", radius=repr(radius))
            self.log.append(
                f"foot {link!r}: mesh -> sphere r={radius:.4f} m at the link origin (lowest vertex)"
            )
            return np.zeros(3), radius
        raise RobotDataError(f"{self.source}: foot link {link!r} has no sphere or mesh collision")

    def _mesh_vertices_in_link(self, col: ET.Element, mesh: ET.Element) -> np.ndarray:
        path = resolve_uri(mesh.get("filename", ""))
        if path.suffix.lower() != ".stl":
            raise RobotDataError(f"{self.source}: cannot read vertices of {path.name}")
        if not path.is_file():
            raise RobotDataError(f"{self.source}: mesh file missing: {path}")
        v = load_stl_vertices(path) * _floats(mesh.get("scale"), default=1.0)
        p, R = read_origin(col)
        return v @ R.T + p

    def mesh_collisions_to_primitives(self) -> None:
        """STL → bounding box in the mesh frame; other meshes → inertia-equivalent box (one per link)."""
        for link_el in self.root.findall("link"):
            name = link_el.get("name")
            unreadable = False
            for col in link_el.findall("collision"):
                mesh = col.find("geometry/mesh")
                if mesh is None:
                    continue
                path = resolve_uri(mesh.get("filename", ""))
                link_el.remove(col)
                if path.suffix.lower() == ".stl" and path.is_file():
                    v = load_stl_vertices(path) * _floats(mesh.get("scale"), default=1.0)
                    lo, hi = v.min(0), v.max(0)
                    p, R = read_origin(col)
                    self._add_box(link_el, p + R @ (0.5 * (lo + hi)), R, hi - lo)
                    self.log.append(f"{name}: collision {path.name} -> bounding box {_fmt(hi - lo)}")
                else:
                    unreadable = True
            if unreadable:
                inertial = link_el.find("inertial")
                if inertial is None:
                    self.log.append(f"{name}: dropped unreadable collision mesh (no inertia to size a box)")
                    continue
                m, com, inertia = _read_inertia(inertial)
                size, R = equivalent_box(m, inertia)
                self._add_box(link_el, com, R, size)
                self.log.append(f"{name}: unreadable collision mesh -> inertia-equivalent box {_fmt(size)}")

    @staticmethod
    def _add_box(link_el: ET.Element, p: np.ndarray, R: np.ndarray, size: np.ndarray) -> None:
        col = ET.SubElement(link_el, "collision")
        write_origin(col, p, R)
        ET.SubElement(ET.SubElement(col, "geometry"), "box", size=_fmt(size))

    # ---------------------------------------------------------------- composition

    def add_frame(
        self, name: str, parent: str, xyz: Iterable[float], rpy: Iterable[float] = (0.0, 0.0, 0.0)
    ) -> None:
        """Add a massless link ``name`` fixed to ``parent`` by joint ``<name>_joint``."""
        self.link(parent)
        if name in self.links() or f"{name}_joint" in self.joints():
            raise RobotDataError(f"{self.source}: frame {name!r} already exists")
        ET.SubElement(self.root, "link", name=name)
        j = ET.SubElement(self.root, "joint", name=f"{name}_joint", type="fixed")
        ET.SubElement(j, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=name)

    def attach(
        self,
        other: Urdf,
        parent: str,
        joint_name: str,
        xyz: Iterable[float],
        rpy: Iterable[float] = (0.0, 0.0, 0.0),
        prefix: str = "",
    ) -> None:
        """Mount ``other`` (its root link) on ``parent`` with a fixed joint.

        Names are kept; only names colliding with this tree get ``prefix``
        (a collision with an empty prefix is an error).
        """
        self.link(parent)
        taken = set(self.links()) | set(self.joints()) | {joint_name}
        clashes = (set(other.links()) | set(other.joints())) & taken
        if clashes and not prefix:
            raise RobotDataError(f"attaching {other.source}: names collide {sorted(clashes)}; give a prefix")

        def rename(n: str) -> str:
            return prefix + n if n in clashes else n

        for e in other.root:
            e = copy.deepcopy(e)
            if e.tag == "material" and e.get("name") in {
                m.get("name") for m in self.root.findall("material")
            }:
                continue
            if e.tag in ("link", "joint"):
                e.set("name", rename(e.get("name")))
            if e.tag == "joint":
                for tag in ("parent", "child"):
                    e.find(tag).set("link", rename(e.find(tag).get("link")))
            self.root.append(e)
        j = ET.SubElement(self.root, "joint", name=joint_name, type="fixed")
        ET.SubElement(j, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=rename(other.root_link()))
        self.log.extend(f"[{Path(other.source).name}] {line}" for line in other.log)
        self.log.append(f"mounted {Path(other.source).name} on {parent!r} at {_fmt(xyz)} by {joint_name!r}")


__all__ = [
    "MASSLESS_KG",
    "Urdf",
    "UrdfJoint",
    "equivalent_box",
    "inertia_is_valid",
    "load_stl_vertices",
    "matrix_to_rpy",
    "read_origin",
    "rpy_to_matrix",
    "write_origin",
]
