"""Per-operator hand calibration: open / closed reference postures and hysteresis per digit.

``lta-console calibrate`` records the operator with both hands open and with two
fists (time windows of a clip, or timed prompts on a live stream) and derives,
per hand and digit (thumb..pinky):

* the references of :mod:`mocap_adapters.digit_flexion`: per joint 1..3 the mean
  local rotation (rotation vector, rad) over the open and over the fist samples,
  so the operator's own open hand reads flexion 0 and their fist 1;
* hysteresis thresholds on that coordinate around 0.5: half-width
  ``max(MIN_HALF_BAND, NOISE_SIGMAS x the larger of the two windows' standard
  deviations)``, capped at ``MAX_HALF_BAND``.

A digit whose fist differs from its open posture by less than ``MIN_TRAVEL_DEG``
(the operator did not close it, or the suit lost it) is refused with the digit named.

The TOML file (written with tomli-w, read with tomllib)::

    [calibration]               # version, source, open_s, fist_s, skeleton joints
    [left.thumb]                # one table per hand and digit
    joints = ["LeftHandThumb1", "LeftHandThumb2", "LeftHandThumb3"]
    open_rotvec_rad = [[...], [...], [...]]
    closed_rotvec_rad = [[...], [...], [...]]
    close_above = 0.65
    open_below = 0.35
    open_flexion = [mean, std]   # of the calibration samples (for the operator to see)
    fist_flexion = [mean, std]
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import tomli_w
from scipy.spatial.transform import Rotation

from lta_control.errors import LtaError
from lta_control.teleop.hand_code import DigitDecoder, ThresholdError, check_thresholds
from lta_control.types import DIGITS
from mocap_adapters.bvh import BvhClip
from mocap_adapters.digit_flexion import DigitReference, FlexionModel, HandReference
from mocap_adapters.skeleton import Side, map_skeleton

__all__ = [
    "CalibrationError",
    "OperatorCalibration",
    "apply_thresholds",
    "derive_calibration",
    "load_calibration",
    "save_calibration",
]

VERSION = 1
#: Live calibration: seconds per prompt ("open both hands", "make two fists"), and the first
#: part of each that is not used (the operator is still moving).
PROMPT_S = 3.0
SETTLE_S = 1.0
MIN_TRAVEL_DEG = 15.0
MIN_HALF_BAND = 0.12
MAX_HALF_BAND = 0.3
NOISE_SIGMAS = 3.0
SIDES: tuple[Side, Side] = ("left", "right")


class CalibrationError(LtaError, ValueError):
    """A calibration that cannot be derived or read (the message names the file/digit/field)."""


@dataclass(frozen=True)
class OperatorCalibration:
    """References and thresholds per physical hand (before any ``mirror``).

    references: per side the :class:`HandReference` (None: that hand has no finger data).
    close_above, open_below: per side, thumb..pinky, on the flexion coordinate.
    open_flexion, fist_flexion: per side (5, 2) mean and std of the calibration samples.
    source: what was recorded (``replay:FILE`` or ``axis:HOST:PORT``); open_s/fist_s the
    windows (s) or the prompt durations.
    """

    references: dict[Side, HandReference | None]
    close_above: dict[Side, tuple[float, ...]]
    open_below: dict[Side, tuple[float, ...]]
    open_flexion: dict[Side, np.ndarray]
    fist_flexion: dict[Side, np.ndarray]
    source: str
    open_s: tuple[float, float]
    fist_s: tuple[float, float]
    path: str = "<memory>"

    @property
    def label(self) -> str:
        """One line for the console: which calibration is active."""
        if self.path == "<memory>":
            return f"calibrated in the console ({self.source})"
        return f"{Path(self.path).name} ({self.source}, open {self.open_s[0]:g}-{self.open_s[1]:g} s)"


def _mean_rotvec(R: np.ndarray) -> np.ndarray:
    """Mean rotation of (N, 3, 3) matrices as a rotation vector (rad)."""
    return Rotation.from_matrix(R).mean().as_rotvec()


def derive_calibration(
    template: BvhClip,
    open_rows: np.ndarray,
    fist_rows: np.ndarray,
    *,
    source: str,
    open_s: tuple[float, float],
    fist_s: tuple[float, float],
) -> OperatorCalibration:
    """Calibration from channel rows (file units, degrees) of ``template``'s hierarchy
    recorded with both hands open and with both fists (see the module docstring).

    Raises:
        CalibrationError: no finger joints, too few samples, or a digit that did not move.
    """
    sk = map_skeleton(template)
    rows = {"open": np.asarray(open_rows, dtype=float), "fist": np.asarray(fist_rows, dtype=float)}
    for k, r in rows.items():
        r = r[np.all(np.isfinite(r), axis=1)] if r.ndim == 2 else r
        if r.ndim != 2 or r.shape[1] != template.n_channels or len(r) < 3:
            raise CalibrationError(
                f"{source}: the {k} window has {len(r)} valid frames of {template.n_channels} channels; "
                "need at least 3"
            )
        rows[k] = r
    clips = {k: replace(template, values=r, valid=np.ones(len(r), dtype=bool)) for k, r in rows.items()}
    refs: dict[Side, HandReference | None] = {}
    for side in SIDES:
        digits = sk.digits(side)
        if digits is None:
            refs[side] = None
            continue
        out: list[DigitReference | None] = []
        for d, joints in enumerate(digits):
            if not joints:
                out.append(None)
                continue
            o = np.array([_mean_rotvec(clips["open"].local_rotations(j)) for j in joints])
            c = np.array([_mean_rotvec(clips["fist"].local_rotations(j)) for j in joints])
            ref = DigitReference(tuple(joints), o, c)
            travel = np.rad2deg(ref.travel_rad)
            if not travel >= MIN_TRAVEL_DEG:
                raise CalibrationError(
                    f"{source}: the {side} {DIGITS[d]} moves only {travel:.1f} deg between the open window "
                    f"{open_s[0]:g}-{open_s[1]:g} s and the fist window {fist_s[0]:g}-{fist_s[1]:g} s "
                    f"(need {MIN_TRAVEL_DEG:g}); open and close that hand fully, or check the windows"
                )
            out.append(ref)
        refs[side] = HandReference(side, tuple(out), f"calibration ({source})")
    if all(r is None for r in refs.values()):
        raise CalibrationError(f"{source}: the skeleton has no finger joints to calibrate")
    joints = [j for r in refs.values() if r is not None for d in r.digits if d for j in d.joints]
    model = FlexionModel(joints, refs)
    stats: dict[str, dict[Side, np.ndarray]] = {}
    for k, clip in clips.items():
        R = np.stack([clip.local_rotations(j) for j in joints], axis=1)
        f = model(R)
        stats[k] = {s: np.stack([np.mean(v, 0), np.std(v, 0)], 1) for s, v in f.items() if v is not None}
    close: dict[Side, tuple[float, ...]] = {}
    open_: dict[Side, tuple[float, ...]] = {}
    for side in stats["open"]:
        sigma = np.maximum(stats["open"][side][:, 1], stats["fist"][side][:, 1])
        half = np.clip(NOISE_SIGMAS * sigma, MIN_HALF_BAND, MAX_HALF_BAND)
        close[side] = tuple(float(x) for x in 0.5 + half)
        open_[side] = tuple(float(x) for x in 0.5 - half)
    return OperatorCalibration(
        references=refs,
        close_above=close,
        open_below=open_,
        open_flexion=stats["open"],
        fist_flexion=stats["fist"],
        source=source,
        open_s=(float(open_s[0]), float(open_s[1])),
        fist_s=(float(fist_s[0]), float(fist_s[1])),
    )


def window_rows(clip: BvhClip, window_s: tuple[float, float], what: str) -> np.ndarray:
    """The valid rows of ``clip`` with time in ``window_s`` (s); CalibrationError if empty."""
    a, b = window_s
    if not (np.isfinite(a) and np.isfinite(b) and 0 <= a < b):
        raise CalibrationError(f"--{what} {a}:{b}: need 0 <= A < B seconds")
    t = np.arange(clip.n_frames) * clip.frame_time
    m = (t >= a) & (t <= b) & clip.valid
    if not np.any(m):
        raise CalibrationError(
            f"{clip.path}: --{what} {a:g}:{b:g} s holds no valid frame (the clip lasts "
            f"{(clip.n_frames - 1) * clip.frame_time:.3f} s)"
        )
    return clip.values[m]


# ------------------------------------------------------------------------- TOML
def save_calibration(cal: OperatorCalibration, path: Path) -> None:
    """Write ``cal`` as TOML (see the module docstring)."""
    doc: dict = {
        "calibration": {
            "version": VERSION,
            "source": cal.source,
            "open_s": list(cal.open_s),
            "fist_s": list(cal.fist_s),
        }
    }
    for side in SIDES:
        ref = cal.references.get(side)
        if ref is None:
            continue
        hand: dict = {}
        for d, dr in enumerate(ref.digits):
            if dr is None or dr.closed_rotvec is None:
                continue
            hand[DIGITS[d]] = {
                "joints": list(dr.joints),
                "open_rotvec_rad": dr.open_rotvec.tolist(),
                "closed_rotvec_rad": dr.closed_rotvec.tolist(),
                "close_above": cal.close_above[side][d],
                "open_below": cal.open_below[side][d],
                "open_flexion": cal.open_flexion[side][d].tolist(),
                "fist_flexion": cal.fist_flexion[side][d].tolist(),
            }
        doc[side] = hand
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(tomli_w.dumps(doc).encode())


def _field(table: dict, key: str, where: str) -> object:
    if key not in table:
        raise CalibrationError(f"{where}: missing field {key!r}")
    return table[key]


def _vectors(value: object, n: int, where: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise CalibrationError(f"{where}: not a list of 3-vectors: {exc}") from exc
    if a.shape != (n, 3) or not np.all(np.isfinite(a)):
        raise CalibrationError(f"{where}: need {n} finite 3-vectors (one per joint), got shape {a.shape}")
    return a


def load_calibration(path: Path) -> OperatorCalibration:
    """Read a calibration TOML; CalibrationError names the file and the bad field."""
    try:
        doc = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise CalibrationError(f"{path}: {exc}") from exc
    head = _field(doc, "calibration", str(path))
    if not isinstance(head, dict) or head.get("version") != VERSION:
        raise CalibrationError(f"{path}: [calibration] version must be {VERSION}")
    refs: dict[Side, HandReference | None] = {}
    close: dict[Side, tuple[float, ...]] = {}
    open_: dict[Side, tuple[float, ...]] = {}
    stats: dict[str, dict[Side, np.ndarray]] = {"open": {}, "fist": {}}
    for side in SIDES:
        hand = doc.get(side)
        if hand is None:
            refs[side] = None
            continue
        unknown = sorted(set(hand) - set(DIGITS))
        if unknown:
            raise CalibrationError(f"{path}: [{side}] unknown digits {unknown}; known: {list(DIGITS)}")
        digits: list[DigitReference | None] = []
        c5, o5, so, sf = [], [], [], []
        for name in DIGITS:
            where = f"{path}: [{side}.{name}]"
            t = hand.get(name)
            if t is None:
                digits.append(None)
                c5.append(1.0)
                o5.append(0.0)
                so.append([np.nan, np.nan])
                sf.append([np.nan, np.nan])
                continue
            joints = _field(t, "joints", where)
            if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
                raise CalibrationError(f"{where} joints: need a list of joint names")
            n = len(joints)
            o = _vectors(_field(t, "open_rotvec_rad", where), n, f"{where} open_rotvec_rad")
            c = _vectors(_field(t, "closed_rotvec_rad", where), n, f"{where} closed_rotvec_rad")
            digits.append(DigitReference(tuple(joints), o, c))
            try:
                c5.append(float(_field(t, "close_above", where)))  # type: ignore[arg-type]
                o5.append(float(_field(t, "open_below", where)))  # type: ignore[arg-type]
            except (TypeError, ValueError) as exc:
                raise CalibrationError(f"{where}: thresholds must be numbers: {exc}") from exc
            so.append(list(t.get("open_flexion", [np.nan, np.nan])))
            sf.append(list(t.get("fist_flexion", [np.nan, np.nan])))
        try:
            check_thresholds(tuple(c5), tuple(o5))
        except ThresholdError as exc:
            raise CalibrationError(f"{path}: [{side}] {exc}") from exc
        refs[side] = HandReference(side, tuple(digits), f"calibration {Path(path).name}")
        close[side], open_[side] = tuple(c5), tuple(o5)
        stats["open"][side], stats["fist"][side] = np.array(so, dtype=float), np.array(sf, dtype=float)
    if all(r is None for r in refs.values()):
        raise CalibrationError(f"{path}: no [left] or [right] table")

    def window(key: str) -> tuple[float, float]:
        w = head.get(key, [0.0, 0.0])
        return (float(w[0]), float(w[1]))

    return OperatorCalibration(
        references=refs,
        close_above=close,
        open_below=open_,
        open_flexion=stats["open"],
        fist_flexion=stats["fist"],
        source=str(head.get("source", "?")),
        open_s=window("open_s"),
        fist_s=window("fist_s"),
        path=str(path),
    )


def check_skeleton(cal: OperatorCalibration, clip: BvhClip, where: str) -> None:
    """CalibrationError unless every joint the calibration names is in ``clip``'s hierarchy."""
    names = set(clip.joint_names)
    missing = sorted(
        {j for r in cal.references.values() if r is not None for d in r.digits if d for j in d.joints} - names
    )
    if missing:
        raise CalibrationError(f"{cal.path}: joints {missing[:4]} are not in {where}'s skeleton")


def apply_thresholds(cal: OperatorCalibration, left: DigitDecoder, right: DigitDecoder, mirror: bool) -> None:
    """Set the decoders' hysteresis from ``cal``. With ``mirror`` the physical left hand is
    decoded as the right, so its thresholds go to the right decoder."""
    phys = {"left": "right", "right": "left"} if mirror else {"left": "left", "right": "right"}
    for dec, side in ((left, phys["left"]), (right, phys["right"])):
        if side in cal.close_above:
            dec.set_thresholds(cal.close_above[side], cal.open_below[side])  # type: ignore[index]
