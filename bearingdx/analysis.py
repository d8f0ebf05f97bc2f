"""The one-call headless pipeline behind ``bearingdx analyze`` and the GUI.

:func:`analyze` reads a record (or takes a Signal / array), finds the shaft speed, diagnoses
the bearing (:func:`bearingdx.faults.diagnose`: pre-whitening, kurtogram band, squared
envelope spectrum, fault identification), and for an outer-race fault detects the entry and
exit of every ball pass with a detector plugin, sizes the spall (:mod:`bearingdx.sizing`,
optionally model-calibrated with :func:`bearingdx.simulate.simulate`), and compares the
record with a reference simulated at the measured conditions and the estimated size
(:mod:`bearingdx.comparison`). :meth:`AnalysisResult.to_dict` is the JSON of the CLI, with
every default used under ``options``.
"""

from __future__ import annotations

import math
import os
import threading
import warnings as _warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .bearings import Bearing, get_bearing
from .detectors import DEFAULT_DETECTOR, DetectionContext, Detections, Registry, default_registry
from .errors import ParameterError
from .kinematics import FaultFrequencies, check_rpm, fault_frequencies
from .progress import ProgressCallback, check_cancel, report
from .signal import Signal
from .sizing import (
    CALIBRATION_MIN_MEASURED,
    CALIBRATION_REPLICATES,
    DEFAULT_CALIBRATION_SEED,
    KINEMATIC_TOLERANCE,
    SpallSize,
    calibration_settings_problems,
    default_candidates,
    robust_calibration_curve,
    size_calibrated,
    size_detections,
    size_from_interval,
)
from .snr import matched_snr_db

DEFAULT_BEARING = "cwru-de-6205"
DEFAULT_LOAD_N = 500.0
DEFAULT_MODEL = "tehl-5dof"
#: Depth assumed by the *simulations* (calibration, comparison) when the user gives none:
#: the paper's 1.25 mm. Sizing itself never assumes a depth (bridged regime, stated).
DEFAULT_SIM_DEPTH = 1.25e-3


@dataclass(frozen=True, eq=False)
class AnalysisResult:
    """Everything :func:`analyze` found (SI inside; ``to_dict`` gives the CLI's JSON)."""

    file: str | None
    fs: float
    rpm: float
    rpm_source: str
    bearing: Bearing
    fault_frequencies: FaultFrequencies
    diagnosis: Any
    detections: Detections | None
    spall: SpallSize | None
    comparison: Any
    warnings: list[str]
    options: dict[str, Any]
    raw: np.ndarray
    channel: str = ""
    reference: np.ndarray | None = None
    reference_ses: tuple[np.ndarray, np.ndarray] | None = None
    versions: dict[str, str] = field(default_factory=dict)

    @property
    def processed(self) -> np.ndarray | None:
        return getattr(self.diagnosis, "processed", None)

    @property
    def ses(self) -> tuple[np.ndarray, np.ndarray] | None:
        return getattr(self.diagnosis, "ses", None)

    def to_dict(self) -> dict[str, Any]:
        d = self.diagnosis
        det = self.detections
        impacts: dict[str, Any] = {"detector": self.options.get("detector"), "n_passes": 0,
                                   "t_entry_s": [], "t_exit_s": [], "dt_median_s": None,
                                   "dt_std_s": None}
        if det is not None:
            impacts.update(det.to_dict())
        spall = (self.spall.to_dict() if self.spall is not None else
                 {"length_mm": None, "uncertainty_mm": None, "regime": None, "method": None,
                  "resolvable": False, "min_resolvable_mm": None,
                  "notes": ["not sized: no outer-race fault diagnosed"]})
        return {
            "file": self.file,
            "channel": self.channel,
            "fs_hz": self.fs,
            "rpm": self.rpm,
            "rpm_source": self.rpm_source,
            "bearing": self.bearing.name,
            "fault_frequencies_hz": {k: getattr(self.fault_frequencies, k)
                                     for k in ("fr", "ftf", "bpfo", "bpfi", "bsf")},
            "diagnosis": {
                "fault": d.fault, "confidence": d.confidence,
                "detected_frequency_hz": d.detected_frequency_hz,
                "band_hz": list(d.band_hz), "evidence": d.evidence,
                "threshold_db": d.threshold_db, "steps": d.steps,
            },
            "impacts": impacts,
            "spall": spall,
            "comparison": (self.comparison.to_dict() if hasattr(self.comparison, "to_dict")
                           else self.comparison),
            "warnings": list(self.warnings),
            "options": dict(self.options),
            "versions": dict(self.versions),
        }


