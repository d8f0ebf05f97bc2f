"""The detector protocol: how an entry (A) / exit (C) detector plugs into bearingdx.

A *detector* finds, for each ball pass over an outer-race spall, the entry event A (the
low-frequency de-stressing step as the ball leaves the leading edge) and the exit event C (the
broadband impulse as it strikes the trailing edge); physics notes section 2, diagnosis notes
"Entry/exit (A/C) detection". The interval t_C - t_A is what :mod:`bearingdx.sizing` turns into
a length (paper Eq. 32 and the geometric regimes).

Everything here is Qt-free. A detector is any object with

* ``name: str`` and ``description: str``,
* ``parameters: tuple[Parameter, ...]`` - typed, with defaults and units,
* ``detect(signal, fs, context) -> Detections``.

Detector classes are constructed with keyword parameters (``cls(**params)``), validated with
:func:`resolve_parameters`. See docs/plugins.md for how to write and register one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..bearings import Bearing
from ..errors import ParameterError
from ..kinematics import FaultFrequencies, fault_frequencies

_TYPES = {"float": float, "int": int, "bool": bool, "str": str, "floats": tuple}


@dataclass(frozen=True)
class Parameter:
    """One typed, documented detector parameter.

    Parameters
    ----------
    name : str
        Keyword used in ``Detector(**params)`` and on the command line.
    type : {"float", "int", "bool", "str", "floats"}
        Value type; ``floats`` is a tuple of floats (e.g. a band ``(low, high)`` or pick times).
    default : Any
        Value used when the caller gives none (``None`` = "decide from the context").
    unit : str
        Unit of the value in SI (``"Hz"``, ``"s"``, ``""``).
    description : str
        One line shown by ``bearingdx detectors``.
    minimum, maximum : float, optional
        Inclusive bounds for numbers (each element for ``floats``).
    choices : tuple, optional
        Allowed values for ``str`` parameters.
    """

    name: str
    type: str
    default: Any = None
    unit: str = ""
    description: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] | None = None

    def __post_init__(self) -> None:
        if self.type not in _TYPES:
            raise ValueError(f"parameter {self.name!r}: unknown type {self.type!r}")

    def validate(self, value: Any) -> Any:
        """Convert ``value`` to the parameter's type and check its bounds; ParameterError if not."""
        if value is None:
            return None
        where = f"detector parameter {self.name!r}"
        try:
            if self.type == "float":
                value = float(value)
            elif self.type == "int":
                if isinstance(value, float) and not value.is_integer():
                    raise ValueError
                value = int(value)
            elif self.type == "bool":
                if isinstance(value, str):
                    if value.lower() not in ("1", "0", "true", "false", "yes", "no"):
                        raise ValueError
                    value = value.lower() in ("1", "true", "yes")
                else:
                    value = bool(value)
            elif self.type == "str":
                value = str(value)
            else:
                if isinstance(value, str):
                    value = [v for v in value.replace(",", " ").split() if v]
                value = tuple(float(v) for v in np.atleast_1d(value))
        except (TypeError, ValueError):
            raise ParameterError(f"{where} must be of type {self.type}, got {value!r}") from None
        numbers = value if self.type == "floats" else (
            (value,) if self.type in ("float", "int") else ())
        for v in numbers:
            if not math.isfinite(v):
                raise ParameterError(f"{where} must be finite, got {v!r}")
            if self.minimum is not None and v < self.minimum:
                raise ParameterError(f"{where} must be >= {self.minimum:g} {self.unit}, got {v:g}")
            if self.maximum is not None and v > self.maximum:
                raise ParameterError(f"{where} must be <= {self.maximum:g} {self.unit}, got {v:g}")
        if self.choices is not None and value not in self.choices:
            raise ParameterError(
                f"{where} must be one of {', '.join(map(str, self.choices))}, got {value!r}")
        return value

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "type": self.type, "default": self.default, "unit": self.unit,
            "description": self.description, "minimum": self.minimum, "maximum": self.maximum,
            "choices": list(self.choices) if self.choices is not None else None,
        }


