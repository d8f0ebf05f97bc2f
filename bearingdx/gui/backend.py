"""Qt-free adapter between the GUI and the headless API (the same one the CLI uses).

The GUI never computes a result the core does not: each function here calls into
``bearingdx.io``, ``envelope``, ``kurtogram``, ``detectors``, ``sizing``, ``analysis``,
``simulate`` and ``reynolds``. When a backend module is not available, :func:`feature` says so
and the GUI disables the action with that reason as its tooltip.

The only computations done here are the GUI's own conveniences: snapping a marker to the
nearest extremum / onset of the signal, and the geometric Delta-t(L) curve of
:mod:`bearingdx.spall` drawn in the results panel.
"""

from __future__ import annotations

import importlib
import inspect
import math
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import BearingdxError, ParameterError
from ..progress import ProgressCallback
from ..session import Parameters, Processing
from ..signal import Signal

# feature -> (module, attribute that must exist); alternatives are tried in order
_FEATURES: dict[str, tuple[str, str]] = {
    "io": ("bearingdx.io", "read_signal"),
    "write": ("bearingdx.io", "write_signal"),
    "ses": ("bearingdx.envelope", "squared_envelope_spectrum"),
    "cpw": ("bearingdx.preprocess", "cepstrum_prewhiten"),
    "med": ("bearingdx.preprocess", "med"),
    "kurtogram": ("bearingdx.kurtogram", "fast_kurtogram"),
    "diagnose": ("bearingdx.faults", "diagnose"),
    "detectors": ("bearingdx.detectors", "default_registry"),
    "sizing": ("bearingdx.sizing", "size_detections"),
    "analysis": ("bearingdx.analysis", "analyze"),
    "report": ("bearingdx.report", "write_report"),
    "rerun": ("bearingdx.rerun_log", "write_rrd"),
    "simulate": ("bearingdx.simulate", "simulate"),
    "tehl": ("bearingdx.reynolds", "solve_ehl"),
}
_ALTERNATIVES: dict[str, tuple[tuple[str, str], ...]] = {
    "report": (("bearingdx.report", "write_report"), ("bearingdx.report", "write_html"),
               ("bearingdx.report", "html_report")),
    "rerun": (("bearingdx.rerun_log", "write_rrd"), ("bearingdx.rrd", "write_rrd"),
              ("bearingdx.report", "write_rrd"), ("bearingdx.rerun", "write_rrd")),
}
_TIPS = {
    "io": "reading signal files needs bearingdx.io (not installed in this build)",
    "ses": "the squared envelope spectrum needs bearingdx.envelope (not available yet)",
    "cpw": "cepstrum pre-whitening needs bearingdx's pre-processing module (not available yet)",
    "med": "minimum entropy deconvolution needs bearingdx's pre-processing module "
           "(not available yet)",
    "kurtogram": "the fast kurtogram needs bearingdx.kurtogram (not available yet)",
    "diagnose": "fault identification needs bearingdx.faults (not available yet)",
    "detectors": "automatic A/C detection needs bearingdx.detectors (not available yet)",
    "sizing": "spall sizing needs bearingdx.sizing (not available yet)",
    "analysis": "the full analysis needs bearingdx.analysis (not available yet)",
    "report": "the HTML report needs bearingdx.report (not available yet)",
    "rerun": "the .rrd export needs bearingdx's Rerun module (not available yet)",
    "simulate": "reference simulation needs bearingdx.simulate (not available yet)",
    "tehl": "the TEHL contact solver needs bearingdx.reynolds (not available yet)",
}


def _resolve(feature: str) -> tuple[Callable[..., Any] | None, str]:
    candidates = (_FEATURES[feature],) + _ALTERNATIVES.get(feature, ())
    last_error = ""
    for module, attr in candidates:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name and not module.startswith(exc.name) and exc.name != module:
                last_error = f"{module} failed to import: {exc}"
            continue
        except Exception as exc:  # a broken backend module must not take the GUI down
            last_error = f"{module} failed to import: {type(exc).__name__}: {exc}"
            continue
        obj = getattr(mod, attr, None)
        if obj is not None:
            return obj, ""
    return None, last_error or _TIPS.get(feature, f"{feature} is not available")


