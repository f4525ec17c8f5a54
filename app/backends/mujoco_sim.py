"""In-process MuJoCo simulation backend: 1 kHz physics with joint PD.

Implements :class:`~app.backends.base.SimulatedBackend`: ``read()`` the measured
state, ``send(cmd)`` a joint command (clipped to the joint range and effort limits),
``advance(dt)`` the physics on it. Nothing outside ``app/backends/`` (and the model
generation in ``robots/``) imports ``mujoco``.

The controller's :class:`~lta_control.types.JointCommand` is held for the
controller period and the PD law runs every physics step (1 kHz):
``τ = kp (q_d + q̇_d·Δ - q) + kd (q̇_d - q̇) + τ_ff``, clipped to the effort limit.
The set-point is advanced along its velocity to the middle of the period
(Δ = period / 2) rather than held as a staircase.

The law runs *inside* MuJoCo: the MJCF's ``motor`` actuators are turned into
affine servos at load (gain kp on ctrl = q_d + q̇_d·Δ, bias
``kd q̇_d + τ_ff - kp q - kd q̇``, force range ±effort), so one
``mj_step(nstep)`` call runs the whole period in C. Done in Python per physics
step it cost ~55 µs per 2 ms tick, a fifth of the replay's budget (issue 2,
real-time factor). Two consequences, both small: the extrapolated set-point is
the mid-period one for both 1 ms steps (within ±kp q̇_d·0.5 ms of the per-step
value: 0.15 N m at 1 rad/s on a B1 leg), and the ``implicitfast`` integrator
treats the kd term implicitly, as it does joint damping (more stable than the
explicit 1 kHz loop of the real drive, never less).

Joints and actuators are mapped by name; MuJoCo quaternions are w-x-y-z,
pinocchio's x-y-z-w (converted here, nowhere else).
"""

from __future__ import annotations

import mujoco
import numpy as np

from app.backends.base import BackendMode, BodyPoses, SceneDescription, ScenePrimitive
from lta_control.types import ImuSample, JointCommand, MeasuredState
from robots.description import FOOT_ORDER, RobotDescription

_SHAPES = {
    mujoco.mjtGeom.mjGEOM_BOX: "box",
    mujoco.mjtGeom.mjGEOM_SPHERE: "sphere",
    mujoco.mjtGeom.mjGEOM_CAPSULE: "capsule",
    mujoco.mjtGeom.mjGEOM_CYLINDER: "cylinder",
    mujoco.mjtGeom.mjGEOM_ELLIPSOID: "ellipsoid",
}
_OFF = (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX)
_SIZE_DIMS = {"box": 3, "sphere": 1, "capsule": 2, "cylinder": 2, "ellipsoid": 3}


