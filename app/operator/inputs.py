"""The operator input of ``lta-console serve``: virtual hands, a replayed clip or a live suit.

One :class:`ServeInput` owns the source and the console's commands that act on it (digit
codes and hand pose for the virtual hands; load, seek, speed, pause, loop and mirror for a
clip; mirror for the live stream) and yields the operator frame of each tick. It lives in
the control loop's thread: commands reach it through the service's queue.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from app.operator.calibration import CalibrationError, OperatorCalibration, check_skeleton, load_calibration
from app.operator.live_calibration import CalibrationSession
from lta_control.errors import LtaError
from lta_control.types import OperatorFrame
from mocap_adapters.axis_stream import AxisLiveSource, LiveStatus, restamp
from mocap_adapters.bvh import BvhError, load_bvh
from mocap_adapters.bvh_source import BvhReplaySource
from mocap_adapters.frame_converter import FrameConverter
from mocap_adapters.one_euro import OneEuroConfig, PoseFilter
from mocap_adapters.skeleton import check_drivable
from mocap_adapters.virtual_hands import VirtualHands

#: Hierarchy of the live stream when none is given: the project's own PN-style 59-joint
#: (Axis Neuron legacy) skeleton, as written by recordings/make_sample_clip.py.
DEFAULT_LIVE_TEMPLATE = Path(__file__).resolve().parents[2] / "recordings" / "sample_all_strategies.bvh"


class InputError(LtaError):
    """A mocap spec or file that cannot drive the robot (the message names it)."""


@dataclass
class MocapFilterConfig:
    """``[mocap]`` table of the serve TOML: ``filter`` "none" or "one_euro" (hand poses), and
    the One-Euro parameters ``min_cutoff_hz`` (Hz) and ``beta`` (s/m), see mocap_adapters.one_euro."""

    filter: str = "none"
    min_cutoff_hz: float = 1.0
    beta: float = 0.5

    def make(self) -> PoseFilter | None:
        if self.filter == "none":
            return None
        if self.filter != "one_euro":
            raise InputError(f"[mocap] filter must be 'none' or 'one_euro', got {self.filter!r}")
        try:
            return PoseFilter(OneEuroConfig(self.min_cutoff_hz, self.beta))
        except ValueError as exc:
            raise InputError(f"[mocap] {exc}") from exc


class ServeInput:
    """Virtual hands, or a BVH clip (looped by default), or a live Axis stream."""

    def __init__(self, replay: BvhReplaySource | None = None, clip_path: Path | None = None,
                 live: AxisLiveSource | None = None,
                 calibration: OperatorCalibration | None = None) -> None:  # fmt: skip
        self.hands = VirtualHands()
        self.replay, self.clip_path, self.live = replay, clip_path, live
        #: The operator calibration in use (None: the skeleton's defaults).
        self.calibration = calibration
        self._live_seq = 0
        #: One-Euro filter of the hand poses of replayed and live frames (None: off).
        self.filter: PoseFilter | None = None
        #: The console's calibration in progress (None: none) and its outcome for the service.
        self.session: CalibrationSession | None = None
        self.calibration_changed = False
        self.mirror = False
        self.loop_replay = True
        self.paused = False
        self.replay_speed = 1.0
        self.replay_t = 0.0
        self.error: str | None = None  # the last clip that failed to load (file:line: reason)
        #: A second consumer of the live stream's channel rows (a console-recorded episode's
        #: BVH, ``app.dataset.episode_mocap.LiveTrack.add``), beside a calibration's.
        self.row_tap = None
        if live is not None:
            live.row_sink = self._live_row

    @classmethod
    def open(
        cls, spec: str, template: str | None = None, calibration: str | Path | None = None
    ) -> ServeInput:
        """``virtual``, ``replay:FILE``, ``axis:HOST:PORT`` (TCP) or ``axis-udp:[HOST:]PORT``
        (UDP, bound to HOST, default 127.0.0.1); ``template``: the streamed avatar's BVH
        hierarchy; ``calibration``: an operator calibration TOML."""
        cal = None
        if calibration is not None:
            try:
                cal = load_calibration(Path(calibration))
            except CalibrationError as exc:
                raise InputError(str(exc)) from exc
        if spec == "virtual":
            return cls(calibration=cal)
        if spec.startswith("replay:"):
            path = Path(spec[len("replay:") :])
            clip = load_bvh(path)
            reason = check_drivable(clip)
            if reason is not None:
                raise InputError(f"{path}: {reason}")
            return cls(replay=BvhReplaySource(clip, references=_refs(cal, clip, path)), clip_path=path,
                       calibration=cal)  # fmt: skip
        if spec.startswith(("axis:", "axis-udp:")):
            return cls(live=_open_live(spec, template, cal), calibration=cal)
        raise InputError(
            "--mocap must be 'virtual', 'replay:FILE', 'axis:HOST:PORT' or 'axis-udp:[HOST:]PORT', "
            f"got {spec!r}"
        )

    @property
    def source(self) -> str:
        """ "live" | "replay" | "virtual"."""
        return "live" if self.live is not None else "replay" if self.replay is not None else "virtual"

    def close(self, timeout: float = 0.5) -> None:
        if self.live is not None:
            self.live.stop(timeout=timeout)

    def command(self, kind: str, value: object) -> None:
        """Apply a console command: ``codes`` ((left, right) strings), ``hand`` ((position (3,),
        rotation (3, 3)) hip frame), ``gripper`` (bool), ``home``, ``mirror`` (bool), ``loop``
        (bool), ``pause`` (bool), ``seek`` / ``seek_by`` (s), ``speed`` (x), ``load`` (path or
        None: back to the virtual hands). Unknown kinds are ignored."""
        if kind == "codes":
            left, right = value  # type: ignore[misc]
            self.hands.set_codes(left, right)
        elif kind == "hand":
            p, R = value  # type: ignore[misc]
            self.hands.set_right(p, R)
        elif kind == "gripper":
            # the Table 3.1 gesture: left thumb closed (10000) while the right holds a TS1 code
            _, right = self.hands.codes
            self.hands.set_codes("10000" if value else "00000", right)
        elif kind == "home":
            self.hands.set_codes("11111", "11111")
        elif kind == "mirror":
            self.mirror = bool(value)
            if self.clip_path is not None:
                self.load(self.clip_path)
            if self.live is not None:
                self.live.converter = FrameConverter(
                    self.live.template, mirror=self.mirror, references=self.live.references
                )
        elif kind == "loop":
            self.loop_replay = bool(value)
        elif kind == "pause":
            self.paused = bool(value)
        elif kind == "speed":
            self.replay_speed = max(0.05, float(value))  # type: ignore[arg-type]
        elif kind in ("seek", "seek_by") and self.replay is not None:
            t = float(value) + (self.replay_t if kind == "seek_by" else 0.0)  # type: ignore[arg-type]
            self.replay_t = min(max(t, 0.0), self.replay.duration)
        elif kind == "calibrate":
            self.start_calibration()
        elif kind == "load":
            if value is None:
                self.replay, self.clip_path = None, None  # back to the virtual hands
            else:
                self.load(Path(value))  # type: ignore[arg-type]

    def start_calibration(self) -> None:
        """Begin the console's timed open / fist prompts on the live stream or the clip."""
        if self.live is not None:
            self.session = CalibrationSession(self.live.template, f"live {self.live.status().address}")
        elif self.replay is not None:
            self.session = CalibrationSession(self.replay.clip, f"replay {self.clip_path}")
        else:
            self.error = "calibrate: the virtual hands need no calibration (start with a suit or a clip)"

    def _live_row(self, row, frame) -> None:
        """The live stream's channel rows (its thread): to a calibration, and to the tap."""
        session, tap = self.session, self.row_tap
        if session is not None and self.live is not None:
            session.add(row, frame)
        if tap is not None:
            tap(row, frame)

    def _calibration_step(self) -> None:
        s = self.session
        assert s is not None
        if self.replay is not None and self.live is None:
            k = min(round(self.replay_t / self.replay.frame_time), self.replay.frames - 1)
            if self.replay.valid[k]:
                s.add(self.replay.clip.values[k])
        if not s.finished:
            return
        self.session = None
        try:
            cal = s.result()
        except CalibrationError as exc:
            self.error = f"calibrate: {exc}"
            return
        self.calibration, self.calibration_changed, self.error = cal, True, None
        if self.live is not None:
            self.live.references = cal.references
            self.live.converter = FrameConverter(
                self.live.template, mirror=self.mirror, references=cal.references
            )
        if self.clip_path is not None:
            t = self.replay_t
            self.load(self.clip_path)  # the clip's flexion with the new references
            self.replay_t = t

    @property
    def prompt(self) -> str | None:
        """The calibration prompt to show, or None."""
        s = self.session
        return None if s is None else s.prompt()

    def load(self, path: Path) -> None:
        """Switch the input to a BVH clip; a bad file leaves the input as it was and
        reports ``file:line: reason`` in :attr:`error` (shown by the console)."""
        try:
            clip = load_bvh(path)
            reason = check_drivable(clip, mirror=self.mirror)
            if reason is not None:
                raise InputError(f"{path}: {reason}")
            refs = _refs(self.calibration, clip, path, strict=False)
            self.replay = BvhReplaySource(clip, mirror=self.mirror, references=refs)
        except Exception as exc:  # BvhError, InputError, OSError: keep running, tell the operator
            self.error = str(exc)
            return
        self.clip_path, self.replay_t, self.error = path, 0.0, None

    def frame(self, t: float, dt: float) -> OperatorFrame | None:
        """The operator frame for the tick at ``t`` (s), ``dt`` after the last; None when
        there is nothing fresh (stale stream, paused, clip ended, calibrating): the controller holds."""
        if self.session is not None:
            if self.replay is not None and self.live is None and not self.paused:
                self.replay_t = (self.replay_t + dt * self.replay_speed) % max(self.replay.duration, 1e-9)
            self._calibration_step()
            return None
        if self.live is not None:
            # Each frame once: between frames (and once the stream stops) the controller
            # gets None and holds the robot (TS0) after its stream timeout.
            item = self.live.newest()
            if item is None or self.paused or item[0] == self._live_seq:
                return None
            self._live_seq = item[0]
            f = restamp(item[1], t)
            return f if self.filter is None else self.filter(f)
        if self.replay is None:
            return self.hands.frame_at(t)
        if self.paused:
            return None  # no fresh frame: the controller goes to TS0 after its timeout
        self.replay_t += dt * self.replay_speed
        if self.replay_t > self.replay.duration:
            if not self.loop_replay:
                self.replay_t = self.replay.duration
                return None  # the clip ended: no more frames, TS0 after the stream timeout
            self.replay_t = 0.0  # loop
        f = self.replay.frame_at(self.replay_t)
        f = OperatorFrame(
            t, f.right_hand, f.left_hand, f.head_rotation, f.right_flexion, f.left_flexion, f.valid
        )
        return f if self.filter is None else self.filter(f)

    def age_s(self, live: LiveStatus | None) -> float:
        """Seconds since the last fresh frame (inf: none, or paused)."""
        if live is not None:
            return float("inf") if live.age_s is None else live.age_s
        return 0.0 if not self.paused else float("inf")