def feature(name: str) -> tuple[bool, str]:
    """(available, reason-if-not) for a backend feature (see ``_FEATURES``)."""
    fn, why = _resolve(name)
    return fn is not None, why


def _call(feature_name: str, *args: Any, **kwargs: Any) -> Any:
    fn, why = _resolve(feature_name)
    if fn is None:
        raise BearingdxError(why)
    return _call_filtered(fn, *args, **kwargs)


def _call_filtered(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Call ``fn`` with only the keyword arguments it accepts."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return fn(*args, **kwargs)
    if any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
        return fn(*args, **kwargs)
    accepted = {k: v for k, v in kwargs.items() if k in sig.parameters}
    return fn(*args, **accepted)


def _get(obj: Any, *names: str, default: Any = None) -> Any:
    for n in names:
        if isinstance(obj, Mapping) and n in obj:
            return obj[n]
        if hasattr(obj, n):
            return getattr(obj, n)
    return default


# --- files ------------------------------------------------------------------------------------

def load_signal(path: str, channel: str | int | None = None, fs: float | None = None) -> Signal:
    """Read a signal file through :func:`bearingdx.io.read_signal` (all channels kept)."""
    return _call("io", path, channel=channel, fs=fs)


def signal_info(signal: Signal) -> dict[str, Any]:
    """Metadata shown in the GUI: fs (Hz), duration (s), rpm (rev/min, None if absent), units."""
    return {
        "fs_hz": signal.fs, "duration_s": signal.duration, "n_samples": signal.n_samples,
        "rpm": signal.rpm, "channels": list(signal.channels), "units": list(signal.units),
        "source": signal.metadata.get("source"),
    }


# --- spectra ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Spectrum:
    """A squared envelope spectrum: frequencies (Hz), values, and how it was computed."""

    f: np.ndarray
    s: np.ndarray
    band: tuple[float, float] | None
    provenance: str


def preprocess(x: np.ndarray, fs: float, processing: Processing) -> np.ndarray:
    """Cepstrum pre-whitening then MED when requested (:mod:`bearingdx.preprocess`)."""
    if processing.cpw:
        x = np.asarray(_call("cpw", x), dtype=float)
    if processing.med:
        x = np.asarray(_call("med", x).output, dtype=float)
    return x


def squared_envelope_spectrum(x: np.ndarray, fs: float, band: tuple[float, float] | None,
                              max_freq: float | None = None) -> Spectrum:
    """SES through :func:`bearingdx.envelope.squared_envelope_spectrum` (one-sided-band
    Hilbert route; the whole band 0-fs/2 when ``band`` is None), up to ``max_freq`` Hz."""
    fn, why = _resolve("ses")
    if fn is None:
        raise BearingdxError(why)
    out = fn(x, fs, band, max_freq=max_freq)
    return Spectrum(np.asarray(out.freq, float), np.asarray(out.amplitude, float),
                    (float(out.band[0]), float(out.band[1])),
                    f"bearingdx.envelope ({out.method})")


def kurtogram(x: np.ndarray, fs: float, cancel: threading.Event | None = None) -> Any:
    """Antoni's fast kurtogram (:func:`bearingdx.kurtogram.fast_kurtogram`)."""
    return _call("kurtogram", x, fs, cancel=cancel)


def kurtogram_band_at(kg: Any, row: int, col: int) -> tuple[float, float]:
    """Frequency band (Hz) of one display cell of the kurtogram (row = level row, col =
    display column of ``kg.kmap``)."""
    ncol = kg.kmap.shape[1]
    nb = kg.rows[row].size
    j = min(int(col * nb / ncol), nb - 1)
    b = kg.band(row, j)
    return (float(b.low), float(b.high))


# --- detectors --------------------------------------------------------------------------------

@dataclass(frozen=True)
class ParamSpec:
    """A detector parameter as the GUI form needs it (mirrors detectors.Parameter)."""

    name: str
    type: type
    default: Any
    unit: str = ""
    description: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] | None = None


@dataclass(frozen=True)
class DetectorInfo:
    name: str
    description: str
    parameters: tuple[ParamSpec, ...] = ()
    error: str | None = None          # set when the plugin failed to load: shown disabled
    obj: Any = field(default=None, compare=False, repr=False)


