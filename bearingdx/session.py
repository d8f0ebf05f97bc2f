"""Analysis session state (Qt-free): the file analysed, the parameters, the A/C picks and the
results, with save/restore to HDF5, autosave and crash recovery.

The desktop application keeps one :class:`Session` and edits it; everything here is plain
Python + h5py so a session file can be inspected or re-run without Qt.

Units: SI inside (s, N, K, m, Hz); the HDF5 attributes carry their unit in the name
(``load_n``, ``t_inner_k``, ``spall_depth_m``).

HDF5 layout (``format = "bearingdx-session"``, ``version = 1``)::

    /                       attrs: format, version, created_utc, bearingdx_version
    /source                 attrs: path, channel, fs_override_hz (NaN if none)
    /parameters             attrs: every field of :class:`Parameters`; custom bearing as JSON
    /processing             attrs: band_low_hz, band_high_hz (NaN = automatic), cpw, med
    /detector               attrs: name, params_json, pass_period_s, dt_s, dt_stderr_s,
                            dt_std_s, dt_systematic_s, dt_resolution_s (the detector's
                            estimate; NaN if none; the last two absent in older files)
    /detector/t_entry_s     (m,) the picks as the detector returned them (and t_exit_s)
    /picks/t_entry_s        (n,) float64, entry (A) time per pass
    /picks/t_exit_s         (n,) float64, exit (C) time per pass
    /results                attrs: json (the last result dict, strict JSON)
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import atomic_path
from .errors import BearingdxError, ParameterError
from .sizing import (
    CALIBRATION_REPLICATES,
    DEFAULT_CALIBRATION_SEED,
    calibration_settings_problems,
)

FORMAT = "bearingdx-session"
VERSION = 1
SUFFIX = ".bdxs.h5"


class SessionFileError(BearingdxError):
    """A session file that cannot be read or written."""


@dataclass(frozen=True)
class Parameters:
    """Operating conditions and bearing of an analysis, and its model calibration.

    Parameters
    ----------
    bearing : str
        Catalog name (see :func:`bearingdx.bearings.get_bearing`).
    custom_bearing : dict or None
        A bearing in the user schema (mm, um, deg, GPa; :func:`bearing_from_dict`) that
        overrides ``bearing`` when given.
    rpm : float or None
        Shaft speed in rev/min; None = taken from the file.
    load_n : float
        Radial load in N.
    t_inner_k, t_outer_k : float
        Inner and outer raceway temperatures in K.
    lubricant : str
        Lubricant name (see :func:`bearingdx.lubricant.get_lubricant`).
    spall_depth_m : float or None
        Spall depth in m (needed by the bottoming regime); None = unknown.
    calibration_replicates : int
        Simulated records per candidate size of the model calibration (1-50).
    calibration_seed : int
        First seed of the calibration's simulated records; another seed shows the
        calibration's own scatter.
    """

    bearing: str = "paper-6205"
    custom_bearing: Mapping[str, Any] | None = None
    rpm: float | None = None
    load_n: float = 500.0
    t_inner_k: float = 313.15
    t_outer_k: float = 308.15
    lubricant: str = "no4106"
    spall_depth_m: float | None = None
    calibration_replicates: int = CALIBRATION_REPLICATES
    calibration_seed: int = DEFAULT_CALIBRATION_SEED

    def __post_init__(self) -> None:
        problems = validate_parameters(self)
        if problems:
            raise ParameterError("; ".join(problems))

    def resolved_bearing(self):
        """The :class:`~bearingdx.bearings.Bearing` these parameters name."""
        from .bearings import bearing_from_dict, get_bearing

        if self.custom_bearing:
            data = dict(self.custom_bearing)
            name = str(data.pop("name", self.bearing or "custom"))
            return bearing_from_dict(name, data, origin="session")
        return get_bearing(self.bearing)


def validate_parameters(p: Parameters) -> list[str]:
    """Reasons why ``p`` is not usable (empty when it is)."""
    problems = []
    if p.rpm is not None and not (math.isfinite(p.rpm) and p.rpm > 0):
        problems.append(f"rpm must be a positive shaft speed in rev/min, got {p.rpm:g}")
    if not (math.isfinite(p.load_n) and p.load_n >= 0):
        problems.append(f"radial load must be >= 0 N, got {p.load_n:g}")
    for label, T in (("inner", p.t_inner_k), ("outer", p.t_outer_k)):
        if not (math.isfinite(T) and 150.0 < T < 600.0):
            problems.append(f"{label} raceway temperature must be within 150-600 K "
                            f"(-123 to 327 degC), got {T:g} K")
    if p.spall_depth_m is not None and not (math.isfinite(p.spall_depth_m)
                                            and 0 < p.spall_depth_m < 0.05):
        problems.append(f"spall depth must be within 0-50 mm, got {p.spall_depth_m * 1e3:g} mm")
    problems += calibration_settings_problems(p.calibration_replicates,
                                              p.calibration_seed).values()
    return problems


@dataclass(frozen=True)
class Processing:
    """Pre-processing choices: demodulation band (Hz, None = automatic) and CPW / MED."""

    band: tuple[float, float] | None = None
    cpw: bool = False
    med: bool = False

    def __post_init__(self) -> None:
        if self.band is not None:
            lo, hi = (float(v) for v in self.band)
            if not (0 <= lo < hi and math.isfinite(hi)):
                raise ParameterError(f"band must satisfy 0 <= low < high, got {lo:g}-{hi:g} Hz")
            object.__setattr__(self, "band", (lo, hi))


@dataclass
class Session:
    """Everything needed to restore an analysis.

    ``picks`` holds one ``(t_entry_s, t_exit_s)`` pair per ball pass (A, C), sorted by entry
    time. ``pass_period_s`` is the ball-pass period the detector measured (1 / BPFO including
    slip, s; None = not measured, the cage speed then comes from the rpm).
    ``detected_picks`` and ``detector_dt_s`` / ``detector_dt_stderr_s`` /
    ``detector_dt_std_s`` / ``detector_dt_systematic_s`` / ``detector_dt_resolution_s``
    (the shortest interval it resolves) are the detector's output: while
    ``picks`` equal ``detected_picks`` the size comes from the detector's own interval
    estimate (e.g. a synchronous average), once edited from the median of the picks.
    ``results`` is the last result as a JSON-able dict (sizing, diagnosis, ...).
    """

    source: str | None = None
    channel: str | None = None
    fs_override: float | None = None
    parameters: Parameters = field(default_factory=Parameters)
    processing: Processing = field(default_factory=Processing)
    detector: str | None = None
    detector_params: dict[str, Any] = field(default_factory=dict)
    picks: list[tuple[float, float]] = field(default_factory=list)
    pass_period_s: float | None = None
    detected_picks: list[tuple[float, float]] = field(default_factory=list)
    detector_dt_s: float | None = None
    detector_dt_stderr_s: float | None = None
    detector_dt_std_s: float | None = None
    detector_dt_systematic_s: float | None = None
    detector_dt_resolution_s: float | None = None
    results: dict[str, Any] = field(default_factory=dict)

    @property
    def picks_are_detected(self) -> bool:
        """True while the picks are exactly what the detector returned."""
        return bool(self.picks) and self.picks == self.detected_picks \
            and self.detector_dt_s is not None

    def set_picks(self, picks: Sequence[Sequence[float]]) -> None:
        """Replace the picks (validated: finite, exit after entry), sorted by entry time."""
        clean = []
        for i, pair in enumerate(picks):
            a, c = float(pair[0]), float(pair[1])
            if not (math.isfinite(a) and math.isfinite(c)):
                raise ParameterError(f"pass {i + 1}: pick times must be finite")
            clean.append((a, c))
        self.picks = sorted(clean)

    def intervals(self) -> np.ndarray:
        """t_C - t_A per pass in s."""
        if not self.picks:
            return np.empty(0)
        arr = np.asarray(self.picks, dtype=float)
        return arr[:, 1] - arr[:, 0]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able view (SI units, names say the unit)."""
        p = asdict(self.parameters)
        p["custom_bearing"] = dict(self.parameters.custom_bearing or {}) or None
        return {
            "source": self.source, "channel": self.channel, "fs_override_hz": self.fs_override,
            "parameters": p,
            "processing": {"band_hz": list(self.processing.band) if self.processing.band
                           else None, "cpw": self.processing.cpw, "med": self.processing.med},
            "detector": self.detector, "detector_params": dict(self.detector_params),
            "pass_period_s": self.pass_period_s,
            "detector_dt_s": self.detector_dt_s,
            "detector_dt_stderr_s": self.detector_dt_stderr_s,
            "detector_dt_std_s": self.detector_dt_std_s,
            "detector_dt_systematic_s": self.detector_dt_systematic_s,
            "detector_dt_resolution_s": self.detector_dt_resolution_s,
            "picks_are_detected": self.picks_are_detected,
            "picks": {"t_entry_s": [a for a, _ in self.picks],
                      "t_exit_s": [c for _, c in self.picks]},
            "results": self.results,
        }