class MujocoSim:
    """MuJoCo model of a RobotDescription, stepped at its MJCF timestep (1 kHz)."""

    def __init__(self, desc: RobotDescription, q0_pin: np.ndarray, contact_threshold_n: float = 5.0) -> None:
        self.desc = desc
        self.model = mujoco.MjModel.from_xml_string(desc.mjcf_xml)
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        m = self.model
        free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            raise ValueError(f"{desc.name}: MJCF must have exactly one free joint, found {len(free)}")
        self._free_q = int(m.jnt_qposadr[free[0]])
        self._free_v = int(m.jnt_dofadr[free[0]])
        names = [j.name for j in desc.joints]
        self._jq = np.array(
            [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names]
        )
        self._jv = np.array([m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names])
        self._act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names])
        if np.any(self._act < 0):
            raise ValueError(
                f"{desc.name}: MJCF lacks actuators for "
                f"{[n for n, a in zip(names, self._act, strict=True) if a < 0]}"
            )
        self._effort = np.array([j.effort for j in desc.joints])
        self._lower = np.array([j.lower for j in desc.joints])
        self._upper = np.array([j.upper for j in desc.joints])
        self._names = tuple(names)
        self._cmd: JointCommand | None = None
        self._connected = False
        # motor -> affine PD servo (see module docstring); gains are written per command.
        a = self._act
        m.actuator_gaintype[a] = mujoco.mjtGain.mjGAIN_FIXED
        m.actuator_biastype[a] = mujoco.mjtBias.mjBIAS_AFFINE
        m.actuator_gainprm[a, :] = 0.0
        m.actuator_biasprm[a, :] = 0.0
        m.actuator_ctrllimited[a] = 0
        m.actuator_forcelimited[a] = 1
        m.actuator_forcerange[a, 0] = -self._effort
        m.actuator_forcerange[a, 1] = self._effort
        touch = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{k}_touch") for k in FOOT_ORDER]
        self._touch_adr = np.array([m.sensor_adr[i] for i in touch])
        try:
            self._imu_adr = (
                int(m.sensor_adr[m.sensor("imu_gyro").id]),
                int(m.sensor_adr[m.sensor("imu_acc").id]),
            )
        except KeyError as exc:
            raise ValueError(f"{desc.name}: MJCF lacks the IMU sensors imu_gyro / imu_acc") from exc
        self.contact_threshold = contact_threshold_n
        self.tau = np.zeros(len(names))
        self._R = np.empty(9)
        self._pin_q = np.zeros(7 + len(names))
        self.set_state(q0_pin)

    def set_state(self, q_pin_joints: np.ndarray) -> None:
        """Set base pose and joints from a pinocchio-order configuration of the *description's* joints.

        ``q_pin_joints`` = [base xyz, quat xyzw, joints in desc.joints order].
        """
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qvel[:] = 0.0
        fq = self._free_q
        d.qpos[fq : fq + 3] = q_pin_joints[0:3]
        x, y, z, w = q_pin_joints[3:7]
        d.qpos[fq + 3 : fq + 7] = (w, x, y, z)
        d.qpos[self._jq] = q_pin_joints[7:]
        mujoco.mj_forward(self.model, d)

    # -- Backend ----------------------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def mode(self) -> BackendMode:
        return BackendMode.RUN  # the in-process simulation applies every command

    def connect(self) -> None:
        self._connected = True

    def close(self) -> None:
        self._connected = False

    def __enter__(self) -> MujocoSim:
        self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def time(self) -> float:
        return float(self.data.time)

    def send(self, cmd: JointCommand) -> JointCommand:
        """Hold ``cmd`` as the PD set-point from now on; returns what is used: ``q`` clipped
        to the joint range. The feed-forward is not clipped on its own: the drive clips the
        *total* torque (PD + feed-forward) to the effort limit every physics step, as a real
        drive does; clipping ``tau_ff`` first would change what a saturated joint gets."""
        q = np.minimum(np.maximum(cmd.q, self._lower), self._upper)  # np.clip's overhead is 2x
        sent = JointCommand(q=q, dq=cmd.dq, tau_ff=cmd.tau_ff, kp=cmd.kp, kd=cmd.kd)
        m, a = self.model, self._act
        m.actuator_gainprm[a, 0] = sent.kp
        m.actuator_biasprm[a, 1] = -sent.kp
        m.actuator_biasprm[a, 2] = -sent.kd
        m.actuator_biasprm[a, 0] = sent.kd * sent.dq + sent.tau_ff
        self._cmd = sent
        return sent

    def advance(self, dt: float) -> None:
        """Run the PD loop on the last command for ``dt`` seconds of physics (one
        ``mj_step`` call), its set-point advanced along q̇_d to mid-period."""
        cmd = self._cmd
        if cmd is None:
            raise RuntimeError("MujocoSim.advance: no command sent yet")
        d, a = self.data, self._act
        steps = max(1, round(dt / self.dt))
        d.ctrl[a] = cmd.q + cmd.dq * (0.5 * steps * self.dt)
        mujoco.mj_step(self.model, d, steps)
        self.tau = d.actuator_force[a].copy()  # last step's clipped torque, N m

    def read(self) -> MeasuredState:
        """The simulated robot's state with its IMU sample, torques and foot forces.

        Every array is fresh (safe to keep): slices are copied, fancy indexing copies, and
        ``tau`` is replaced (never written into) by each :meth:`advance`.
        """
        d = self.data
        fq, fv = self._free_q, self._free_v
        qpos, qvel, sd = d.qpos, d.qvel, d.sensordata
        quat = qpos[fq + 3 : fq + 7]
        R = self._R
        mujoco.mju_quat2Mat(R, quat)
        forces = sd[self._touch_adr]  # fancy indexing: a copy
        g, a = self._imu_adr
        return MeasuredState(
            t=float(d.time),
            base_pos=qpos[fq : fq + 3].copy(),
            base_quat=quat[[1, 2, 3, 0]],  # w x y z -> x y z w (a copy)
            base_lin_vel=qvel[fv : fv + 3].copy(),  # world frame for a free joint
            base_ang_vel=R.reshape(3, 3) @ qvel[fv + 3 : fv + 6],  # body -> world
            q=qpos[self._jq],  # fancy indexing: copies
            dq=qvel[self._jv],
            foot_contact=forces > self.contact_threshold,
            tau=self.tau,
            imu=ImuSample(gyro=sd[g : g + 3].copy(), acc=sd[a : a + 3].copy()),
            foot_force=forces,
        )

    def scene(self) -> SceneDescription:
        """The MJCF's bodies and primitive geoms, in neutral terms (planes left out)."""
        m = self.model
        prims = []
        for g in range(m.ngeom):
            shape = _SHAPES.get(mujoco.mjtGeom(m.geom_type[g]))
            if shape is None:
                continue
            prims.append(
                ScenePrimitive(
                    body=int(m.geom_bodyid[g]),
                    shape=shape,  # type: ignore[arg-type]
                    size=tuple(float(x) for x in m.geom_size[g][: _SIZE_DIMS[shape]]),
                    pos=tuple(float(x) for x in m.geom_pos[g]),  # type: ignore[arg-type]
                    quat_wxyz=tuple(float(x) for x in m.geom_quat[g]),  # type: ignore[arg-type]
                    rgba=tuple(float(x) for x in m.geom_rgba[g]),  # type: ignore[arg-type]
                )
            )
        return SceneDescription(tuple(m.body(i).name for i in range(m.nbody)), tuple(prims))

    def body_poses(self) -> BodyPoses:
        return BodyPoses(self.data.xpos.copy(), self.data.xquat.copy())

    def render(self, camera: str, width: int, height: int) -> np.ndarray:
        """RGB (height, width, 3) uint8 from the MJCF camera ``camera`` (or ``"free"``).

        Offscreen, through MuJoCo's own OpenGL context: on a machine without a display
        set ``MUJOCO_GL=egl`` before mujoco is first imported (the tests do).
        """
        renderer = self.__dict__.get("_renderer")
        if renderer is None or (renderer.width, renderer.height) != (width, height):
            renderer = self._renderer = mujoco.Renderer(self.model, height, width)
        renderer.update_scene(self.data, camera=-1 if camera == "free" else camera)
        # No shadows, reflections or skybox: 5-10x faster under software OpenGL (measured
        # here at 256 x 192: 110-280 ms a frame with them, 13-34 ms without).
        flags = renderer.scene.flags
        for f in _OFF:
            flags[f] = False
        return renderer.render()

    def render_state(self) -> np.ndarray:
        """A copy of MuJoCo's ``qpos``: all a :class:`~app.backends.mujoco_cameras.MujocoCameras`
        in another process needs to render this instant."""
        return self.data.qpos.copy()

    @staticmethod
    def camera_spec_of(desc: RobotDescription, cameras: tuple[str, ...], width: int, height: int):
        """The picklable spec of ``desc``'s MJCF ``cameras`` for a rendering process."""
        from app.backends.mujoco_cameras import MujocoCameraSpec

        return MujocoCameraSpec(desc.mjcf_xml, tuple(cameras), width, height)

    # -- simulation-only ---------------------------------------------------------------------
    def scale_floor_friction(self, factor: float, height_fields: bool = False) -> None:
        """Multiply the sliding friction of every ground plane by ``factor``, and of every
        height field too with ``height_fields`` (Table 6.1's evaluation leaves its rough
        floor at μ = 1; the training env randomises it)."""
        m = self.model
        kinds = {int(mujoco.mjtGeom.mjGEOM_PLANE)}
        if height_fields:
            kinds.add(int(mujoco.mjtGeom.mjGEOM_HFIELD))
        for g in range(m.ngeom):
            if int(m.geom_type[g]) in kinds:
                m.geom_friction[g, 0] *= factor

    def foot_forces(self) -> np.ndarray:
        """(4,) normal contact force per foot in FOOT_ORDER, N (touch sensors)."""
        return self.data.sensordata[self._touch_adr].copy()

    def pin_configuration(self) -> np.ndarray:
        """[base xyz, quat xyzw, joints in desc.joints order] of the simulated robot."""
        qpos, fq = self.data.qpos, self._free_q
        out = np.empty_like(self._pin_q)
        out[0:3] = qpos[fq : fq + 3]
        out[3:6] = qpos[fq + 4 : fq + 7]
        out[6] = qpos[fq + 3]
        out[7:] = qpos[self._jq]
        return out

    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[self._jq].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel[self._jv].copy()

    def imu(self) -> ImuSample:
        """MJCF sensors ``imu_gyro`` and ``imu_acc`` of site ``imu`` (base-frame axes).

        gyro: body angular velocity, rad/s. acc: specific force at the *site*, m/s²;
        the site sits at the URDF IMU link, which may be offset from the base origin
        (b1_z1: 0, go2_z1: 5 cm, anymal_kinova: 20 cm), so it includes the lever-arm
        terms α×r + ω×(ω×r); the estimator accounts for them (it filters the IMU point).
        As for the touch sensors, MuJoCo evaluates sensors at the start of the last
        physics step: the sample is one physics step (1 ms) older than ``state()``.
        """
        d, (g, a) = self.data.sensordata, self._imu_adr
        return ImuSample(gyro=d[g : g + 3].copy(), acc=d[a : a + 3].copy())
