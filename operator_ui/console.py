"""The browser console (viser): scene, strategy panel, input, controls, status.

The console never touches the controller: callbacks queue commands on the service
(in its own process, :class:`~app.serve.process.ServiceProcess`), and a UI thread
redraws from the service's latest snapshot at ``ui_hz``.
"""

from __future__ import annotations

import threading
import time
from collections import Counter, deque
from pathlib import Path

import numpy as np
import viser
from scipy.spatial.transform import Rotation
from viser import uplot

from app.serve.process import ServiceProcess
from app.serve.snapshot import Snapshot
from lta_control.teleop.hand_code import STRATEGY_CODES
from mocap_adapters.virtual_hands import RIGHT_HOME
from operator_ui.hand_panel import HandPanel
from operator_ui.record_panel import RecordPanel
from operator_ui.robot_scene import RobotScene
from operator_ui.strategy_state import strategy_state
from operator_ui.ui_health import UiHealth

# Scene legend: red ball = CoM projection, blue square = CoP, yellow = support polygon,
# translucent red = halted feet, axes = EE target.
# Shadows cost a software-rendered (GPU-less) browser most of its frame time.
_NO_SHADOW = {"cast_shadow": False, "receive_shadow": False}
#: Live-tunable TeleopConfig fields: (name, min, max, step). Gains in 1/s, weights eq 3.6.
_TUNABLES = (
    ("ee_gain", 10.0, 400.0, 10.0),
    ("base_gain", 5.0, 200.0, 5.0),
    ("w_ee", 0.1, 10.0, 0.1),
    ("w_base", 0.1, 10.0, 0.1),
    ("w_com", 0.05, 10.0, 0.05),
    ("w_joint", 0.005, 0.5, 0.005),
)
#: Hip marker (world, m): where the virtual operator's hips stand, behind the robot.
HIP_MARKER = np.array([-1.0, 0.0, 1.0])
STRATEGY_COLOURS = {
    "TS0": "#6b7280",
    "TS1": "#2563eb",
    "TS2": "#16a34a",
    "TS3": "#d97706",
    "TS4": "#9333ea",
    "TS5": "#0891b2",
}
LOCKS = {
    "TS0": "everything held (no reference)",
    "TS1a": "feet halted; EE pose follows the hand",
    "TS1b": "feet halted; EE orientation follows the hand",
    "TS1c": "feet halted; EE position follows the hand",
    "TS2a": "feet halted, EE position halted in the world; base follows the hand",
    "TS2b": "feet halted, EE pose halted; base follows, automatic steps",
    "TS3a": "EE halted; CoM shifted; front-right foot follows the hand",
    "TS3b": "EE halted; CoM shifted; front-left foot follows the hand",
    "TS3c": "EE halted; CoM shifted; rear-right foot follows the hand",
    "TS3d": "EE halted; CoM shifted; rear-left foot follows the hand",
    "TS4": "EE locked to the base; static crawl, velocity from the hand offset",
    "TS5": "joints driven home",
}


def _legend() -> str:
    rows = ["| strategy | left | right |", "|---|---|---|"]
    for (left, right), name in STRATEGY_CODES.items():
        rows.append(f"| {name} | {''.join(map(str, left))} | {''.join(map(str, right))} |")
    return "\n".join(rows)