def _versions() -> dict[str, str]:
    import numpy
    import scipy

    out = {"bearingdx": __version__, "numpy": numpy.__version__, "scipy": scipy.__version__}
    try:
        import numba

        out["numba"] = numba.__version__
    except ImportError:  # pragma: no cover
        pass
    return out


def load_input(path_or_signal: str | os.PathLike[str] | Signal | np.ndarray, *,
               channel: str | int | None, fs: float | None) -> tuple[Signal, np.ndarray, str,
                                                                   str | None]:
    """(signal, one channel as float64, channel name, file path or None)."""
    file = None
    if isinstance(path_or_signal, Signal):
        sig = path_or_signal
    elif isinstance(path_or_signal, np.ndarray):
        if fs is None:
            raise ParameterError("an array input needs its sampling rate (fs=, --fs HZ)")
        sig = Signal(np.asarray(path_or_signal), fs)
    else:
        from .io import read_signal

        file = str(path_or_signal)
        sig = read_signal(path_or_signal, fs=fs)
    idx = sig.channel_index(channel)
    x = sig.channel(idx)
    if fs is not None and isinstance(path_or_signal, Signal) and abs(fs - sig.fs) > 1e-9:
        sig = Signal(sig.samples, fs, sig.units, sig.channels, sig.start_time, sig.metadata)
    return sig, x, sig.channels[idx], file


def _simulator(bearing: Bearing, rpm: float, load_n: float, fs: float, duration: float,
               model: str, snr_db: float | None, slip: float):
    from .defects import OuterRaceSpall
    from .simulate import OperatingPoint, simulate

    op = OperatingPoint(rpm, load_n, slip=slip)

    # no warnings.catch_warnings here: the runs go to threads (the caller silences them)
    def run(length: float, depth: float | None, seed: int) -> tuple[np.ndarray, float, float]:
        sim = simulate(bearing, op, OuterRaceSpall(length, depth or DEFAULT_SIM_DEPTH),
                       model=model, fs=fs, duration=duration, seed=seed, snr_db=snr_db)
        return sim.signal.channel(0), sim.signal.fs, sim.events.impulse_interval

    return run