def resolve_parameters(spec: Sequence[Parameter], given: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults of ``spec`` overridden by ``given`` (validated); unknown names are an error."""
    names = {p.name: p for p in spec}
    unknown = sorted(set(given) - set(names))
    if unknown:
        raise ParameterError(
            f"unknown detector parameter(s) {', '.join(unknown)}; known: "
            f"{', '.join(names) or 'none'}")
    out = {p.name: p.validate(p.default) for p in spec}
    for key, value in given.items():
        out[key] = names[key].validate(value)
    return out


@dataclass(frozen=True)
class DetectionContext:
    """What a detector may know about the measurement besides the samples.

    Parameters
    ----------
    bearing : Bearing
        Geometry (for the ball radius, race radius, fault frequencies).
    rpm : float
        Shaft speed in rev/min (nominal or measured).
    fault_frequencies : FaultFrequencies
        Kinematic fault frequencies at ``rpm`` (Hz).
    fault_period : float
        Time between successive ball passes over the spall, s: 1 / BPFO, preferably the
        *measured* BPFO (which includes slip).
    band_hz : tuple of float, optional
        Demodulation band (low, high) in Hz for the exit impulse, e.g. from the kurtogram.
    entry_band_hz : tuple of float, optional
        Band for the low-frequency entry step; the detector chooses one when None.
    spall_depth : float, optional
        Spall depth in m (decides the bridged / bottoming regime in sizing).
    measured_bpfo_hz : float, optional
        The BPFO line found in the envelope spectrum (Hz), when the diagnosis found one.
    extra : mapping
        Anything else a plugin wants (documented by the plugin).
    """

    bearing: Bearing
    rpm: float
    fault_frequencies: FaultFrequencies
    fault_period: float
    band_hz: tuple[float, float] | None = None
    entry_band_hz: tuple[float, float] | None = None
    spall_depth: float | None = None
    measured_bpfo_hz: float | None = None
    extra: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def create(cls, bearing: Bearing, rpm: float, *, measured_bpfo_hz: float | None = None,
               band_hz: tuple[float, float] | None = None,
               entry_band_hz: tuple[float, float] | None = None,
               spall_depth: float | None = None, **extra: Any) -> DetectionContext:
        """Build a context from a bearing and speed; the fault period is 1 / BPFO (measured
        BPFO when given, else kinematic)."""
        ff = fault_frequencies(bearing, rpm)
        bpfo = measured_bpfo_hz if measured_bpfo_hz else ff.bpfo
        if not bpfo > 0:
            raise ParameterError(f"BPFO must be positive, got {bpfo}")
        return cls(bearing, float(rpm), ff, 1.0 / bpfo,
                   tuple(band_hz) if band_hz is not None else None,
                   tuple(entry_band_hz) if entry_band_hz is not None else None,
                   spall_depth, measured_bpfo_hz, dict(extra))


@dataclass(frozen=True, eq=False)
class Detections:
    """Per-pass entry and exit times found by a detector.

    Parameters
    ----------
    detector : str
        Name of the detector that produced them.
    t_entry, t_exit : ndarray, shape (n,)
        Entry (A) and exit (C) instants of each ball pass, s from the first sample.
        NaN where a pass's event could not be picked.
    confidence : ndarray, shape (n,)
        Per-pass confidence in [0, 1].
    dt_estimate : float, optional
        The detector's own best estimate of t_C - t_A (s), e.g. from the synchronous average;
        the median of the per-pass intervals when None.
    dt_stderr : float, optional
        Standard error of ``dt_estimate`` (s) when the detector knows it better than the
        per-pass spread / sqrt(n) (e.g. from independent record blocks).
    dt_systematic : float, optional
        1-sigma uncertainty of ``dt_estimate`` (s) that more passes do not reduce, when the
        detector knows it: e.g. the band-limit ambiguity of its onset rule
        (:func:`bearingdx.detectors.onset_lead`). Sizing adds it as its own component.
    dt_resolution : float, optional
        Shortest entry-exit interval (s) the detector can tell from a single impact in this
        record, when it knows it (the robust detector: its entry band's limit, whether or
        not it resolved the entry). Sizing reports the spall length of that interval as the
        record's resolution bound when it exceeds the sampling limit.
    parameters : mapping
        Every parameter value used (defaults included), for the output's provenance.
    warnings : tuple of str
        Anything the user should know (few passes, bands chosen automatically, ...).
    extra : mapping
        Detector-specific diagnostics (e.g. the averaged waveform) for plots.
    """

    detector: str
    t_entry: np.ndarray
    t_exit: np.ndarray
    confidence: np.ndarray
    dt_estimate: float | None = None
    dt_stderr: float | None = None
    dt_systematic: float | None = None
    dt_resolution: float | None = None
    parameters: Mapping[str, Any] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        te = np.asarray(self.t_entry, dtype=float).ravel()
        tx = np.asarray(self.t_exit, dtype=float).ravel()
        c = np.asarray(self.confidence, dtype=float).ravel()
        if not (te.shape == tx.shape == c.shape):
            raise ParameterError(
                f"detections need as many entries, exits and confidences "
                f"(got {te.size}, {tx.size}, {c.size})")
        object.__setattr__(self, "t_entry", te)
        object.__setattr__(self, "t_exit", tx)
        object.__setattr__(self, "confidence", np.clip(c, 0.0, 1.0))
        object.__setattr__(self, "warnings", tuple(self.warnings))

    @property
    def n_passes(self) -> int:
        """Passes with both events picked."""
        return int(np.count_nonzero(np.isfinite(self.dt)))

    @property
    def dt(self) -> np.ndarray:
        """Per-pass intervals t_C - t_A in s (NaN where not picked)."""
        return self.t_exit - self.t_entry

    @property
    def valid_dt(self) -> np.ndarray:
        d = self.dt
        return d[np.isfinite(d)]

    @property
    def dt_median(self) -> float:
        d = self.valid_dt
        return float(np.median(d)) if d.size else math.nan

    @property
    def dt_std(self) -> float:
        """Pass-to-pass standard deviation (s); 0 for a single pass."""
        d = self.valid_dt
        return float(np.std(d, ddof=1)) if d.size > 1 else (0.0 if d.size else math.nan)

    @property
    def dt_mad(self) -> float:
        """Normalised median absolute deviation (1.4826 MAD, s): a robust spread."""
        d = self.valid_dt
        return float(1.4826 * np.median(np.abs(d - np.median(d)))) if d.size else math.nan

    @property
    def dt_best(self) -> float:
        """``dt_estimate`` if the detector gave one, else the median per-pass interval (s)."""
        if self.dt_estimate is not None and math.isfinite(self.dt_estimate):
            return float(self.dt_estimate)
        return self.dt_median

    @property
    def dt_standard_error(self) -> float:
        """Standard error of :attr:`dt_best` (s): the detector's own, else spread / sqrt(n)."""
        if self.dt_stderr is not None and math.isfinite(self.dt_stderr):
            return float(self.dt_stderr)
        n = self.n_passes
        return self.dt_std / math.sqrt(n) if n > 1 else math.nan

    @property
    def mean_confidence(self) -> float:
        ok = np.isfinite(self.dt)
        return float(np.mean(self.confidence[ok])) if ok.any() else 0.0

    def to_dict(self, max_passes: int | None = None) -> dict[str, Any]:
        """JSON-ready summary (times in s); ``max_passes`` truncates the per-pass lists."""
        sl = slice(None) if max_passes is None else slice(0, max_passes)
        return {
            "detector": self.detector,
            "n_passes": self.n_passes,
            "t_entry_s": self.t_entry[sl].tolist(),
            "t_exit_s": self.t_exit[sl].tolist(),
            "confidence": self.confidence[sl].tolist(),
            "dt_median_s": self.dt_median,
            "dt_std_s": self.dt_std,
            "dt_mad_s": self.dt_mad,
            "dt_estimate_s": self.dt_best,
            "dt_stderr_s": self.dt_standard_error,
            "dt_systematic_s": self.dt_systematic,
            "dt_resolution_s": self.dt_resolution,
            "parameters": dict(self.parameters),
            "warnings": list(self.warnings),
        }


@runtime_checkable
class Detector(Protocol):
    """What bearingdx calls. Implementations are usually classes taking ``**params``."""

    name: str
    description: str
    parameters: tuple[Parameter, ...]

    def detect(self, signal: np.ndarray, fs: float, context: DetectionContext) -> Detections:
        """Find the entry and exit instants of each ball pass in ``signal`` (sampled at ``fs``
        Hz)."""
        ...


class DetectorBase:
    """Convenience base: stores validated parameters in ``self.params``.

    Subclasses set ``name``, ``description``, ``parameters`` and implement ``detect``.
    """

    name: str = ""
    description: str = ""
    parameters: tuple[Parameter, ...] = ()

    def __init__(self, **params: Any) -> None:
        self.params = resolve_parameters(self.parameters, params)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({args})"


def check_input(signal: np.ndarray, fs: float, context: DetectionContext,
                min_periods: float = 2.0) -> np.ndarray:
    """Common validation of detector input: a finite 1-D float array covering a few periods."""
    x = np.asarray(signal, dtype=np.float64)
    if x.ndim != 1:
        raise ParameterError(f"a detector needs one channel (1-D samples), got shape {x.shape}")
    if not (math.isfinite(fs) and fs > 0):
        raise ParameterError(f"sampling rate must be positive, got {fs}")
    if not np.all(np.isfinite(x)):
        raise ParameterError("the signal holds NaN or infinite samples")
    need = min_periods * context.fault_period * fs
    if x.size < need:
        raise ParameterError(
            f"the signal has {x.size} samples ({x.size / fs:.3g} s) but a detector needs at "
            f"least {min_periods:g} fault periods ({need / fs:.3g} s)")
    return x
