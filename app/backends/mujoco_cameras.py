"""MuJoCo cameras rendered away from the control loop.

The loop only copies the simulation's ``qpos`` (:meth:`MujocoSim.render_state`, a few µs);
another process builds its own model from the same MJCF (:class:`MujocoCameraSpec`,
picklable), sets that configuration, runs the kinematics and renders every camera. So
rendering never delays a tick. Set ``MUJOCO_GL=egl`` in that process's environment on a
machine without a display (``VideoEncoder`` does).

Multisampling is off by default (``samples``; MuJoCo's offscreen default is 4×): under
software OpenGL (Mesa llvmpipe, one thread) the two 256×192 cameras of the b1_z1 cost
57-60 ms of CPU a frame with it and 22 ms without, i.e. 1.7 against 0.7 CPU-s per second
at 30 fps, which on a 2-core machine is the difference between an encoder that keeps up
and one that falls behind and competes with the loop for the memory bus. The edges are
aliased; at these sizes that is what a learned policy's camera sees anyway.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

_OFF = (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX)


@dataclass(frozen=True)
class MujocoCameraSpec:
    """What a rendering process needs: the MJCF, the camera names and the image size, px."""

    mjcf_xml: str
    cameras: tuple[str, ...]
    width: int
    height: int
    samples: int = 0  # multisampling (MSAA) of the offscreen buffer; see the module docstring

    def open(self) -> MujocoCameras:
        return MujocoCameras(self)


class MujocoCameras:
    """The cameras of a :class:`MujocoCameraSpec`, in this process."""

    def __init__(self, spec: MujocoCameraSpec) -> None:
        self.spec = spec
        self.model = mujoco.MjModel.from_xml_string(spec.mjcf_xml)
        self.model.vis.quality.offsamples = spec.samples
        self.data = mujoco.MjData(self.model)
        self.renderer = mujoco.Renderer(self.model, spec.height, spec.width)
        missing = [
            c for c in spec.cameras if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, c) < 0
        ]
        if missing:
            raise ValueError(f"the MJCF has no camera {missing}")

    def render(self, qpos: np.ndarray) -> list[np.ndarray]:
        """RGB (H, W, 3) uint8 per camera, the robot at ``qpos`` (MuJoCo order)."""
        d = self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_camlight(self.model, d)
        out = []
        r = self.renderer
        for cam in self.spec.cameras:
            r.update_scene(d, camera=cam)
            for f in _OFF:
                r.scene.flags[f] = False
            out.append(r.render())
        return out