def analyze(
    path_or_signal: str | os.PathLike[str] | Signal | np.ndarray,
    *,
    channel: str | int | None = None,
    bearing: str | Bearing | None = None,
    rpm: float | None = None,
    fs: float | None = None,
    load_n: float | None = None,
    detector: str = DEFAULT_DETECTOR,
    detector_params: dict[str, Any] | None = None,
    spall_depth_mm: float | None = None,
    regime: str = "auto",
    calibrate: bool = False,
    calibration_sizes_mm: list[float] | None = None,
    calibration_duration: float | None = None,
    calibration_replicates: int = CALIBRATION_REPLICATES,
    calibration_seed: int = DEFAULT_CALIBRATION_SEED,
    compare: bool = True,
    model: str = DEFAULT_MODEL,
    size_any_fault: bool = False,
    diagnose_options: dict[str, Any] | None = None,
    registry: Registry | None = None,
    progress: ProgressCallback | None = None,
    cancel: threading.Event | None = None,
) -> AnalysisResult:
    """Diagnose a record and size an outer-race spall from its double impacts.

    Parameters
    ----------
    path_or_signal : path, Signal or ndarray
        A file readable by :func:`bearingdx.io.read_signal`, a Signal, or samples (then
        ``fs`` is required).
    channel : str or int, optional
        Channel to analyse (default: the first, DE for CWRU files).
    bearing : str or Bearing, optional
        Catalog name or a Bearing; default the file's ``metadata['bearing']`` if any, else
        ``cwru-de-6205``.
    rpm : float, optional
        Shaft speed, rev/min; default the file's ``metadata['rpm']``. Required otherwise.
    fs : float, optional
        Sampling rate, Hz, for inputs without one (overrides the file's).
    load_n : float, optional
        Radial load, N, for the simulations (calibration, comparison); default the file's
        ``metadata['radial_load_n']``, else 500 N.
    detector : str
        A/C detector name (``bearingdx detectors`` lists them).
    detector_params : dict, optional
        Keyword parameters of the detector.
    spall_depth_mm : float, optional
        Spall depth, mm: selects the bridged / bottoming regime. Without it the bridged regime
        is assumed (and said).
    regime : {"auto", "trailing-edge", "bridged", "bottoming"}
        Sizing regime; ``trailing-edge`` is the paper's Eq. 32.
    calibrate : bool
        Model-calibrated sizing (simulations over candidate sizes, same detector).
    calibration_sizes_mm : list of float, optional
        Candidate sizes; default 6 sizes over 0.3-6 mm (widened around the geometric
        estimate), then 3 more inside the bracket that holds the measured interval.
    calibration_duration : float, optional
        Simulated seconds per candidate; default min(record, 1 s) and >= 30 ball passes.
    calibration_replicates : int
        Simulated records per candidate size (independent noise and slip jitter; the median
        dt is used). More replicates cut the calibration's own scatter, at proportional cost:
        on 10 model records (5 seeds each) 5 instead of 3 took the seed-to-seed standard
        deviation of the calibrated size from 0.77 to 0.45 % (median; worst record 6.3 ->
        4.8 %); the runs use every CPU (docs/diagnosis.md, "Fifth round").
    calibration_seed : int
        First seed of the simulated records. The calibrated size is one draw: another seed
        shows the calibration's own scatter.
    compare : bool
        Simulate a reference at the estimated size and compare the spectra (Table 5 form).
    model : str
        Dynamic model for the simulations (``tehl-5dof``, ``dry-5dof``, ...).
    size_any_fault : bool
        Run the detector and sizing even when the diagnosis is not an outer-race fault.
    diagnose_options : dict, optional
        Extra keyword arguments of :func:`bearingdx.faults.diagnose` (band, prewhiten, ...).
    registry : Registry, optional
        Detector registry (default: discovered entry points + user plugin folder).
    progress, cancel
        Progress callback ``(fraction, message)`` and cancel event.
    """
    from .faults import diagnose

    warnings: list[str] = []
    report(progress, 0.0, "reading")
    sig, x, ch_name, file = load_input(path_or_signal, channel=channel, fs=fs)
    fs_used = sig.fs
    if rpm is not None:
        rpm_used, rpm_source = check_rpm(rpm), "given (--rpm)"
    elif sig.rpm is not None:
        rpm_used = check_rpm(sig.rpm)
        rpm_source = f"file metadata ({sig.metadata.get('rpm_source', 'rpm')})"
    else:
        raise ParameterError("the shaft speed is unknown: the file records no rpm; give it "
                             "with --rpm R (rev/min)")
    bname = bearing if bearing is not None else sig.metadata.get("bearing", DEFAULT_BEARING)
    brg = bname if isinstance(bname, Bearing) else get_bearing(str(bname))
    ff = fault_frequencies(brg, rpm_used)
    load_assumed = False
    if load_n is not None and not (math.isfinite(load_n) and load_n > 0):
        raise ParameterError(f"radial load must be a positive number of newtons, got {load_n}: "
                             "give --load-n F with F > 0")
    cal_settings = _CalibrationSettings.checked(calibration_sizes_mm, calibration_duration,
                                                calibration_replicates, calibration_seed)
    if load_n is None:
        meta_load = sig.metadata.get("radial_load_n")
        load_assumed = not meta_load
        load_n = float(meta_load) if meta_load else DEFAULT_LOAD_N
        if load_assumed:
            warnings.append(f"radial load not given: assumed {load_n:g} N (it sets the ball "
                            "deflection of the contact-loss exit and the simulations); give "
                            "--load-n")
    check_cancel(cancel)

    report(progress, 0.05, "diagnosing")
    dopts = dict(diagnose_options or {})
    diag = diagnose(x, fs_used, brg, rpm_used, **dopts)
    warnings += [f"diagnosis: {w}" for w in diag.warnings]
    check_cancel(cancel)

    reg = registry or default_registry()
    for f in reg.failures:
        warnings.append(f"detector plugin {f.name!r} disabled: {f.error}")
    dparams = dict(detector_params or {})
    depth = spall_depth_mm * 1e-3 if spall_depth_mm is not None else None
    options: dict[str, Any] = {
        "channel": ch_name, "bearing": brg.name, "load_n": load_n,
        "load_assumed": load_assumed, "detector": detector,
        "detector_params": dparams, "spall_depth_mm": spall_depth_mm, "regime": regime,
        "calibrate": calibrate, "compare": compare, "model": model,
        "size_any_fault": size_any_fault, "diagnose_options": dopts,
        "simulation_depth_mm": (depth or DEFAULT_SIM_DEPTH) * 1e3,
    }

    # the load sets the ball's contact deflection, hence the contact-loss exit (sizing)
    load_kw: dict[str, Any] = {"radial_load": load_n, "load_assumed": load_assumed}
    detections = None
    size = None
    comparison: Any = {"done": False, "reason": ""}
    reference = None
    reference_ses = None
    if diag.fault == "outer" or size_any_fault:
        report(progress, 0.15, f"detecting entry/exit ({detector})")
        det = reg.create(detector, **dparams)
        bpfo_meas = diag.detected_frequency_hz if diag.fault == "outer" else None
        ctx = DetectionContext.create(brg, rpm_used, measured_bpfo_hz=bpfo_meas,
                                      spall_depth=depth)
        try:
            detections = det.detect(x, fs_used, ctx)
        except ParameterError as exc:
            warnings.append(f"detector {detector}: {exc}")
            # no double impact measured: say so, with the bound this record could resolve
            size = size_from_interval(math.nan, bearing=brg, fs=fs_used, rpm=rpm_used,
                                      measured_bpfo_hz=bpfo_meas, depth=depth,
                                      regime=regime, resolved=False,  # type: ignore[arg-type]
                                      **load_kw)
        if detections is not None:
            warnings += [f"detector {detector}: {w}" for w in detections.warnings]
            period = detections.extra.get("period_s") if detections.extra else None
            if period and math.isfinite(period) and period > 0:
                bpfo_meas = 1.0 / period  # from the exit impulses: far finer than an SES bin
                options["bpfo_from"] = "exit-impulse timing"
            elif bpfo_meas:
                options["bpfo_from"] = "envelope-spectrum line"
            options["measured_bpfo_hz"] = bpfo_meas
            size = size_detections(detections, bearing=brg, fs=fs_used, rpm=rpm_used,
                                   measured_bpfo_hz=bpfo_meas, depth=depth,
                                   regime=regime, **load_kw)  # type: ignore[arg-type]
            why = ((detections.extra or {}).get("entry_rejected_reason")
                   or (detections.extra or {}).get("exit_rejected_reason"))
            if not size.resolvable and why:
                # say why no length is given, next to the bound, not only among the warnings
                size = replace(size, notes=size.notes + (f"not sized: {why}",))
                warnings.append(f"spall not sized (bound {size.min_resolvable * 1e3:.2f} mm): "
                                f"{why}")
            if calibrate and size.resolvable:
                check_cancel(cancel)
                report(progress, 0.3, "model calibration")
                # what the calibration starts from, next to what it gives
                options["geometric_size"] = {k: v for k, v in size.to_dict().items()
                                             if k in ("length_mm", "uncertainty_mm", "regime")}
                size = _calibrate(size, x, fs_used, brg, rpm_used, load_n, depth, model,
                                  det, detector, dparams, detections, reg, ctx,
                                  cal_settings, diag, options, warnings, progress, cancel)
            elif calibrate:
                warnings.append("model calibration skipped: the double impact is below "
                                "resolution")
    else:
        comparison["reason"] = f"no outer-race fault diagnosed ({diag.fault})"

    if compare and size is not None and size.resolvable and size.length:
        check_cancel(cancel)
        report(progress, 0.85, "simulating the reference")
        try:
            comparison, reference, reference_ses = _compare(
                x, fs_used, brg, rpm_used, load_n, size.length, depth, model, diag, ff)
        except Exception as exc:  # noqa: BLE001 - the comparison must not sink the analysis
            comparison = {"done": False, "reason": f"reference simulation failed: {exc}"}
    elif compare and not comparison.get("reason"):
        comparison["reason"] = "no spall size to simulate (not resolvable)"
    report(progress, 1.0, "done")
    return AnalysisResult(file, fs_used, rpm_used, rpm_source, brg, ff, diag, detections, size,
                          comparison, warnings, options, x, ch_name, reference, reference_ses,
                          _versions())