def _param_spec(p: Any) -> ParamSpec:
    ptype = {"float": float, "int": int, "bool": bool, "str": str,
             "floats": tuple}.get(str(p.type), str)
    return ParamSpec(name=p.name, type=ptype, default=p.default, unit=p.unit or "",
                     description=p.description or "", minimum=p.minimum, maximum=p.maximum,
                     choices=tuple(p.choices) if p.choices else None)


#: Detectors not offered for auto-detection (``manual`` carries the GUI's own picks).
HIDDEN_DETECTORS = ("manual",)


def detectors(registry: Any = None) -> list[DetectorInfo]:
    """Every registered detector (from :func:`bearingdx.detectors.default_registry`), the
    broken plugins last with their error (the GUI shows them disabled)."""
    if registry is None:
        fn, why = _resolve("detectors")
        if fn is None:
            return []
        registry = fn()
    infos = [DetectorInfo(i.name, i.description, tuple(_param_spec(p) for p in i.parameters),
                          None, i.factory)
             for i in registry if i.name not in HIDDEN_DETECTORS]
    infos += [DetectorInfo(f.name, f"plugin from {f.source}", (), f.error, None)
              for f in registry.failures]
    return infos


def fault_context(params: Parameters, rpm: float, band: tuple[float, float] | None = None,
                  measured_bpfo_hz: float | None = None) -> Any:
    """The :class:`~bearingdx.detectors.DetectionContext` for these conditions."""
    from ..detectors import DetectionContext

    return DetectionContext.create(params.resolved_bearing(), rpm, band_hz=band,
                                   spall_depth=params.spall_depth_m,
                                   measured_bpfo_hz=measured_bpfo_hz)


@dataclass(frozen=True)
class Detected:
    """Outcome of a detector run: per-pass picks (NaN passes dropped) and what it said."""

    picks: list[tuple[float, float]]
    warnings: tuple[str, ...]
    period_s: float | None
    detections: Any
    dt_best: float            # the detector's best interval estimate, s (NaN if none)
    dt_stderr: float          # its standard error, s (NaN if unknown)
    dt_std: float             # pass-to-pass spread, s
    dt_systematic: float      # its uncertainty more passes do not reduce, s (NaN if unknown)
    dt_resolution: float      # the shortest interval it resolves here, s (NaN if unknown)


def run_detector(info: DetectorInfo, x: np.ndarray, fs: float, context: Any,
                 values: Mapping[str, Any]) -> Detected:
    """Run one detector with the form's ``values`` (None = the detector's automatic default)."""
    if info.obj is None:
        raise BearingdxError(f"detector {info.name!r} is disabled: {info.error}")
    det = info.obj(**{k: v for k, v in values.items() if v is not None})
    out = det.detect(x, fs, context)
    entry = np.asarray(out.t_entry, float)
    exit_ = np.asarray(out.t_exit, float)
    ok = np.isfinite(entry) & np.isfinite(exit_)
    period = (out.extra or {}).get("period_s")
    period = float(period) if period is not None and math.isfinite(period) and period > 0 \
        else None
    return Detected(sorted(zip(entry[ok].tolist(), exit_[ok].tolist(), strict=True)),
                    tuple(out.warnings), period, out, float(out.dt_best),
                    float(out.dt_standard_error), float(out.dt_std),
                    math.nan if out.dt_systematic is None else float(out.dt_systematic),
                    math.nan if out.dt_resolution is None else float(out.dt_resolution))


# --- sizing -----------------------------------------------------------------------------------