def _refs(cal: OperatorCalibration | None, clip, path: Path, strict: bool = True):
    """The calibration's references if its joints are in ``clip``; None: the defaults.
    ``strict``: a calibration of another skeleton is an error (else the defaults are used)."""
    if cal is None:
        return None
    try:
        check_skeleton(cal, clip, str(path))
    except CalibrationError as exc:
        if strict:
            raise InputError(str(exc)) from exc
        return None
    return cal.references


def _open_live(spec: str, template: str | None, cal: OperatorCalibration | None = None) -> AxisLiveSource:
    udp = spec.startswith("axis-udp:")
    host, sep, port = spec.split(":", 1)[1].rpartition(":")
    if udp and not sep:
        host, sep = "127.0.0.1", ":"
    if not sep or not host or not port.isdigit() or not 0 <= int(port) < 65536:
        form = "axis-udp:[HOST:]PORT" if udp else "axis:HOST:PORT"
        raise InputError(f"--mocap {form}: cannot read host and port from {spec!r}")
    path = Path(template) if template else DEFAULT_LIVE_TEMPLATE
    try:
        clip = load_bvh(path)
    except (BvhError, OSError, ValueError) as exc:
        raise InputError(f"mocap template {path}: {exc}") from exc
    reason = check_drivable(clip)
    if reason is not None:
        raise InputError(f"mocap template {path}: {reason}")
    refs = _refs(cal, clip, path)
    return AxisLiveSource(host, int(port), clip, transport="udp" if udp else "tcp", references=refs).start()