def _workers() -> int:
    """CPUs this process may use (its affinity where the OS tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return os.cpu_count() or 1


@dataclass(frozen=True)
class _CalibrationSettings:
    """What :func:`analyze` was asked for the model calibration (candidate sizes mm, s per
    simulated record, simulated records per size, first seed)."""

    sizes_mm: list[float] | None
    duration: float | None
    replicates: int
    seed: int

    @classmethod
    def checked(cls, sizes_mm, duration, replicates, seed) -> _CalibrationSettings:
        flags = {"replicates": "--calibration-replicates N", "seed": "--calibration-seed S"}
        problems = calibration_settings_problems(replicates, seed)
        if problems:
            raise ParameterError("; ".join(f"{msg}: give {flags[k]}"
                                           for k, msg in problems.items()))
        return cls(sizes_mm, duration, int(replicates), int(seed))


def _calibrate(size, x, fs, brg, rpm, load_n, depth, model, det, detector, dparams,
               detections, reg, ctx, settings: _CalibrationSettings, diag, options, warnings,
               progress, cancel) -> SpallSize:
    T = ctx.fault_period
    sizes_mm, duration = settings.sizes_mm, settings.duration
    if duration is None:
        duration = max(min(x.size / fs, 1.0), 30 * T)
    # the same detector with the bands it chose on the measured record, so every candidate
    # is measured the same way
    fixed = dict(dparams)
    for key in ("exit_band", "entry_band", "band", "smooth"):
        if key in detections.parameters and key in {p.name for p in det.parameters}:
            fixed.setdefault(key, detections.parameters[key])
    cal_det = reg.create(detector, **fixed)
    exit_band = detections.parameters.get("exit_band") or diag.band_hz
    slip = 0.0
    if options.get("measured_bpfo_hz"):
        slip = max(0.0, min(0.2, 1 - options["measured_bpfo_hz"] / ctx.fault_frequencies.bpfo))
    # the simulated records get the noise at which the model's record of the geometric size
    # shows the measured record's in-band impulse-to-floor ratio
    report(progress, 0.3, "model calibration: matching the record's noise")
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore")
        clean, _, _ = _simulator(brg, rpm, load_n, fs, duration, model, None, slip)(
            size.length, depth, settings.seed)
    snr = matched_snr_db(x, fs, tuple(exit_band), clean, seed=settings.seed)
    sim = _simulator(brg, rpm, load_n, fs, duration, model, snr, slip)
    lengths = (np.asarray(sizes_mm, dtype=float) * 1e-3 if sizes_mm else
               default_candidates(size.length, bearing=brg))
    sim_ctx = DetectionContext.create(brg, rpm, spall_depth=depth,
                                      measured_bpfo_hz=options.get("measured_bpfo_hz"))

    def measure(sx: np.ndarray, sfs: float) -> float:
        return cal_det.detect(sx, sfs, sim_ctx).dt_best

    def sub(frac: float, msg: str) -> None:
        report(progress, 0.3 + 0.5 * frac, msg)

    with _warnings.catch_warnings():
        # the simulator's own warnings (a candidate too short for fs, ...) concern the
        # simulated records, not this one
        _warnings.simplefilter("ignore")
        curve, info = robust_calibration_curve(measure, sim, lengths, depth, size.dt,
                                               detector=detector, seed=settings.seed,
                                               n_refine=0 if sizes_mm else 3,
                                               replicates=settings.replicates,
                                               coarse_replicates=settings.replicates,
                                               workers=_workers(), progress=sub,
                                               cancel=cancel)
    options.update(calibration_sizes_mm=(lengths * 1e3).tolist(), calibration_seed=settings.seed,
                   calibration_duration_s=duration, calibration_snr_db=snr,
                   calibration_slip=slip, calibration_refined_mm=info["refined_mm"],
                   calibration_verified_mm=info["verified_mm"],
                   calibration_replicates=info["replicates"],
                   calibration_coarse_replicates=info["coarse_replicates"],
                   calibration_rejected_mm=info["rejected_mm"],
                   calibration_off_kinematics_mm=info["off_kinematics_mm"],
                   calibration_censored_mm=info["censored_mm"],
                   calibration_points=[[a, b if math.isfinite(b) else None] for a, b in
                                       zip(info["points_mm"], info["points_dt_s"],
                                           strict=True)])
    if info["off_kinematics_mm"]:
        warnings.append("model calibration: " + str(len(info["off_kinematics_mm"]))
                        + " simulated run(s) at "
                        + ", ".join(f"{v:.2f}" for v in sorted(set(info["off_kinematics_mm"])))
                        + f" mm left out: the detector read them more than "
                        f"{KINEMATIC_TOLERANCE:.0%} from their own kinematic interval (a "
                        "failed detection on that simulated record)")
    if info["censored_mm"]:
        warnings.append("model calibration: simulated sizes "
                        + ", ".join(f"{v:.2f}" for v in sorted(info["censored_mm"]))
                        + f" mm left out: the detector measured fewer than "
                        f"{CALIBRATION_MIN_MEASURED:.0%} of their runs (it does not measure "
                        "that size at these conditions, and the runs it did measure are a "
                        "selection: those that cleared its gates, read long)")
    if info["rejected_mm"]:
        warnings.append("model calibration: simulated sizes "
                        + ", ".join(f"{v:.2f}" for v in info["rejected_mm"])
                        + " mm left out (their dt breaks the rise of dt with the length: a "
                        "failed detection on that simulated record)")
    scatter = info["replicate_dt_std_s"]
    options.update(calibration_replicate_dt_std_s=scatter if math.isfinite(scatter) else None)
    out = size_calibrated(size, curve, fs, depth=depth or DEFAULT_SIM_DEPTH,
                          ball_radius=brg.ball_diameter / 2, bearing=brg,
                          dt_scatter=scatter if math.isfinite(scatter) else None,
                          n_replicates=info["replicates"], measured_bracket=not sizes_mm)
    if not out.resolvable:
        warnings.append("model calibration: " + next(
            (n for n in out.notes if n.startswith("not sized:")), "not sized"))
    elif out.method != "model-calibrated":
        warnings.append("model calibration did not bracket the measured interval; the "
                        "geometric size is reported")
    return out


def _compare(x, fs, brg, rpm, load_n, length, depth, model, diag, ff):
    from .comparison import compare_spectra
    from .envelope import squared_envelope_spectrum

    duration = min(x.size / fs, 2.0)
    run = _simulator(brg, rpm, load_n, fs, duration, model, None, 0.0)
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore")
        ref, rfs, _ = run(length, depth, 7)
    band = tuple(diag.band_hz)
    f_m, a_m = diag.ses
    # the measured SES as the diagnosis computed it; the reference through the same band
    es = squared_envelope_spectrum(ref - ref.mean(), rfs, band,
                                   max_freq=float(f_m[-1]) if len(f_m) else None)
    cmp = compare_spectra(np.asarray(f_m), np.asarray(a_m), es.freq, es.amplitude, ff.bpfo,
                          rpm=rpm, size_mm=length * 1e3, model=model)
    return cmp, ref, (es.freq, es.amplitude)


def default_output_stem(path: str | Path) -> Path:
    p = Path(path)
    return p.with_suffix("")