def size_from_picks(picks: Sequence[tuple[float, float]], params: Parameters, fs: float,
                    rpm: float, x: np.ndarray | None = None,
                    measured_bpfo_hz: float | None = None) -> dict[str, Any]:
    """Spall length from per-pass A/C picks, through the same pipeline as any detector:
    :class:`bearingdx.detectors.manual.ManualDetector` then
    :func:`bearingdx.sizing.size_detections`.

    Returns :meth:`SpallSize.to_dict` (``length_mm, uncertainty_mm, regime, method,
    resolvable, min_resolvable_mm, notes, ...``) plus ``dt_median_s, dt_std_s, n_passes,
    warnings``.
    """
    from ..detectors import get_detector

    arr = np.asarray(picks, float).reshape(-1, 2)
    if arr.shape[0] == 0:
        raise ParameterError("no A/C picks yet: run a detector or add passes by clicking")
    size_detections = _resolve("sizing")[0]
    if size_detections is None:
        raise BearingdxError(_TIPS["sizing"])
    ctx = fault_context(params, rpm, measured_bpfo_hz=measured_bpfo_hz)
    det = get_detector("manual", t_entry=tuple(arr[:, 0]), t_exit=tuple(arr[:, 1]))
    n = x.shape[0] if x is not None else int(math.ceil(arr.max() * fs)) + 1
    detections = det.detect(x if x is not None else np.zeros(n), fs, ctx)
    size = size_detections(detections, bearing=params.resolved_bearing(), fs=fs, rpm=rpm,
                           measured_bpfo_hz=measured_bpfo_hz, depth=params.spall_depth_m,
                           regime="auto", radial_load=_load_or_none(params))
    d = size.to_dict()
    dts = arr[:, 1] - arr[:, 0]
    d.update(dt_median_s=float(np.median(dts)),
             dt_std_s=float(np.std(dts, ddof=1)) if dts.size > 1 else 0.0,
             n_passes=int(dts.size), warnings=list(d.get("notes", [])),
             interval_source="median of the per-pass picks")
    return d


def _load_or_none(params: Parameters) -> float | None:
    """The radial load (N) that sets the ball's contact deflection for the contact-loss exit
    (None when it is zero: sizing then falls back to the notes' regimes and says so)."""
    return params.load_n if params.load_n > 0 else None


def size_from_estimate(dt: float, dt_stderr: float | None, dt_spread: float | None,
                       picks: Sequence[tuple[float, float]], params: Parameters, fs: float,
                       rpm: float, measured_bpfo_hz: float | None = None,
                       dt_systematic: float | None = None,
                       dt_resolution: float | None = None) -> dict[str, Any]:
    """Spall length from a detector's own interval estimate (e.g. the robust detector's
    synchronous average), exactly as :func:`bearingdx.sizing.size_detections` sizes its
    detections: used while the picks are the detector's, untouched."""
    from ..sizing import size_from_interval

    size = size_from_interval(
        dt, bearing=params.resolved_bearing(), fs=fs, rpm=rpm,
        measured_bpfo_hz=measured_bpfo_hz, depth=params.spall_depth_m, regime="auto",
        radial_load=_load_or_none(params),
        dt_stderr=dt_stderr if dt_stderr is not None and math.isfinite(dt_stderr) else None,
        dt_spread=dt_spread, dt_systematic=dt_systematic, dt_resolution=dt_resolution,
        resolved=math.isfinite(dt))
    d = size.to_dict()
    arr = np.asarray(picks, float).reshape(-1, 2)
    dts = arr[:, 1] - arr[:, 0]
    d.update(dt_median_s=float(np.median(dts)) if dts.size else math.nan,
             dt_std_s=float(np.std(dts, ddof=1)) if dts.size > 1 else 0.0,
             n_passes=int(dts.size), warnings=list(d.get("notes", [])),
             interval_source="detector estimate")
    return d


def geometric_curve(params: Parameters, rpm: float, lengths_m: np.ndarray
                    ) -> dict[str, np.ndarray]:
    """Delta-t (s) against spall length for each regime of :mod:`bearingdx.spall`.

    The GUI's reference curves; the model-calibrated curve, when the sizing backend provides
    one, is drawn over them.
    """
    from ..kinematics import cage_angular_speed
    from ..spall import interval_angle, recontact_deflection

    bearing = params.resolved_bearing()
    omega = cage_angular_speed(bearing, rpm)
    rb = bearing.ball_diameter / 2
    depth = params.spall_depth_m or 1.25e-3
    load = _load_or_none(params)
    delta = recontact_deflection(bearing, load) if load is not None else None
    curves = {}
    for regime in (("trailing-edge", "bridged")
                   + (("bottoming",) if params.spall_depth_m else ())
                   + (("contact-loss",) if delta is not None else ())):
        vals = []
        for L in lengths_m:
            try:
                if regime == "bottoming" and L <= 2 * math.sqrt(rb**2 - (rb - min(depth, rb))**2):
                    vals.append(math.nan)
                    continue
                vals.append(interval_angle(L, depth, rb, bearing.outer_race_radius, regime,
                                           deflection=delta) / omega)
            except ParameterError:
                vals.append(math.nan)
        curves[regime] = np.asarray(vals)
    return curves