class Console:
    """Builds the viser UI for one service and keeps it updated."""

    def __init__(
        self,
        service: ServiceProcess,
        host: str,
        port: int,
        ui_hz: float = 30.0,
        token: str | None = None,
        recordings: Path | None = None,
    ) -> None:
        self.service = service
        # With a token, a browser is view-only until it enters the token in its own
        # "Access" panel. E-STOP stays live for every viewer: stopping is never gated.
        self.token = token
        self._authorized: set[int] = set()
        self.refused: Counter[str] = Counter()  # per control's label: events _allowed refused
        self.recordings = recordings
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.initial_camera.position = (1.6, -1.9, 1.3)
        self.server.initial_camera.look_at = (0.0, 0.0, 0.45)
        self.target_hz = ui_hz
        self.ui = UiHealth()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._build_scene()
        self._build_gui()
        self.server.on_client_connect(self._on_connect)

    # -- scene ----------------------------------------------------------------------------
    def _build_scene(self) -> None:
        s = self.server.scene
        s.add_grid("/floor", width=6.0, height=6.0, cell_size=0.25)
        info = self.service.scene
        self._hand_p = RIGHT_HOME.copy()
        # The browser echoes each value this console sets in the "right hand" field back as an
        # edit (seen in the log); an echo of an older value arriving after the next nudge would
        # undo that nudge. So echoes of the values pushed lately are ignored, and one writer
        # at a time changes the hand (viser runs callbacks on a thread pool).
        self._hand_lock = threading.RLock()
        self._xyz_pushed: deque[tuple[float, float, float]] = deque(maxlen=16)
        self.robot = RobotScene(s, info.robot, info.scene)
        s.add_frame("/hips", axes_length=0.15, axes_radius=0.008, position=tuple(HIP_MARKER))
        self.hand_gizmo = s.add_transform_controls(
            "/hips/right_hand", scale=0.25, position=tuple(RIGHT_HOME), disable_rotations=False
        )

        @self.hand_gizmo.on_update
        def _(event) -> None:
            if not self._allowed(event):
                return
            with self._hand_lock:
                p = np.array(self.hand_gizmo.position)
                self._set_hand(p, self.hand_gizmo.wxyz)
                if hasattr(self, "hand_xyz"):
                    self._push_xyz(p)

    # -- GUI ------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        svc = self.service
        with gui.add_folder("Strategy"):
            self.strategy_md = gui.add_markdown("## TS0")
            self.digits_md = gui.add_markdown("left `-----` right `-----`")
            self.locks_md = gui.add_markdown(LOCKS["TS0"])
        with gui.add_folder("Emergency"):
            self.estop_btn = gui.add_button("E-STOP", color="red", icon=None)
            self.release_btn = gui.add_button("Release e-stop", disabled=True)

        @self.estop_btn.on_click
        def _(_e) -> None:
            svc.submit("estop", True)
            self.release_btn.disabled = False

        @self.release_btn.on_click
        def _(e) -> None:
            if not self._allowed(e):
                return
            svc.submit("estop", False)
            self.release_btn.disabled = True

        with gui.add_folder("Virtual hands"):
            self.posture_buttons = {}
            for (left, right), name in STRATEGY_CODES.items():
                lc, rc = "".join(map(str, left)), "".join(map(str, right))
                b = gui.add_button(f"{name}  L{lc} R{rc}")
                self.posture_buttons[name] = b
                b.on_click(self._guard(lambda _e, lc=lc, rc=rc: svc.submit("codes", (lc, rc))))
            self.hand_xyz = gui.add_vector3(
                "right hand (hip frame, m)", tuple(RIGHT_HOME), step=0.01, min=(-1, -1, -1), max=(1, 1, 1)
            )

            @self.hand_xyz.on_update
            def _(e) -> None:
                if not self._allowed(e):
                    return
                v = np.array(self.hand_xyz.value, dtype=float)
                with self._hand_lock:
                    if any(np.allclose(v, q, rtol=0.0, atol=1e-9) for q in self._xyz_pushed):
                        return  # the browser echoing a value this console set
                    self._move_hand(v)

            nudge = gui.add_button_group("nudge hand 2 cm", ("+x", "-x", "+y", "-y", "+z", "-z"))

            @nudge.on_click
            def _(e) -> None:
                if not self._allowed(e):
                    return
                axis = "xyz".index(e.target.value[1])
                with self._hand_lock:
                    p = self._hand_p.copy()
                    p[axis] += 0.02 if e.target.value[0] == "+" else -0.02
                    self._move_hand(p)

        with gui.add_folder("Controls"):
            home = gui.add_button("Home (TS5)")
            home.on_click(self._guard(lambda _e: svc.submit("home")))
            gripper = gui.add_button_group("gripper (TS1)", ("close", "open"))
            gripper.on_click(self._guard(lambda e: svc.submit("gripper", e.target.value == "close")))
            mu = gui.add_slider("μ (position scale)", 0.1, 3.0, 0.1, svc.scene.mu_position)
            mu.on_update(self._guard(lambda _e: svc.submit("mu", mu.value)))
            hand = gui.add_dropdown("control hand", ("right", "left"), initial_value="right")
            hand.on_update(self._guard(lambda _e: svc.submit("mirror", hand.value == "left")))
            with gui.add_folder("weights and gains", expand_by_default=False):
                for name, lo, hi, step in _TUNABLES:
                    h = gui.add_slider(name, lo, hi, step, float(svc.scene.tunables[name]))
                    h.on_update(self._guard(lambda _e, n=name, h=h: svc.submit("tune", (n, h.value))))
        with gui.add_folder("Replay"):
            files = sorted(p.name for p in self.recordings.glob("*.bvh")) if self.recordings else []
            pick = gui.add_dropdown("clip (recordings/)", ["(virtual hands)", *files])
            pick.on_update(
                self._guard(
                    lambda _e: svc.submit(
                        "load", None if pick.value.startswith("(") else self.recordings / pick.value
                    )
                )
            )
            upload = gui.add_upload_button("upload BVH", mime_type="*/*")
            upload.on_upload(self._guard(self._on_upload))
            self.upload_md = gui.add_markdown("")
            pause = gui.add_checkbox("pause", False)
            pause.on_update(self._guard(lambda _e: svc.submit("pause", pause.value)))
            speed = gui.add_slider("speed", 0.1, 3.0, 0.1, 1.0)
            speed.on_update(self._guard(lambda _e: svc.submit("speed", speed.value)))
            seek = gui.add_button_group("seek", ("-10 s", "-1 s", "+1 s", "+10 s"))
            seek.on_click(self._guard(lambda e: svc.submit("seek_by", float(e.target.value.split()[0]))))
            self.loop_box = gui.add_checkbox("loop", True)
            self.loop_box.on_update(self._guard(lambda _e: svc.submit("loop", self.loop_box.value)))
            self.replay_md = gui.add_markdown("virtual hands")
        with gui.add_folder("Live (suit)"):
            self.live_md = gui.add_markdown(
                "no live source: start with `--mocap axis:HOST:PORT` (Axis Neuron/Studio BVH broadcast)"
            )
        self.hand_panel = HandPanel(gui, svc.submit, self._guard)
        self.record_panel = RecordPanel(gui, svc.submit, self._guard, svc.scene.dataset_task)
        with gui.add_folder("Status"):
            self.status_md = gui.add_markdown("starting")
            gui.add_markdown(
                "scene: red ball CoM projection, blue square CoP, yellow support polygon, "
                "red halos halted feet, axes EE target; the gizmo by the hip marker is the right hand"
            )
            self._plot_t = np.zeros(0)
            self._plot = {k: np.zeros(0) for k in ("tick_us", "ee_error_mm", "com_margin_mm")}
            self.plots = {
                k: gui.add_uplot(
                    (np.zeros(1), np.zeros(1)),
                    (uplot.Series(label="t, s"), uplot.Series(label=k, stroke=c, width=2)),
                    title=k,
                    aspect=2.5,
                )
                for k, c in (("tick_us", "#2563eb"), ("ee_error_mm", "#16a34a"), ("com_margin_mm", "#d97706"))
            }
        with gui.add_folder("Table 3.1", expand_by_default=False):
            gui.add_markdown(_legend())

    # -- access -----------------------------------------------------------------------
    def _allowed(self, event) -> bool:
        if self.token is None:
            return True
        cid = getattr(event, "client_id", None)
        if cid in self._authorized:
            return True
        self.refused[str(getattr(getattr(event, "target", None), "label", None) or "scene")] += 1
        client = getattr(event, "client", None)
        if client is not None:
            client.add_notification("view-only", "enter the access token first", auto_close_seconds=3.0)
        return False

    def access(self) -> dict:
        """For the status endpoint: whether a token gates commands, and what it refused."""
        return {"token": self.token is not None, "refused": dict(self.refused)}

    def _guard(self, fn):
        def wrapped(event) -> None:
            if self._allowed(event):
                fn(event)

        return wrapped

    def _on_connect(self, client: viser.ClientHandle) -> None:
        if self.token is None:
            return
        with client.gui.add_folder("Access", order=-100):
            state = client.gui.add_markdown("**view-only**: enter the token printed by `lta-console serve`")
            field = client.gui.add_text("token", "")
            unlock = client.gui.add_button("Unlock")

        @unlock.on_click
        def _(_e) -> None:
            if field.value.strip() == self.token:
                self._authorized.add(client.client_id)
                state.content = "commands enabled"
            else:
                state.content = "**wrong token**: view-only"

    def _on_upload(self, event) -> None:
        """An uploaded BVH is written to recordings/uploads and loaded by the loop."""
        f = event.target.value
        dest_dir = (self.recordings or Path(".")) / "uploads"
        dest_dir.mkdir(parents=True, exist_ok=True)
        dest = dest_dir / Path(f.name).name
        dest.write_bytes(f.content)
        self.upload_md.content = f"loading `{dest.name}` ..."
        self.service.submit("load", dest)

    def _move_hand(self, p: np.ndarray) -> None:
        """Hand to ``p`` (hip frame, m) from a number field or nudge: gizmo and fields follow."""
        with self._hand_lock:
            self.hand_gizmo.position = tuple(p)
            if not np.allclose(self.hand_xyz.value, p):
                self._push_xyz(p)
            self._set_hand(p, self.hand_gizmo.wxyz)

    def _push_xyz(self, p: np.ndarray) -> None:
        v = tuple(float(c) for c in p)
        self._xyz_pushed.append(v)
        self.hand_xyz.value = v

    def _set_hand(self, p: np.ndarray, wxyz) -> None:
        w, x, y, z = (float(c) for c in wxyz)
        R = Rotation.from_quat([x, y, z, w]).as_matrix()  # the gizmo's unit quaternion
        with self._hand_lock:
            self._hand_p = np.array(p, dtype=float)
            self.service.submit("hand", (self._hand_p.copy(), R))

    # -- update thread --------------------------------------------------------------------
    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="console-ui", daemon=True)
        self._thread.start()

    @property
    def clients(self) -> int:
        return len(self.server.get_clients())

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(1.0)
        self.server.stop()

    def _run(self) -> None:
        period = 1.0 / self.target_hz
        next_t = t_rate = time.perf_counter()
        n_rate = 0
        while not self._stop.is_set():
            if self.server.get_clients():  # nobody watching: no redraw work
                try:
                    self.draw(self.service.snapshot())
                except Exception as exc:  # one bad redraw must not end every later one
                    self.ui.failed(exc)
                self.ui.updates += 1
                n_rate += 1
            now = time.perf_counter()
            if now - t_rate >= 1.0:
                self.ui.hz, t_rate, n_rate = n_rate / (now - t_rate), now, 0
            next_t = max(next_t + period, now)
            time.sleep(max(0.0, next_t - time.perf_counter()))

    @property
    def ui_hz(self) -> float:
        return self.ui.hz

    def health(self) -> dict:
        """The redraw thread's figures for the status endpoint (:class:`UiHealth`)."""
        return self.ui.as_dict(self._thread is not None and self._thread.is_alive())

    def draw(self, snap: Snapshot) -> None:
        with self.server.atomic():
            self.robot.draw(snap)
        colour = STRATEGY_COLOURS.get(snap.strategy[:3], "#6b7280")
        head = "E-STOP LATCHED" if snap.estop else snap.strategy
        self.strategy_md.content = (
            f"<h1 style='color:{'#dc2626' if snap.estop else colour}'>{head}</h1>"
            + (f" phase: {snap.phase}" if snap.phase else "")
            + strategy_state(snap)
        )
        lc = "".join(map(str, snap.left_code)) if snap.left_code else "-----"
        rc = "".join(map(str, snap.right_code)) if snap.right_code else "-----"
        self.digits_md.content = f"left `{lc}` &nbsp; right `{rc}` (thumb..pinky, 1 = closed)"
        self.locks_md.content = LOCKS.get(snap.strategy, "")
        ee = snap.ee
        err = "-" if snap.ee_error_mm is None else f"{snap.ee_error_mm:.1f} mm"
        margin = "-" if snap.com_margin_mm is None else f"{snap.com_margin_mm:.0f} mm"
        contacts = " ".join(k for k, c in zip(("FL", "FR", "RL", "RR"), snap.contacts, strict=True) if c)
        scale = snap.timing.get("time_scale", 1.0)  # a robot-sim slower than real time
        slow = f" (robot at {scale:g}× real time)" if scale != 1.0 else ""
        self.status_md.content = (
            f"loop **{snap.loop_hz:.0f} Hz**{slow}, tick {snap.tick_us:.0f} µs, QP {snap.qp_us:.0f} µs, "
            f"misses {snap.deadline_misses}/{snap.ticks}  \n"
            f"EE [{ee[0]:.3f}, {ee[1]:.3f}, {ee[2]:.3f}] m, tracking error {err}, CoM margin {margin}  \n"
            f"contacts: {contacts or 'none'}; QP failures {snap.qp_failures}"
            + (f"  \n**error:** {snap.last_error}" if snap.last_error else "")
        )
        if snap.replay_t is not None:
            self.replay_md.content = f"{snap.replay_name}: t = {snap.replay_t:.1f} s" + (
                " (paused)" if snap.paused else ""
            )
        else:
            self.replay_md.content = "live suit" if snap.live is not None else "virtual hands"
        if snap.live is not None:
            lv = snap.live
            icon = {"connected": "🟢", "connecting": "🟡"}.get(lv["state"], "🔴")
            age = "-" if lv["age_s"] is None else f"{lv['age_s'] * 1e3:.0f} ms"
            self.live_md.content = (
                f"{icon} **{lv['state']}** to `{lv['address']}`  \n"
                f"frames {lv['frames']}, invalid {lv['invalid_frames']}, reconnects {lv['reconnects']}, "
                f"last frame {age} ago" + (f"  \n{lv['last_error']}" if lv["last_error"] else "")
            )
        if self.ui.updates % 3 == 0:  # flexion bars and the recorder at 10 Hz
            self.hand_panel.draw(snap.hands)
            self.record_panel.draw(snap.recording)
        if self.ui.updates % 6 == 0:  # plots at 5 Hz, last 20 s
            self._plot_t = np.append(self._plot_t, snap.t)[-100:]
            for k in self._plot:
                v = getattr(snap, k)
                self._plot[k] = np.append(self._plot[k], np.nan if v is None else v)[-100:]
                self.plots[k].data = (self._plot_t, self._plot[k])


__all__ = ["Console", "Path"]