def _json(data: Any) -> str:
    from .cli.output import to_json

    return to_json(data)


def _nan(v: float | None) -> float:
    return math.nan if v is None else float(v)


def _opt(v: Any) -> float | None:
    v = float(v)
    return None if math.isnan(v) else v


def _str(v: Any) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


def save_session(session: Session, path: str | os.PathLike[str]) -> Path:
    """Write ``session`` to an HDF5 file atomically (temporary file + rename)."""
    import h5py

    from . import __version__

    path = Path(path)
    with atomic_path(path, suffix=".tmp") as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["version"] = VERSION
            f.attrs["created_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            f.attrs["bearingdx_version"] = __version__
            src = f.create_group("source")
            src.attrs["path"] = session.source or ""
            src.attrs["channel"] = session.channel or ""
            src.attrs["fs_override_hz"] = _nan(session.fs_override)
            par = f.create_group("parameters")
            pp = session.parameters
            par.attrs["bearing"] = pp.bearing
            par.attrs["custom_bearing_json"] = _json(dict(pp.custom_bearing or {}))
            par.attrs["rpm"] = _nan(pp.rpm)
            par.attrs["load_n"] = pp.load_n
            par.attrs["t_inner_k"] = pp.t_inner_k
            par.attrs["t_outer_k"] = pp.t_outer_k
            par.attrs["lubricant"] = pp.lubricant
            par.attrs["spall_depth_m"] = _nan(pp.spall_depth_m)
            par.attrs["calibration_replicates"] = pp.calibration_replicates
            par.attrs["calibration_seed"] = pp.calibration_seed
            pro = f.create_group("processing")
            band = session.processing.band
            pro.attrs["band_low_hz"] = _nan(band[0] if band else None)
            pro.attrs["band_high_hz"] = _nan(band[1] if band else None)
            pro.attrs["cpw"] = bool(session.processing.cpw)
            pro.attrs["med"] = bool(session.processing.med)
            det = f.create_group("detector")
            det.attrs["name"] = session.detector or ""
            det.attrs["params_json"] = _json(session.detector_params)
            det.attrs["pass_period_s"] = _nan(session.pass_period_s)
            det.attrs["dt_s"] = _nan(session.detector_dt_s)
            det.attrs["dt_stderr_s"] = _nan(session.detector_dt_stderr_s)
            det.attrs["dt_std_s"] = _nan(session.detector_dt_std_s)
            det.attrs["dt_systematic_s"] = _nan(session.detector_dt_systematic_s)
            det.attrs["dt_resolution_s"] = _nan(session.detector_dt_resolution_s)
            dp = np.asarray(session.detected_picks, dtype=float).reshape(-1, 2)
            det.create_dataset("t_entry_s", data=dp[:, 0])
            det.create_dataset("t_exit_s", data=dp[:, 1])
            picks = f.create_group("picks")
            arr = np.asarray(session.picks, dtype=float).reshape(-1, 2)
            picks.create_dataset("t_entry_s", data=arr[:, 0])
            picks.create_dataset("t_exit_s", data=arr[:, 1])
            res = f.create_group("results")
            res.attrs["json"] = _json(session.results)
    return path


def load_session(path: str | os.PathLike[str]) -> Session:
    """Read a session written by :func:`save_session`."""
    import h5py

    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except FileNotFoundError:
        raise SessionFileError(f"{path}: no such session file") from None
    except OSError as exc:
        raise SessionFileError(f"{path}: not a readable bearingdx session (HDF5) file: "
                               f"{exc}. Fix: choose a file saved by bearingdx") from None
    with f:
        if _str(f.attrs.get("format", "")) != FORMAT:
            raise SessionFileError(f"{path}: this HDF5 file is not a bearingdx session. "
                                   "Fix: open it as a signal (File > Open) instead")
        version = int(f.attrs.get("version", 0))
        if version > VERSION:
            raise SessionFileError(f"{path}: session version {version} is newer than this "
                                   f"bearingdx supports ({VERSION}). Fix: upgrade bearingdx")
        try:
            src, par, pro, det = f["source"].attrs, f["parameters"].attrs, \
                f["processing"].attrs, f["detector"].attrs
            custom = json.loads(_str(par["custom_bearing_json"])) or None
            params = Parameters(
                bearing=_str(par["bearing"]), custom_bearing=custom, rpm=_opt(par["rpm"]),
                load_n=float(par["load_n"]), t_inner_k=float(par["t_inner_k"]),
                t_outer_k=float(par["t_outer_k"]), lubricant=_str(par["lubricant"]),
                spall_depth_m=_opt(par["spall_depth_m"]),
                # sessions saved before these settings existed used the defaults
                calibration_replicates=int(par.get("calibration_replicates",
                                                   CALIBRATION_REPLICATES)),
                calibration_seed=int(par.get("calibration_seed", DEFAULT_CALIBRATION_SEED)),
            )
            lo, hi = _opt(pro["band_low_hz"]), _opt(pro["band_high_hz"])
            processing = Processing(band=None if lo is None or hi is None else (lo, hi),
                                    cpw=bool(pro["cpw"]), med=bool(pro["med"]))
            entry = np.asarray(f["picks/t_entry_s"], dtype=float)
            exit_ = np.asarray(f["picks/t_exit_s"], dtype=float)
            results = json.loads(_str(f["results"].attrs["json"]))
        except (KeyError, ValueError, TypeError) as exc:
            raise SessionFileError(f"{path}: damaged session file ({exc}). Fix: use the "
                                   "autosave copy or redo the analysis") from None
        session = Session(
            source=_str(src["path"]) or None, channel=_str(src["channel"]) or None,
            fs_override=_opt(src["fs_override_hz"]), parameters=params,
            processing=processing, detector=_str(det["name"]) or None,
            detector_params=json.loads(_str(det["params_json"])),
            pass_period_s=_opt(det.get("pass_period_s", math.nan)), results=results,
            detector_dt_s=_opt(det.get("dt_s", math.nan)),
            detector_dt_stderr_s=_opt(det.get("dt_stderr_s", math.nan)),
            detector_dt_std_s=_opt(det.get("dt_std_s", math.nan)),
            detector_dt_systematic_s=_opt(det.get("dt_systematic_s", math.nan)),
            detector_dt_resolution_s=_opt(det.get("dt_resolution_s", math.nan)),
        )
        grp = f["detector"]
        if "t_entry_s" in grp:
            session.detected_picks = sorted(zip(
                np.asarray(grp["t_entry_s"], float).tolist(),
                np.asarray(grp["t_exit_s"], float).tolist(), strict=True))
        session.set_picks(list(zip(entry.tolist(), exit_.tolist(), strict=True)))
        return session


# --- autosave and recovery --------------------------------------------------------------------

def cache_dir() -> Path:
    """``$BEARINGDX_CACHE_DIR``, else ``$XDG_CACHE_HOME/bearingdx``, else ~/.cache/bearingdx."""
    if os.environ.get("BEARINGDX_CACHE_DIR"):
        return Path(os.environ["BEARINGDX_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "bearingdx"


def autosave_path(pid: int | None = None) -> Path:
    """Where the running application (process ``pid``, default this one) autosaves: one file
    per process, so two open windows never overwrite or delete each other's autosave."""
    return cache_dir() / f"autosave-{os.getpid() if pid is None else int(pid)}{SUFFIX}"


def write_autosave(session: Session) -> Path:
    """Save ``session`` to :func:`autosave_path` (atomically)."""
    return save_session(session, autosave_path())


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    if os.name == "nt":   # no cheap liveness check without extra dependencies
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def find_recovery() -> Path | None:
    """The newest autosave left by a process that is no longer running (a crash), if any."""
    found = []
    for p in cache_dir().glob(f"autosave-*{SUFFIX}"):
        try:
            pid = int(p.name[len("autosave-"):-len(SUFFIX)])
        except ValueError:
            continue
        if p.is_file() and p.stat().st_size > 0 and not _pid_alive(pid):
            found.append(p)
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


def clear_autosave(path: str | os.PathLike[str] | None = None) -> None:
    """Remove this process's autosave (a clean exit), or the given recovered file."""
    p = Path(path) if path is not None else autosave_path()
    if p.exists():
        p.unlink()


def with_parameters(session: Session, **changes: Any) -> Session:
    """Copy of ``session`` with parameter fields replaced (validated)."""
    new = replace(session)
    new.parameters = replace(session.parameters, **changes)
    return new