# --- snapping ---------------------------------------------------------------------------------

def snap_time(x: np.ndarray, fs: float, t: float, kind: str = "extremum",
              window_s: float = 5e-4, start_time: float = 0.0) -> float:
    """Move a marker to the nearest signal feature within +-``window_s`` of ``t`` (s).

    ``extremum``: the sample of largest |x| (the exit impulse C); ``onset``: the first sample
    before that extremum where |x| rises above half of it (the entry step A).
    """
    n = x.shape[0]
    i0 = max(0, int(math.floor((t - start_time - window_s) * fs)))
    i1 = min(n, int(math.ceil((t - start_time + window_s) * fs)) + 1)
    if i1 - i0 < 2:
        return t
    seg = np.abs(x[i0:i1] - np.median(x[i0:i1]))
    k = int(np.argmax(seg))
    if kind == "onset":
        above = np.nonzero(seg[: k + 1] >= 0.5 * seg[k])[0]
        k = int(above[0]) if above.size else k
    elif kind != "extremum":
        raise ParameterError(f"snap kind must be 'extremum' or 'onset', got {kind!r}")
    return start_time + (i0 + k) / fs


# --- fault frequencies, comparison ------------------------------------------------------------

def measured_peak(spec: Spectrum, f0: float, tol: float = 0.03) -> float | None:
    """Frequency (Hz) of the highest SES bin within +-tol of ``f0`` (slip allowance)."""
    m = (spec.f >= f0 * (1 - tol)) & (spec.f <= f0 * (1 + tol))
    if not m.any():
        return None
    idx = np.nonzero(m)[0]
    return float(spec.f[idx[np.argmax(spec.s[idx])]])


def comparison_table(theory: Mapping[str, float], measured: Spectrum | None,
                     reference: Spectrum | None, faults: Sequence[str] = ("bpfo", "bpfi",
                                                                           "2bsf", "ftf")
                     ) -> list[dict[str, Any]]:
    """Rows in the paper's Table 5 form: theory, simulated, measured, errors in %.

    The BPFO row comes from :func:`bearingdx.comparison.compare_spectra` (parabolic peak
    refinement, harmonic ratios, spectral correlation) once a reference exists; the other
    lines, and BPFO before a reference exists, are the highest SES bin within +-3 % (slip)
    of the theoretical line."""
    rows = []
    core = None
    if measured is not None and reference is not None and measured.f.size > 1 \
            and reference.f.size > 1:
        from ..comparison import compare_spectra

        core = compare_spectra(measured.f, measured.s, reference.f, reference.s,
                               float(theory["bpfo"]), rpm=float(theory["fr"]) * 60.0)
    for k in faults:
        th = float(theory[k])
        if k == "bpfo" and core is not None:   # the core's Table 5 numbers
            def fin(v: float) -> float | None:
                return float(v) if math.isfinite(v) else None
            rows.append({"fault": k, "theory_hz": th, "simulated_hz": fin(core.simulated_hz),
                         "measured_hz": fin(core.measured_hz),
                         "sim_vs_theory_pct": fin(core.sim_vs_theory_pct),
                         "sim_vs_measured_pct": fin(core.sim_vs_measured_pct),
                         "harmonic_ratios_measured": core.harmonic_ratios_measured,
                         "harmonic_ratios_simulated": core.harmonic_ratios_simulated,
                         "spectral_correlation": fin(core.spectral_correlation),
                         "source": "bearingdx.comparison.compare_spectra"})
            continue
        meas = measured_peak(measured, th) if measured is not None else None
        sim = measured_peak(reference, th) if reference is not None else None
        rows.append({
            "fault": k, "theory_hz": th, "simulated_hz": sim, "measured_hz": meas,
            "sim_vs_theory_pct": None if sim is None else 100 * abs(sim - th) / th,
            "sim_vs_measured_pct": (None if sim is None or meas is None
                                    else 100 * abs(sim - meas) / meas),
            "source": "highest SES bin within +-3 % of theory",
        })
    return rows


