"""``lta-console serve``'s options (:class:`ServeConfig`): robot, input, addresses and the
real-time loop's settings; ``--config FILE.toml`` sets its fields."""

from __future__ import annotations

from dataclasses import dataclass, field

from app.backends.options import BackendOptions
from app.operator.inputs import MocapFilterConfig
from lta_control.teleop.config import TeleopConfig
from robots import registry


@dataclass
class ServeConfig:
    """``lta-console serve`` options.

    mocap: ``virtual`` (console-driven hands), ``replay:FILE`` (a BVH clip, looped by
    default) or ``axis:HOST:PORT`` (live Perception Neuron: a TCP client of Axis
    Neuron / Axis Studio's BVH broadcast; ``mocap_template`` is the streamed avatar's
    BVH hierarchy, default: the project's PN-style 59-joint sample skeleton).
    host/port: the console's address (127.0.0.1 unless told otherwise); the JSON
    status endpoint listens on ``status_port`` (default port + 1) on the same host.
    duration_s: stop by itself after this much wall time (None: until signalled).
    """

    robot: str = registry.DEFAULT
    backend: str = "mujoco"  # app.backends.registry.BACKENDS
    mocap: str = "virtual"
    mocap_template: str | None = None
    #: Operator calibration TOML (``lta-console calibrate``); None: the skeleton's defaults.
    calibration: str | None = None
    #: ``[mocap]`` table: hand-pose filtering (``filter = "one_euro"``, ``min_cutoff_hz``, ``beta``).
    mocap_filter: MocapFilterConfig = field(default_factory=MocapFilterConfig)
    host: str = "127.0.0.1"
    port: int = 8080
    status_port: int | None = None
    duration_s: float | None = None
    publish_every: int = 16  # ticks between snapshots: 500 / 16 = 31 Hz
    #: Each tick's slack is waited out by sleeping ``rest_s`` and spinning the rest. A vCPU
    #: that halts for the whole slack (~1.2 ms) wakes ~100 µs late and then runs the
    #: next tick ~40 % slower (cold caches; measured on the 2-core VM: work median 725 vs
    #: 525 µs). Under SCHED_FIFO the loop must still leave the CPU ≥ 5 % of the time
    #: (the kernel's RT throttling), hence a short rest rather than none.
    rest_s: float = 0.00015
    #: Guard against RT throttling: the kernel stops SCHED_FIFO threads that use more than
    #: sched_rt_runtime_us / sched_rt_period_us (95 %) of a CPU for up to 50 ms. Each second
    #: the loop measures its thread's CPU share and, above this, lengthens its rest so the
    #: next second lands 1 % under it (a longer tick, a slower host, a smaller ``rest_s``).
    #: The default rest runs at 0.92-0.93.
    max_cpu_share: float = 0.94
    #: Pin the loop process to the last CPU and the console to the others (≥ 2 CPUs).
    pin_cpus: bool = True
    #: With a CPU of its own, keep it busy during the loop's rests with a SCHED_IDLE
    #: spinner process so the vCPU never halts (app.serve.idle_filler).
    idle_filler: bool = True
    #: ``False`` (``--no-realtime``): no SCHED_FIFO, no CPU pinning, no idle filler, and
    #: each tick sleeps through its slack instead of spinning to the deadline. The loop then
    #: uses only its work's share of a CPU (~25 %) and leaves the rest to other programs; it
    #: misses more deadlines on a busy host. The tests and CI run the console this way (a
    #: browser beside a real-time loop on 2 cores starved the page's scripts); the real-time
    #: behaviour is measured by ``bench/serve_loop.py`` and ``bench/serve_guard.py``.
    realtime: bool = True
    #: Stop by itself after this many ticks (None: no limit). For tests and benchmarks that
    #: need a fixed amount of work whatever the host's speed.
    max_ticks: int | None = None
    #: ``--rerun`` values (app.sinks.rerun_target): telemetry from the loop's process.
    rerun: tuple[str, ...] = ()
    #: ``--dataset DIR``: the console's record panel (and the operator's record gesture)
    #: appends episodes to the LeRobot v3.0 dataset there; None: recording off.
    dataset: str | None = None
    #: ``--task TEXT``: the task text of console-recorded episodes (editable in the console).
    dataset_task: str = "teleoperation"
    #: Cameras of console-recorded episodes and their image size (width, height), px (even).
    dataset_cameras: tuple[str, ...] = ("front", "wrist")
    dataset_image: tuple[int, int] = (256, 192)
    #: Recording rate of console-recorded episodes, frames per second (1..500: the loop runs
    #: at 500 Hz). Each frame renders every camera (software OpenGL here: ~11 ms a camera).
    dataset_fps: int = 30
    teleop: TeleopConfig = field(default_factory=TeleopConfig)
    #: How to reach a remote robot (``--backend zenoh``: ``--connect``, ``--zenoh-config``, ...).
    link: BackendOptions = field(default_factory=BackendOptions)