# --- physics ----------------------------------------------------------------------------------

#: Depth of the simulated spall when the user gives none (bearingdx.analysis default), m.
DEFAULT_SIM_DEPTH = 1.25e-3


def simulate_reference(params: Parameters, rpm: float, fs: float, duration: float,
                       length_m: float | None, model: str = "tehl-5dof", seed: int = 0,
                       progress: ProgressCallback | None = None,
                       cancel: threading.Event | None = None) -> tuple[Signal, dict[str, Any]]:
    """Reference signal at the measured conditions and the estimated spall size
    (:func:`bearingdx.simulate.simulate`, outer-race spall; healthy when no size)."""
    fn, why = _resolve("simulate")
    if fn is None:
        raise BearingdxError(why)
    from ..defects import Healthy, OuterRaceSpall
    from ..simulate import OperatingPoint

    if not params.load_n > 0:
        raise ParameterError("the simulation needs a positive radial load")
    op = OperatingPoint(rpm, params.load_n, T_inner=params.t_inner_k, T_outer=params.t_outer_k)
    defect = (OuterRaceSpall(length_m, params.spall_depth_m or DEFAULT_SIM_DEPTH)
              if length_m else Healthy())
    import warnings as _warnings

    with _warnings.catch_warnings(record=True) as caught:
        _warnings.simplefilter("always")
        sim = fn(params.resolved_bearing(), op, defect, model=model, fs=fs,
                 duration=duration, seed=seed, progress=progress, cancel=cancel)
    info = sim.to_dict()
    info["warnings"] = list(dict.fromkeys(
        [str(w) for w in getattr(sim, "warnings", [])] + [str(w.message) for w in caught]))
    info["defect"] = "healthy" if not length_m else (
        f"outer spall {length_m * 1e3:.3f} mm x "
        f"{(params.spall_depth_m or DEFAULT_SIM_DEPTH) * 1e3:.3g} mm deep")
    return sim.signal, info


@dataclass(frozen=True)
class TEHLFields:
    """TEHL solution fields on the contact grid (x, y in m; p Pa; h m; T K)."""

    x: np.ndarray
    y: np.ndarray
    p: np.ndarray
    h: np.ndarray
    T: np.ndarray | None
    summary: dict[str, Any]


def solve_tehl(params: Parameters, rpm: float, race: str = "outer", grid: int = 129,
               thermal: bool = True, progress: ProgressCallback | None = None,
               cancel: threading.Event | None = None) -> TEHLFields:
    """Solve the point-contact (T)EHL problem of the heaviest-loaded ball.

    The ball load is Q_max of the static load distribution under the radial load
    (:func:`bearingdx.hertz.load_distribution`), the entrainment speed comes from
    :func:`bearingdx.kinematics.entrainment_speed`, and the surfaces sit at the raceway
    temperature of ``race``; the solver is :func:`bearingdx.reynolds.solve_ehl`.
    """
    from ..hertz import load_distribution
    from ..kinematics import entrainment_speed
    from ..lubricant import get_lubricant

    fn, why = _resolve("tehl")
    if fn is None:
        raise BearingdxError(why)
    bearing = params.resolved_bearing()
    lub = get_lubricant(params.lubricant)
    if not params.load_n > 0:
        raise ParameterError("the TEHL contact needs a positive radial load")
    dist = load_distribution(bearing, params.load_n, T_inner=params.t_inner_k,
                             T_outer=params.t_outer_k)
    T = params.t_outer_k if race == "outer" else params.t_inner_k
    u = entrainment_speed(bearing, rpm)
    sol = fn(bearing, race, dist.Q_max, u, lub, grid=grid, thermal=thermal, T_surface=T,
             progress=progress, cancel=cancel)
    summary = {"race": race, "ball_load_n": dist.Q_max, "u_mean_m_s": u, "T_surface_k": T}
    summary.update({k: v for k, v in sol.to_dict().items() if not isinstance(v, dict)})
    return TEHLFields(np.asarray(sol.x, float), np.asarray(sol.y, float),
                      np.asarray(sol.p, float), np.asarray(sol.h, float),
                      None if sol.T is None else np.asarray(sol.T, float), summary)
