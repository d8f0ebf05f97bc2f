"""Spall sizing from the entry-exit interval, with an uncertainty and a resolution bound.

Two methods:

* ``geometric`` - the paper's Eq. 32, L = 2 r_0 sin(omega_c dt / 2) (``trailing-edge``), or the
  regimes of :func:`bearingdx.spall.length_from_interval`: ``contact-loss`` (the ball leaves
  the raceway where its path drops by its contact deflection delta and re-contacts
  e_c = sqrt(2 r_b delta - delta^2) before the trailing edge; docs/physics/double-impact.md),
  ``bridged`` (physics notes section 2: exit at mid-spall, L = 2 r_0 sin(omega_c dt)) and
  ``bottoming`` (exit x_b before the trailing edge, for a given depth). ``auto`` is
  ``contact-loss`` when the ball deflection can be computed (a radial or ball load, or an
  explicit deflection, is given; delta = the ring approach at the spall with that ball
  unloaded, :func:`bearingdx.spall.recontact_deflection`); otherwise the regime the notes
  imply for the depth, ``bridged`` without a depth, and the notes say so.
* ``model-calibrated`` - simulate the measured conditions over candidate sizes, run the *same*
  detector on each simulated record, and invert the resulting dt(L) curve (on its monotone
  piece: a robust Theil-Sen line through the points next to the solution, PCHIP where the
  piece has only two points). This absorbs every bias the detector and the physics share (finite
  unloading distance at the entry, band smearing, damping delays).

The cage speed comes from the measured BPFO when available (omega_c = 2 pi BPFO_measured / Z,
which includes slip), else from the rpm (kinematic FTF, paper section 3.2).

Uncertainty (1 sigma, m): the root-sum-square of the pass-to-pass statistical error
(std / sqrt(n), or the detector's own standard error), the sampling resolution (two events
each quantised to 1/fs: 1/(fs sqrt 6) in dt) and the cage-speed uncertainty, all mapped through
dL/d(dt). When dt is below ``min_resolvable_samples`` / fs, or the detector found no entry,
the result is "below resolution" with the bound ``min_resolvable`` and no length: never an
invented number.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .bearings import Bearing
from .errors import ParameterError
from .kinematics import fault_frequencies
from .progress import ProgressCallback, check_cancel, report
from .spall import (
    ball_deflection,
    contact_loss_offset,
    length_from_interval,
    loses_contact,
    max_bridged_length,
    physical_regime,
    recontact_deflection,
    spall_ball_load,
)

RegimeChoice = Literal["auto", "trailing-edge", "bridged", "bottoming", "contact-loss"]

#: Fewest samples between entry and exit that count as a resolved double impact (diagnosis
#: brief "fewer than ~2-3 samples"; physics notes section 2 puts the practical limit at
#: 1.2-2.4 mm at 12 kHz for CWRU-like speeds, i.e. 4-8 samples bridged).
MIN_RESOLVABLE_SAMPLES = 3.0


@dataclass(frozen=True)
class SpallSize:
    """A spall length estimate (SI inside; :meth:`to_dict` gives mm).

    ``length`` and ``uncertainty`` are None when ``resolvable`` is False; ``min_resolvable``
    is then the smallest length this record could have resolved.
    """

    length: float | None
    uncertainty: float | None
    regime: str
    method: str
    resolvable: bool
    min_resolvable: float
    dt: float
    dt_stderr: float
    omega_cage: float
    cage_source: str
    components: dict[str, float] = field(default_factory=dict)
    spread: float | None = None
    notes: tuple[str, ...] = ()
    calibration: dict[str, Any] | None = None
    exit_model: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        def mm(v: float | None) -> float | None:
            return None if v is None or not math.isfinite(v) else v * 1e3

        return {
            "length_mm": mm(self.length),
            "uncertainty_mm": mm(self.uncertainty),
            "regime": self.regime,
            "method": self.method,
            "resolvable": self.resolvable,
            "min_resolvable_mm": mm(self.min_resolvable),
            "dt_s": self.dt if math.isfinite(self.dt) else None,
            "dt_stderr_s": self.dt_stderr if math.isfinite(self.dt_stderr) else None,
            "omega_cage_rad_s": self.omega_cage,
            "cage_speed_from": self.cage_source,
            "uncertainty_components_mm": {k: mm(v) for k, v in self.components.items()},
            "pass_spread_mm": mm(self.spread),
            "notes": list(self.notes),
            "calibration": self.calibration,
            "exit_model": self.exit_model,
        }


def cage_speed(bearing: Bearing, rpm: float | None, measured_bpfo_hz: float | None = None
               ) -> tuple[float, str]:
    """omega_c in rad/s: 2 pi BPFO_measured / Z (includes slip) when a BPFO line was
    measured, else the kinematic cage speed at ``rpm``. Returns (omega_c, source)."""
    if measured_bpfo_hz is not None and measured_bpfo_hz > 0:
        return 2 * math.pi * measured_bpfo_hz / bearing.n_balls, "measured BPFO"
    if rpm is None:
        raise ParameterError("sizing needs the shaft speed (--rpm) or a measured BPFO")
    return 2 * math.pi * fault_frequencies(bearing, rpm).ftf, "rpm (kinematic, no slip)"


@dataclass(frozen=True)
class ExitDeflection:
    """The ball contact deflection the ``contact-loss`` regime uses, with its provenance.

    ``deflection`` (m) is the one used; ``loaded_deflection`` (m) the Hertz approach of the
    ball at ``ball_load`` (N); ``radial_load`` (N) the bearing load it follows from (None when
    only a deflection was given); ``source`` says where each came from.
    """

    deflection: float
    loaded_deflection: float | None
    ball_load: float | None
    radial_load: float | None
    source: str
    load_assumed: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {"deflection_um": self.deflection * 1e6,
                "loaded_deflection_um": (None if self.loaded_deflection is None
                                         else self.loaded_deflection * 1e6),
                "ball_load_n": self.ball_load, "radial_load_n": self.radial_load,
                "source": self.source, "load_assumed": self.load_assumed}


def exit_deflection(bearing: Bearing, *, radial_load: float | None = None,
                    ball_load: float | None = None, deflection: float | None = None,
                    load_assumed: bool = False) -> ExitDeflection | None:
    """The contact deflection (m) of the ball at the spall for the ``contact-loss`` regime.

    An explicit ``deflection`` (m) wins. Otherwise, from the bearing's ``radial_load`` (N), or
    from ``ball_load`` (N, the spall ball's load; the radial load giving that Q_max is found
    first): the ring approach at the load-zone centre with that ball unloaded,
    :func:`bearingdx.spall.recontact_deflection` - where the ball's path re-enters the gap
    after the contact loss (docs/physics/double-impact.md; the loaded Hertz approach
    :func:`bearingdx.spall.ball_deflection` at Q_max is kept for reference). The spall is
    assumed in the load-zone centre. None when nothing is given.
    """
    if deflection is not None:
        if not (math.isfinite(deflection) and deflection >= 0):
            raise ParameterError(f"contact deflection must be a non-negative length in m, got "
                                 f"{deflection}")
        return ExitDeflection(float(deflection), None, None, None, "given")
    if radial_load is None and ball_load is None:
        return None
    if radial_load is not None:
        if not (math.isfinite(radial_load) and radial_load > 0):
            raise ParameterError(f"radial load must be a positive force in N, got "
                                 f"{radial_load} (give it in N, e.g. --load-n 500)")
        fr = float(radial_load)
        q = spall_ball_load(bearing, fr)
        src = "assumed default, not measured" if load_assumed else "given"
    else:
        from scipy.optimize import brentq

        if not (math.isfinite(ball_load) and ball_load > 0):  # type: ignore[arg-type]
            raise ParameterError(f"ball load must be a positive force in N, got {ball_load}")
        q = float(ball_load)  # type: ignore[arg-type]
        hi = q
        while spall_ball_load(bearing, hi) < q:
            hi *= 2.0
        fr = float(brentq(lambda f: spall_ball_load(bearing, f) - q, 1e-9 * q, hi,
                          rtol=1e-12))
        src = ("implied by an assumed default ball load, not measured" if load_assumed
               else "implied by the given ball load")
    return ExitDeflection(recontact_deflection(bearing, fr), ball_deflection(bearing, q), q,
                          fr, src, load_assumed)


def _resolve_regime(regime: RegimeChoice, depth: float | None, ball_radius: float,
                    notes: list[str], exit_def: ExitDeflection | None = None) -> str:
    if regime == "bottoming" and depth is None:
        raise ParameterError("the bottoming regime needs the spall depth (--spall-depth-mm)")
    if regime == "contact-loss" and exit_def is None:
        raise ParameterError("the contact-loss regime needs the ball's contact deflection: "
                             "give the radial load (radial_load=, N) or the deflection")
    if regime in ("auto", "contact-loss") and exit_def is not None:
        if regime == "auto":
            notes.append("exit regime contact-loss (auto, since the ball's contact deflection "
                         "is known)")
        if depth is None:
            notes.append("spall depth unknown: assumed deeper than the ball's contact "
                         f"deflection ({exit_def.deflection * 1e6:.3g} um), all this regime "
                         "needs")
        return "contact-loss"
    if regime == "auto":
        notes.append("no load given: the exit regime ignores the ball's contact deflection "
                     "(physics notes section 2); give the radial load for the contact-loss "
                     "regime")
    if regime == "auto" and depth is None:
        notes.append("spall depth unknown: assumed the bridged regime (exit at mid-spall); "
                     "give --spall-depth-mm to allow the bottoming regime")
        return "bridged"
    return regime


def length_for(dt: float, omega_c: float, bearing: Bearing, depth: float | None,
               regime: str, deflection: float | None = None) -> tuple[float, str]:
    """Length (m) and regime used for interval ``dt`` (s); thin wrapper of
    :func:`bearingdx.spall.length_from_interval` (``deflection`` in m, for
    ``contact-loss``)."""
    rb = bearing.ball_diameter / 2
    return length_from_interval(dt, omega_c, bearing.outer_race_radius, depth, rb,
                                regime, deflection=deflection)  # type: ignore[arg-type]


def min_resolvable_length(fs: float, omega_c: float, bearing: Bearing, depth: float | None,
                          regime: str, samples: float = MIN_RESOLVABLE_SAMPLES,
                          deflection: float | None = None) -> float:
    """Shortest spall (m) whose entry-exit interval spans ``samples`` samples at ``fs``
    (``deflection``, m, for the ``contact-loss`` regime)."""
    return length_for(samples / fs, omega_c, bearing, depth, regime, deflection)[0]


def size_from_interval(
    dt: float,
    *,
    bearing: Bearing,
    fs: float,
    rpm: float | None = None,
    measured_bpfo_hz: float | None = None,
    depth: float | None = None,
    regime: RegimeChoice = "auto",
    dt_stderr: float | None = None,
    dt_spread: float | None = None,
    dt_systematic: float | None = None,
    speed_uncertainty: float | None = None,
    min_resolvable_samples: float = MIN_RESOLVABLE_SAMPLES,
    dt_resolution: float | None = None,
    resolved: bool = True,
    radial_load: float | None = None,
    ball_load: float | None = None,
    deflection: float | None = None,
    load_assumed: bool = False,
) -> SpallSize:
    """Geometric sizing of an entry-exit interval (paper Eq. 32 and physics notes section 2).

    Parameters
    ----------
    dt : float
        t_C - t_A in s (NaN when the detector resolved no entry).
    bearing : Bearing
        Geometry (outer race radius r_0, ball radius).
    fs : float
        Sampling rate in Hz (resolution).
    rpm, measured_bpfo_hz : float, optional
        Cage speed source; the measured BPFO wins.
    depth : float, optional
        Spall depth in m (needed for the bottoming regime).
    regime : {"auto", "contact-loss", "trailing-edge", "bridged", "bottoming"}
        ``auto`` = ``contact-loss`` when a load or deflection is given, else the notes'
        bridged / bottoming regime for ``depth``; ``trailing-edge`` = the paper's Eq. 32.
    dt_stderr : float, optional
        Standard error of dt (s): pass spread / sqrt(n) or the detector's own.
    dt_spread : float, optional
        Pass-to-pass standard deviation of dt (s), reported as a length spread.
    dt_systematic : float, optional
        1-sigma uncertainty of dt (s) that more passes do not reduce (the detector's onset
        rule, :attr:`~bearingdx.detectors.Detections.dt_systematic`): the component
        ``onset``.
    speed_uncertainty : float, optional
        Relative 1-sigma uncertainty of omega_c; default 0.2 % with a measured BPFO (line
        interpolation) and 1 % from the rpm alone (unknown slip of 1-3 %, Randall & Antoni).
    min_resolvable_samples : float
        Fewest samples of dt counted as resolved.
    dt_resolution : float, optional
        Shortest interval (s) the detector resolves in this record
        (:attr:`~bearingdx.detectors.Detections.dt_resolution`); when longer than
        ``min_resolvable_samples`` / fs, the bound ``min_resolvable`` is the length of this
        interval (and a note says so).
    resolved : bool
        False when the detector itself found no separate entry event.
    radial_load : float, optional
        Radial load on the bearing, N: gives the spall ball's contact deflection
        (:func:`exit_deflection`) and so the ``contact-loss`` regime.
    ball_load : float, optional
        The spall ball's load, N (instead of ``radial_load``).
    deflection : float, optional
        The ball's contact deflection itself, m (overrides the loads).
    load_assumed : bool
        The load is a default, not a measurement: said in the notes.
    """
    notes: list[str] = []
    omega_c, source = cage_speed(bearing, rpm, measured_bpfo_hz)
    if speed_uncertainty is None:
        speed_uncertainty = 0.002 if source == "measured BPFO" else 0.01
    rb = bearing.ball_diameter / 2
    exit_def = exit_deflection(bearing, radial_load=radial_load, ball_load=ball_load,
                               deflection=deflection, load_assumed=load_assumed)
    reg = _resolve_regime(regime, depth, rb, notes, exit_def)
    dfl = exit_def.deflection if exit_def is not None and reg == "contact-loss" else None
    exit_model = None
    if dfl is not None:
        assert exit_def is not None
        ec = contact_loss_offset(dfl, rb)
        exit_model = {**exit_def.to_dict(), "recontact_offset_mm": ec * 1e3}
        if exit_def.radial_load is not None:
            notes.append(
                f"contact deflection {dfl * 1e6:.3g} um: ring approach at the load-zone centre "
                f"with the spall ball unloaded, radial load {exit_def.radial_load:.4g} N "
                f"({exit_def.source}{': an assumption' if load_assumed else ''}), ball load "
                f"{exit_def.ball_load:.4g} N (loaded Hertz approach "
                f"{exit_def.loaded_deflection * 1e6:.3g} um); re-contact "  # type: ignore[operator]
                f"{ec * 1e3:.3g} mm before the trailing edge")
        else:
            notes.append(f"contact deflection {dfl * 1e6:.3g} um (given): re-contact "
                         f"{ec * 1e3:.3g} mm before the trailing edge")
    bound_regime = "bridged" if reg == "bottoming" else reg
    bound = min_resolvable_length(fs, omega_c, bearing, depth, bound_regime,
                                  min_resolvable_samples, dfl)
    if dt_resolution is not None and math.isfinite(dt_resolution) and \
            dt_resolution > min_resolvable_samples / fs:
        sampled = bound
        bound = length_for(dt_resolution, omega_c, bearing, depth, bound_regime, dfl)[0]
        notes.append(f"resolution bound {bound * 1e3:.3g} mm: the detector resolves entry-exit "
                     f"intervals from {dt_resolution * 1e3:.3g} ms in this record (sampling "
                     f"alone, {min_resolvable_samples:g} samples: {sampled * 1e3:.3g} mm)")
    stderr = float(dt_stderr) if dt_stderr is not None and math.isfinite(dt_stderr) else 0.0
    ok = resolved and math.isfinite(dt) and dt >= min_resolvable_samples / fs
    if not ok:
        if math.isfinite(dt) and dt > 0:
            notes.append(f"entry-exit interval {dt * 1e3:.3g} ms is below "
                         f"{min_resolvable_samples:g} samples at {fs:g} Hz")
        else:
            notes.append("no separate entry event was found")
        return SpallSize(None, None, reg, "geometric", False, bound, dt, stderr, omega_c,
                         source, notes=tuple(notes), exit_model=exit_model)
    length, used = length_for(dt, omega_c, bearing, depth, reg, dfl)
    if used == "contact-loss":
        assert dfl is not None
        if not loses_contact(length, depth, rb, dfl):
            notes.append("the ball keeps contact over a spall this size: exit at the kink of "
                         "its path (" + ("mid-spall" if depth is None
                                         or length < max_bridged_length(depth, rb)
                                         else "x_b before the trailing edge") + ")")
    elif regime == "auto" and depth is not None:
        implied = physical_regime(length, depth, rb)
        if implied != used:  # cannot happen with length_from_interval's auto logic; guard
            notes.append(f"regime check: {used} used but {implied} implied")
    # map the dt uncertainties through dL/d(dt)
    h = max(1e-3 * dt, 1e-9)
    try:
        dldt = (length_for(dt + h, omega_c, bearing, depth, used, dfl)[0]
                - length_for(max(dt - h, 1e-12), omega_c, bearing, depth, used, dfl)[0]
                ) / (2 * h)
    except ParameterError:
        dldt = length / dt
    comp = {
        "statistical": abs(dldt) * stderr,
        "sampling": abs(dldt) / (fs * math.sqrt(6.0)),
        "speed": abs(dldt) * dt * speed_uncertainty,  # L depends on omega_c dt
    }
    if dt_systematic is not None and math.isfinite(dt_systematic):
        comp["onset"] = abs(dldt) * dt_systematic
    if used == "contact-loss" and exit_def is not None and exit_def.radial_load is not None:
        comp.update(_exit_model_components(dt, omega_c, bearing, depth, exit_def))
    unc = math.sqrt(sum(v * v for v in comp.values()))
    spread = abs(dldt) * dt_spread if dt_spread is not None and math.isfinite(dt_spread) else None
    if used == "bridged" and depth is not None and length >= max_bridged_length(depth, rb):
        notes.append("bridged length exceeds the bridging limit for this depth")
    return SpallSize(length, unc, used, "geometric", True, bound, dt, stderr, omega_c, source,
                     comp, spread, tuple(notes), exit_model=exit_model)


#: Factor by which an assumed (default) load may be wrong, for its uncertainty component.
ASSUMED_LOAD_FACTOR = 2.0


def _exit_model_components(dt: float, omega_c: float, bearing: Bearing, depth: float | None,
                           exit_def: ExitDeflection) -> dict[str, float]:
    """1-sigma length uncertainties (m) of the contact-loss exit model.

    ``contact_deflection``: half the difference between the lengths with the unloaded ring
    approach (shaft settled) and the loaded Hertz approach (shaft that has not moved at all),
    the two limits of the re-contact gap (docs/physics/double-impact.md). ``assumed_load``
    (only with ``load_assumed``): half the length range for the load x/ ASSUMED_LOAD_FACTOR.
    """
    out: dict[str, float] = {}
    fr = exit_def.radial_load
    assert fr is not None

    def L(defl: float) -> float:
        return length_for(dt, omega_c, bearing, depth, "contact-loss", defl)[0]

    if exit_def.loaded_deflection is not None:
        out["contact_deflection"] = 0.5 * abs(L(exit_def.deflection)
                                              - L(exit_def.loaded_deflection))
    if exit_def.load_assumed:
        lo = L(recontact_deflection(bearing, fr / ASSUMED_LOAD_FACTOR))
        hi = L(recontact_deflection(bearing, fr * ASSUMED_LOAD_FACTOR))
        out["assumed_load"] = 0.5 * abs(hi - lo)
    return out


def size_detections(detections: Any, **kwargs: Any) -> SpallSize:
    """:func:`size_from_interval` fed from a :class:`~bearingdx.detectors.Detections`."""
    dt = detections.dt_best
    return size_from_interval(dt, dt_stderr=detections.dt_standard_error,
                              dt_spread=detections.dt_std,
                              dt_systematic=getattr(detections, "dt_systematic", None),
                              dt_resolution=getattr(detections, "dt_resolution", None),
                              resolved=math.isfinite(dt), **kwargs)


# --- model-calibrated sizing -------------------------------------------------------------

#: ``simulator(length_m, depth_m, seed) -> (samples, fs)`` for one candidate size, or
#: ``(samples, fs, kinematic_dt_s)`` with the simulated record's own entry-to-exit-impulse
#: interval (:attr:`bearingdx.simulate.Events.impulse_intervals`, median), which lets the
#: calibration tell a failed detection on that record from a detector bias.
Simulator = Callable[[float, float | None, int],
                     tuple[np.ndarray, float] | tuple[np.ndarray, float, float]]

#: A detection on a simulated calibration record further than this fraction from that
#: record's own kinematic interval is a failed detection (it locked on another event), not
#: a bias the calibration should carry over: three times the 10 % accuracy aimed at. On the
#: 1966 simulated calibration runs of the model campaign (seeds 0-15, clean 0-1) the
#: detections are off their kinematic intervals by 3.0 / 10.4 / 15.6 / 60.9 % (median /
#: 90th / 95th / 99th percentile); 2.9 % of the runs lie beyond 30 %, where the tail is
#: failures (docs/diagnosis.md, "Fourth round").
KINEMATIC_TOLERANCE = 0.3

#: Simulated records per calibration length (coarse and refined; was 3): with 5 the
#: calibrated size's seed-to-seed scatter on model records fell from 0.77 to 0.45 % sd
#: (median of 10 records; docs/diagnosis.md, "Fifth round").
CALIBRATION_REPLICATES = 5
#: Least fraction of a calibration length's simulated runs the detector must measure for the
#: length to be a point of the curve. Near the detector's resolution at a record's conditions
#: most runs are refused; the few that pass are those whose entry read early or exit late
#: (the ones that cleared the resolution gate), so their dt is not the detector's typical
#: reading at that length but a selected, long one (docs/diagnosis.md, "Eleventh round").
CALIBRATION_MIN_MEASURED = 0.5
#: First seed of the calibration's simulated records (analyze, the GUI's default).
DEFAULT_CALIBRATION_SEED = 1000
#: Most simulated records per calibration length a user may ask for.
MAX_CALIBRATION_REPLICATES = 50


def calibration_settings_problems(replicates: Any, seed: Any) -> dict[str, str]:
    """Why ``replicates`` (simulated records per calibration length) or ``seed`` (first
    simulation seed) cannot be used, keyed by ``"replicates"`` / ``"seed"``; empty when
    both can."""
    def whole(v: Any) -> bool:
        return isinstance(v, (int, np.integer)) and not isinstance(v, bool)

    problems = {}
    if not (whole(replicates) and 1 <= replicates <= MAX_CALIBRATION_REPLICATES):
        problems["replicates"] = (f"calibration replicates must be a whole number "
                                  f"1-{MAX_CALIBRATION_REPLICATES}, got {replicates!r}")
    if not (whole(seed) and seed >= 0):
        problems["seed"] = f"calibration seed must be a whole number >= 0, got {seed!r}"
    return problems


@dataclass(frozen=True)
class CalibrationCurve:
    """dt(L) measured by a detector on simulated records; ``kinematic_dt`` (s, NaN where the
    simulator did not give it) each record's own kinematic interval and ``off_kinematics``
    where the detection was dropped for lying more than :data:`KINEMATIC_TOLERANCE` from it
    (its ``dt`` is then NaN)."""

    lengths: np.ndarray
    dt: np.ndarray
    detector: str
    kinematic_dt: np.ndarray | None = None
    off_kinematics: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "lengths_mm": (self.lengths * 1e3).tolist(),
            "dt_s": [None if not math.isfinite(v) else float(v) for v in self.dt],
            "detector": self.detector}
        if self.kinematic_dt is not None:
            out["kinematic_dt_s"] = [None if not math.isfinite(v) else float(v)
                                     for v in self.kinematic_dt]
        return out

    def solutions(self, dt: float) -> list[tuple[float, float]]:
        """Every (length, dL/d(dt)) where the piecewise-linear dt(L) crosses ``dt`` on a
        rising segment (a longer spall cannot give a shorter interval: a falling segment
        means a failed detection on one of the simulated records, not a solution)."""
        ok = np.isfinite(self.dt)
        L, d = self.lengths[ok], self.dt[ok]
        order = np.argsort(L)
        L, d = L[order], d[order]
        out = []
        for i in range(L.size - 1):
            d0, d1 = d[i], d[i + 1]
            if not (d0 < d1 and d0 <= dt <= d1):
                continue
            frac = (dt - d0) / (d1 - d0)
            out.append((float(L[i] + frac * (L[i + 1] - L[i])),
                        float((L[i + 1] - L[i]) / (d1 - d0))))
        return out

    def chains(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The curve's monotone pieces: maximal runs of consecutive (by length) finite points
        whose dt rises strictly, as (lengths, dt) arrays of at least two points. A longer
        spall cannot give a shorter interval (physics notes section 2), so a fall between
        two points means one of them is a failed simulated detection: the inversion never
        interpolates across it."""
        ok = np.isfinite(self.dt) & np.isfinite(self.lengths)
        L, d = self.lengths[ok], self.dt[ok]
        order = np.argsort(L, kind="stable")
        L, d = L[order], d[order]
        out: list[tuple[np.ndarray, np.ndarray]] = []
        start = 0
        for i in range(1, L.size + 1):
            if i == L.size or not d[i] > d[i - 1]:
                if i - start >= 2:
                    out.append((L[start:i], d[start:i]))
                start = i
        return out

    def chain_solutions(self, dt: float) -> list[tuple[float, float, float, float]]:
        """Every solution of dt(L) = ``dt`` (s), one per monotone piece (:meth:`chains`)
        that spans it: (length m, dL/d(dt) there, m/s, the secant dL/d(dt) of the two
        simulated points bracketing it, m/s - what the simulations themselves say about the
        local slope - and the typical deviation of the points from the local line, s,
        1.4826 x their median absolute residual; NaN where PCHIP was used).

        The length and slope come from the robust local line through the piece's points
        next to the solution (:func:`local_line`: the bracketing pair and one neighbour
        each side) when the piece has them, else from the PCHIP interpolant: dt(L) is
        locally smooth and near-linear (slope 1/v .. 1/(2 v), physics notes section 2),
        and interpolating through each noisy simulated median would carry its scatter (on
        this model 0.3-0.5 ms, one lobe of the exit's ringing, between neighbouring
        points)."""
        from scipy.interpolate import PchipInterpolator

        out = []
        if not math.isfinite(dt):
            return out
        for L, d in self.chains():
            if not d[0] <= dt <= d[-1]:
                continue
            f = PchipInterpolator(d, L)
            k = int(np.clip(np.searchsorted(d, dt), 1, d.size - 1))
            sec = float((L[k] - L[k - 1]) / (d[k] - d[k - 1]))
            line = local_line(L, d, k)
            if line is not None:
                a, b, res = line
                out.append(((dt - a) / b, 1.0 / b, sec, res))
            else:
                out.append((float(f(dt)), float(f.derivative()(dt)), sec, math.nan))
        return out

    def invert(self, dt: float) -> tuple[float, float, float]:
        """(length, dL/d(dt), ambiguity) at ``dt``.

        The curve is inverted on the monotone piece (:meth:`chains`) that spans the measured
        dt (:meth:`chain_solutions`: robust local line, else PCHIP) - never across a fall,
        which is a failed simulated detection. When several pieces span it (two competing
        points, each possibly the failure), every one gives a solution: the midpoint of
        their range is returned with the mean slope and the ambiguity is half the range (a
        real uncertainty of the model-based inversion).
        NaN when no piece spans dt.
        """
        sols = self.chain_solutions(dt)
        return _combine_solutions(sols)


def local_line(L: np.ndarray, d: np.ndarray, k: int) -> tuple[float, float, float] | None:
    """Robust straight line dt = a + b L through the points of a monotone piece next to a
    solution bracketed by points ``k - 1`` and ``k`` (lengths ``L`` m, intervals ``d`` s,
    sorted): the bracketing pair and one more point each side, a neighbour only when its
    spacing is at most 1.5 x the bracket's (a chord's error grows with the square of its
    span: dt(L) is near-linear only locally, and the coarse candidates are spaced x1.8 in
    L), then a Theil-Sen fit (slope: median of the pairwise slopes; intercept: median of
    d - b L). Four points at least: with three, a bad end point enters two of the three
    pairwise slopes, both biased the same way, and so decides their median; the caller
    then interpolates. A simulated detection that locked on another lobe is one point a
    beat away, not Gaussian noise: a median-based line ignores it where a least-squares
    line or an interpolant would follow it. The points are not weighted by their
    replicates: such a failure is systematic at that length (every replicate locks on the
    same lobe), so a median of more runs is no more trustworthy against it. Returns
    (a s, b s/m, 1.4826 x the median absolute residual s) or None with fewer than four
    points or a slope <= 0."""
    width = L[k] - L[k - 1]
    idx = [k - 1, k]
    if k >= 2 and L[k - 1] - L[k - 2] <= 1.5 * width:
        idx.insert(0, k - 2)
    if k + 1 < L.size and L[k + 1] - L[k] <= 1.5 * width:
        idx.append(k + 1)
    if len(idx) < 4:
        return None
    x, y = L[np.array(idx)], d[np.array(idx)]
    i, j = np.triu_indices(x.size, 1)
    b = float(np.median((y[j] - y[i]) / (x[j] - x[i])))
    if not b > 0:
        return None
    a = float(np.median(y - b * x))
    res = 1.4826 * float(np.median(np.abs(y - a - b * x)))
    return a, b, res


def _combine_solutions(sols: list[tuple[float, ...]]) -> tuple[float, float, float]:
    """(midpoint length, mean slope, half range) of per-piece solutions; NaN when none."""
    if not sols:
        return math.nan, math.nan, math.nan
    if len(sols) == 1:
        return sols[0][0], sols[0][1], 0.0
    ls = [v[0] for v in sols]
    return (0.5 * (min(ls) + max(ls)), float(np.mean([abs(v[1]) for v in sols])),
            0.5 * (max(ls) - min(ls)))


def calibration_curve(detect: Callable[[np.ndarray, float], float], simulator: Simulator,
                      lengths: Sequence[float], depth: float | None, *, detector: str = "",
                      seed: int = 0, workers: int = 1, progress: ProgressCallback | None = None,
                      cancel: threading.Event | None = None) -> CalibrationCurve:
    """Run ``simulator`` at each candidate length and ``detect(samples, fs) -> dt`` on it
    (NaN where the detector raises a :class:`~bearingdx.errors.ParameterError`, and where
    the simulator gives the record's kinematic interval and the detection lies more than
    :data:`KINEMATIC_TOLERANCE` from it: a failed detection). The replicated,
    failure-resistant curve with refinement next to the solution is
    :func:`robust_calibration_curve`.

    With ``workers`` > 1 the runs go to that many threads (the simulators' integrators
    release the GIL); ``simulator`` and ``detect`` must then be thread-safe - no
    ``warnings.catch_warnings`` inside them, for one: it swaps a process-wide filter list.
    Each run keeps its seed (``seed`` + its index by length), so the curve does not depend
    on ``workers``."""
    runs = [(L, seed + i) for i, L in enumerate(sorted(float(v) for v in lengths))]
    total = len(runs)

    def run(L: float, run_seed: int) -> tuple[float, float, float, bool]:
        truth = math.nan
        try:
            x, fs, *kin = simulator(L, depth, run_seed)
            truth = float(kin[0]) if kin else math.nan
            v = float(detect(x, fs))
        except ParameterError:
            v = math.nan
        off = (math.isfinite(v) and math.isfinite(truth)
               and abs(v - truth) > KINEMATIC_TOLERANCE * truth)
        return L, math.nan if off else v, truth, off

    done: list[tuple[float, float, float, bool]] = []
    if workers <= 1 or total <= 1:
        for L, run_seed in runs:
            check_cancel(cancel)
            report(progress, len(done) / total, f"calibration: simulating {L * 1e3:.2f} mm")
            done.append(run(L, run_seed))
    else:
        with ThreadPoolExecutor(max_workers=min(int(workers), total)) as pool:
            futures = [pool.submit(run, L, run_seed) for L, run_seed in runs]
            try:
                for k, _ in enumerate(as_completed(futures)):
                    check_cancel(cancel)
                    report(progress, (k + 1) / total,
                           f"calibration: {k + 1} of {total} simulated records measured")
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
            done = [f.result() for f in futures]
    report(progress, 1.0, "calibration done")
    done.sort()
    cols = list(zip(*done, strict=True)) if done else [(), (), (), ()]
    return CalibrationCurve(np.array(cols[0], dtype=float), np.array(cols[1], dtype=float),
                            detector, np.array(cols[2], dtype=float),
                            np.array(cols[3], dtype=bool))


def monotone_subset(lengths: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Indices (into the inputs, by increasing length) of the finite points that lie on at
    least one longest subsequence whose dt rises strictly with the length.

    A longer spall cannot give a shorter entry-exit interval (physics notes section 2: dt
    grows with L in every regime), so a point that breaks the rise is a failed detection on
    that simulated record (its entry or exit locked on something else), not a property of
    the model. Keeping the longest rising subsequences drops the fewest points. Where two
    points compete for the same place (either could be the failure), both are kept: the
    curve is then not monotone there and its inversion reports every crossing and their
    spread as an ambiguity (:meth:`bearingdx.sizing.CalibrationCurve.invert`) instead of
    guessing.
    """
    ok = np.flatnonzero(np.isfinite(dt) & np.isfinite(lengths))
    if ok.size == 0:
        return ok
    idx = ok[np.argsort(lengths[ok], kind="stable")]
    d = dt[idx]
    n = idx.size
    end = np.ones(n, dtype=int)    # longest rising chain ending at i
    start = np.ones(n, dtype=int)  # longest rising chain starting at i
    for i in range(n):
        for j in range(i):
            if d[j] < d[i]:
                end[i] = max(end[i], end[j] + 1)
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            if d[j] > d[i]:
                start[i] = max(start[i], start[j] + 1)
    on_longest = end + start - 1 == int(end.max())
    return idx[on_longest]


def _replicated_points(measure, simulator, lengths, depth, replicates: int, seed: int,
                       detector: str, workers: int, progress, cancel
                       ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], np.ndarray,
                                  list[float], list[float]]:
    """Each length simulated ``replicates`` times (independent seeds); the median of the
    finite dt per length (NaN when fewer than :data:`CALIBRATION_MIN_MEASURED` of the runs
    were measured: censored), each length's finite runs (none for a censored length), the
    median kinematic interval per length (NaN when the simulator does not give it), the
    length of every run dropped off its kinematics (:func:`calibration_curve`) and the
    censored lengths at which some run was measured."""
    reps = max(1, int(replicates))
    Ls = [float(v) for v in lengths]
    curve = calibration_curve(measure, simulator, [v for v in Ls for _ in range(reps)], depth,
                              detector=detector, seed=seed, workers=workers,
                              progress=progress, cancel=cancel)
    kin = curve.kinematic_dt if curve.kinematic_dt is not None else np.full(curve.dt.size,
                                                                             math.nan)
    out, runs, truth, censored = [], [], [], []
    for L in Ls:
        at = curve.lengths == L
        v = curve.dt[at & np.isfinite(curve.dt)]
        if v.size and v.size < CALIBRATION_MIN_MEASURED * reps:
            censored.append(L)
            v = v[:0]
        out.append(float(np.median(v)) if v.size else math.nan)
        runs.append(v)
        k = kin[at & np.isfinite(kin)]
        truth.append(float(np.median(k)) if k.size else math.nan)
    off = ([] if curve.off_kinematics is None else
           [float(v) for v in curve.lengths[curve.off_kinematics]])
    return np.array(Ls), np.array(out), runs, np.array(truth), off, censored


def _on_the_rise(dt: np.ndarray, kept: np.ndarray) -> np.ndarray:
    """``dt`` at the ``kept`` points (:func:`monotone_subset`), NaN at the others."""
    out = np.full(dt.size, math.nan)
    out[kept] = dt[kept]
    return out


def replicate_scatter(runs: list[np.ndarray]) -> tuple[float, int]:
    """Pooled standard deviation (s) of the detector's dt between independent simulated
    records of the same length (each length's runs about their own mean), and its degrees
    of freedom (0 when no length has two runs: NaN)."""
    ss, dof = 0.0, 0
    for v in runs:
        if v.size >= 2:
            ss += float(np.sum((v - v.mean()) ** 2))
            dof += v.size - 1
    return (math.sqrt(ss / dof) if dof else math.nan), dof


def robust_calibration_curve(measure, simulator, lengths, depth, dt_measured: float, *,
                             detector: str = "", seed: int = 0, n_refine: int = 3,
                             replicates: int = CALIBRATION_REPLICATES,
                             coarse_replicates: int = CALIBRATION_REPLICATES,
                             workers: int = 1, progress: ProgressCallback | None = None,
                             cancel: threading.Event | None = None
                             ) -> tuple[CalibrationCurve, dict[str, Any]]:
    """Model calibration curve dt(L) that resists failed detections on simulated records.

    1. Every coarse candidate length (m) is simulated ``coarse_replicates`` times with
       independent seeds (noise, slip jitter) and measured
       (:func:`bearingdx.sizing.calibration_curve`); its dt is the median of the runs (of
       the model campaign's 554 single coarse runs, 7.8 % were off their own kinematic
       interval by more than 15 %, and a coarse point can bracket the solution;
       docs/diagnosis.md, "Fourth round").
       A run whose detection lies more than :data:`KINEMATIC_TOLERANCE` from its own
       kinematic interval (when the simulator gives it) counts as failed
       (``info["off_kinematics_mm"]`` lists their lengths). A length at which fewer than
       :data:`CALIBRATION_MIN_MEASURED` of the runs were measured is censored, no point
       (``info["censored_mm"]``): the detector does not measure that size at these
       conditions, and the runs it did measure are a selection.
    2. Points that break the physical rise of dt with L are rejected
       (:func:`monotone_subset`): failed detections on those simulated records.
    3. ``n_refine`` lengths inside the bracket of the kept points that holds ``dt_measured``
       (s) - or, beyond the last kept point, up to the next candidate, whose run failed -
       are simulated ``replicates`` times each, median dt: the inversion rests on points
       next to the solution, and one run that locked on another event does not move one.
    4. Step 2 again on all points.
    5. When the kept points still do not bracket ``dt_measured`` (runs inside the bracket
       failed or all lay on one side of it), step 3 runs once more on all points so far -
       the bracket then reaches the nearest tried length whose run failed - and step 2
       again. ``info["refined_mm"]`` lists the lengths of both rounds; the replicate
       scatter is pooled over them.
    6. When a solution's bracketing points have a simulated size without a point between
       them (:func:`unmeasured_between`: the inversion would interpolate across sizes the
       detector did not measure), the sizes at the solution and :data:`VERIFY_STEPS` from
       it are simulated ``replicates`` times (``info["verified_mm"]``; their scatter is
       pooled too), and step 2 runs again.

    ``workers``: threads for the simulated runs (:func:`calibration_curve`).

    Returns the curve (every simulated length; NaN dt where a point was rejected, censored
    or every run failed) and a dict of what was done (for the output).
    """
    def sub(lo: float, hi: float):
        return (None if progress is None else
                (lambda f, m: report(progress, lo + (hi - lo) * f, m)))

    def pool_scatter(runs: list[np.ndarray]) -> None:
        """Pool the replicate scatter of the refined lengths' runs over the rounds."""
        s_r, dof_r = replicate_scatter(runs)
        if dof_r:
            ss = (info["replicate_dt_std_s"] ** 2 * info["replicate_dof"]
                  if info["replicate_dof"] else 0.0) + s_r**2 * dof_r
            info["replicate_dof"] += dof_r
            info["replicate_dt_std_s"] = math.sqrt(ss / info["replicate_dof"])

    Lc, dc, _, kc, off, cens = _replicated_points(
        measure, simulator, sorted(float(v) for v in lengths), depth, coarse_replicates, seed,
        detector, workers, sub(0.0, 0.5), cancel)
    L_all, d_all, k_all = list(Lc), list(dc), list(kc)
    info: dict[str, Any] = {"coarse_mm": (Lc * 1e3).tolist(),
                            "coarse_dt_s": [float(v) for v in dc],
                            "refined_mm": [], "replicates": int(max(1, replicates)),
                            "coarse_replicates": int(max(1, coarse_replicates)),
                            "replicate_dt_std_s": math.nan, "replicate_dof": 0}
    for rnd in range(2):
        if n_refine <= 0 or not math.isfinite(dt_measured):
            break
        La, da = np.array(L_all), np.array(d_all)
        kept = monotone_subset(La, da)
        if rnd > 0 and CalibrationCurve(La, _on_the_rise(da, kept),
                                        detector).chain_solutions(dt_measured):
            break
        Lk, dk = La[kept], da[kept]
        if Lk.size < 1:
            break
        # the bracket: the shortest kept length reaching the measured dt and the longest
        # kept length below it before that one (the kept points need not be monotone where
        # two of them compete)
        above = Lk[dk >= dt_measured]
        hi = float(above.min()) if above.size else None
        below = Lk[(dk < dt_measured) & (Lk < (hi if hi is not None else np.inf))]
        lo = float(below.max()) if below.size else None
        # beyond the kept points: search up to the next tried length whose run failed (a
        # failed detection there says nothing about dt), else no bracket
        if hi is None and lo is not None and np.any(La > lo):
            hi = float(La[La > lo].min())
        if lo is None and hi is not None and np.any(La < hi):
            lo = float(La[La < hi].max())
        if lo is None or hi is None:
            break
        new = np.linspace(lo, hi, n_refine + 2)[1:-1]
        Lr, dr, runs, kr, off_r, cens_r = _replicated_points(
            measure, simulator, new, depth, replicates, seed + 7919 * (rnd + 1), detector,
            workers, sub(0.5 + 0.2 * rnd, 0.7 + 0.2 * rnd), cancel)
        L_all += list(Lr)
        d_all += list(dr)
        k_all += list(kr)
        off += off_r
        cens += cens_r
        info["refined_mm"] += (Lr * 1e3).tolist()
        pool_scatter(runs)
    # 6. a solution read across simulated sizes the detector did not measure rests on no
    #    point near it: the sizes at and next to it are simulated, so that it is read on
    #    points there, or refused (size_calibrated) when the detector measures none of them
    info["verified_mm"] = []
    if n_refine > 0 and math.isfinite(dt_measured):
        La, da = np.array(L_all), np.array(d_all)
        dcur = _on_the_rise(da, monotone_subset(La, da))
        new_v: list[float] = []
        for sol in CalibrationCurve(La, dcur, detector).chain_solutions(dt_measured):
            span = unmeasured_between(La, dcur, sol[0])
            if span is not None:
                new_v += [sol[0] * (1 + f) for f in VERIFY_STEPS
                          if span[0] < sol[0] * (1 + f) < span[1]]
        if new_v:
            Lv, dv, runs, kv, off_v, cens_v = _replicated_points(
                measure, simulator, sorted(new_v), depth, replicates, seed + 7919 * 3,
                detector, workers, sub(0.9, 1.0), cancel)
            L_all += list(Lv)
            d_all += list(dv)
            k_all += list(kv)
            off += off_v
            cens += cens_v
            info["verified_mm"] = (Lv * 1e3).tolist()
            pool_scatter(runs)
    La, da = np.array(L_all), np.array(d_all)
    keep = monotone_subset(La, da)
    # a length whose every run failed (NaN) is not a point that broke the rise
    dropped = sorted(set(np.flatnonzero(np.isfinite(da)).tolist()) - set(keep.tolist()))
    info["rejected_mm"] = [float(La[i]) * 1e3 for i in dropped]
    info["off_kinematics_mm"] = [v * 1e3 for v in off]
    info["censored_mm"] = [v * 1e3 for v in cens]
    info["points_mm"] = (La * 1e3).tolist()
    info["points_dt_s"] = [float(v) for v in da]
    report(progress, 1.0, "calibration done")
    # every simulated length stays in the curve (its output and plots show what was tried);
    # a rejected point's dt is NaN there, so the inversion never uses it
    dk = _on_the_rise(da, keep)
    order = np.argsort(La, kind="stable")
    return CalibrationCurve(La[order], dk[order], detector, np.array(k_all)[order]), info


#: Largest relative 1-sigma uncertainty of a model-calibrated size still reported as a
#: number: above it the 2-sigma interval spans more than +-50 %, i.e. the record cannot tell
#: the size from one half as large again or smaller - the curve does not pin it.
MAX_RELATIVE_UNCERTAINTY = 0.25
#: Admissible local slope dL/d(dt) of a calibration curve, in units of the ball's speed
#: along the outer race v = r_0 omega_c. The physics gives v (exit at the trailing edge, at
#: re-contact or x_b before it: the exit moves with the trailing edge) to 2 v (bridged: exit
#: at mid-spall), physics notes section 2; the detector's timing biases are offsets that
#: hardly change with L. The band is that range widened by a factor 2 each way for the
#: noise of the simulated points: flatter in dt than 4 v (dt hardly changes with L) the
#: detector reads the same interval whatever the size - the record's dt does not determine
#: it; steeper than v / 2 the detector switched events between two simulated sizes.
CALIBRATION_SLOPE_BAND = (0.5, 4.0)


#: Relative offsets of the sizes simulated at and next to a calibrated solution whose
#: bracketing points span sizes the detector did not measure (step 6 of
#: :func:`robust_calibration_curve`): the size is then read on points within +-5 %,
#: half the issue's 10 % target, instead of across the gap.
VERIFY_STEPS = (-0.05, 0.0, 0.05)


def unmeasured_between(lengths: np.ndarray, dt: np.ndarray, length: float
                       ) -> tuple[float, float, list[float]] | None:
    """The simulated sizes (m) with a point (finite ``dt``) next to ``length`` on either
    side and the simulated sizes between them without one (failed, censored or rejected
    runs); None when ``length`` is not inside the points or nothing lies between them."""
    ok = np.isfinite(dt)
    below, above = lengths[ok & (lengths <= length)], lengths[ok & (lengths >= length)]
    if not (below.size and above.size):
        return None
    a, b = float(below.max()), float(above.min())
    gap = sorted({float(v) for v in lengths[~ok & (lengths > a) & (lengths < b)]})
    return (a, b, gap) if gap else None


def _unsized_neighbours(curve: CalibrationCurve, length: float | None
                        ) -> tuple[float, float] | None:
    """The simulated sizes (m) next to ``length`` (m) on either side when the calibration
    kept no point at either of them (NaN: most or all runs refused or off their kinematics,
    or breaking the rise of dt with L), else None."""
    if length is None:
        return None
    below = curve.lengths[curve.lengths <= length]
    above = curve.lengths[curve.lengths > length]
    if not (below.size and above.size):
        return None
    lo, hi = float(below.max()), float(above.min())
    unsized = [not np.isfinite(curve.dt[curve.lengths == v]).any() for v in (lo, hi)]
    return (lo, hi) if all(unsized) else None


def size_calibrated(geometric: SpallSize, curve: CalibrationCurve, fs: float,
                    speed_uncertainty: float | None = None, *, depth: float | None = None,
                    ball_radius: float | None = None, dt_scatter: float | None = None,
                    n_replicates: int = 1, bearing: Bearing | None = None,
                    max_relative_uncertainty: float = MAX_RELATIVE_UNCERTAINTY,
                    measured_bracket: bool = False) -> SpallSize:
    """Model-calibrated size: invert ``curve`` at the measured dt on the monotone piece that
    spans it (:meth:`CalibrationCurve.chain_solutions`); the uncertainty components are those
    of ``geometric`` re-mapped through the curve's slope.

    ``dt_scatter`` (s) is the detector's dt spread between independent simulated records of
    one length (``n_replicates`` runs per curve point): the measured record is one such draw
    and each curve point a median of ``n_replicates``, so it adds the component
    ``record_to_record`` = |dL/d(dt)| dt_scatter sqrt(1 + 1/n_replicates), which the
    pass-to-pass spread of a single record cannot show. Where the size is read on a local
    line (:func:`local_line`), its points' typical deviation from it (1.4826 x the median
    absolute residual) mapped through the slope is the component ``calibration_fit``.
    With the simulated ``depth`` and the ``ball_radius`` (m) the regime reported is the
    notes' one for the calibrated length, except that a ``contact-loss`` geometric size stays
    ``contact-loss`` (the simulations' geometric ball path on the 5-DOF model is that
    physics, docs/physics/double-impact.md).

    Checks (each says what it found in the notes):

    * slope: with the ``bearing`` (for r_0; omega_c from ``geometric``) a solution counts
      only where the bracketing simulated points' secant dL/d(dt) lies in
      :data:`CALIBRATION_SLOPE_BAND` x r_0 omega_c. When every solution is flatter, the
      size is *not resolvable* (the detector gives this dt for a range of sizes); so it is
      when every one is steeper: the detector switched events between two simulated sizes,
      and the record, of a size between them, may span either event (the geometric size
      kept so was off by 17 and 53 % on the only two model records where it happened;
      docs/diagnosis.md, "Twelfth round").
    * outside: a measured dt longer than every simulated size gives (beyond the replicate
      scatter) is not explained by the model: not resolvable. So is one whose geometric size
      lies between two simulated sizes at which the calibration kept no point (most or all
      simulated runs refused or failed detections: the detector does not measure spalls of
      that size at these conditions), and so is a dt shorter than the smallest measured
      simulated size gives when the calibration measured no smaller one: the spall is below
      the detector's resolution at these conditions, and that size is the bound
      (``min_resolvable``). Otherwise, outside the curve, ``geometric`` is kept.
    * unmeasured: a calibrated size between two simulated sizes at which the calibration
      kept no point (a piece spanning them) is not resolvable, as the geometric one above.
      With ``measured_bracket`` (the curve simulated the sizes next to such a solution,
      step 6 of :func:`robust_calibration_curve`) so is a size whose bracketing points
      still have a simulated size without a point between them.
    * precision: a calibrated 1-sigma uncertainty above ``max_relative_uncertainty`` of the
      size: not resolvable (the record does not pin the size).

    A refusal is a :class:`SpallSize` with ``resolvable`` False, ``method``
    "model-calibrated", no length, and the reason in ``notes`` (prefixed "not sized:").
    """
    if not geometric.resolvable:
        return geometric
    cal = curve.to_dict()

    def refuse(why: str, comp: dict[str, float] | None = None,
               bound: float | None = None) -> SpallSize:
        return SpallSize(None, None, geometric.regime, "model-calibrated", False,
                         geometric.min_resolvable if bound is None else bound,
                         geometric.dt, geometric.dt_stderr,
                         geometric.omega_cage, geometric.cage_source, comp or {}, None,
                         geometric.notes + (f"not sized: {why}",), cal, geometric.exit_model)

    def unmeasured_here(what: str, length: float, gap: tuple[float, float]) -> str:
        return (f"the detector measured none of the simulated records next to the {what} "
                f"{length * 1e3:.3g} mm (at {gap[0] * 1e3:.3g} and {gap[1] * 1e3:.3g} mm most "
                "or all simulated runs were refused or left out as failed detections): at this "
                "record's conditions it does not measure spalls of that size, so the model "
                "does not confirm the measured interval")

    def keep_geometric(why: str) -> SpallSize:
        return SpallSize(**{**geometric.__dict__, "notes": geometric.notes + (why,),
                            "calibration": cal})

    dt = geometric.dt
    sols = curve.chain_solutions(dt)
    # the simulated points' deviation from the local line of any piece spanning dt
    scatter = max((sv[3] for sv in sols if math.isfinite(sv[3])), default=math.nan)
    if not sols:
        fin = curve.dt[np.isfinite(curve.dt)]
        margin = 3.0 * dt_scatter if dt_scatter is not None and math.isfinite(dt_scatter) else 0.0
        top_measured = bool(np.isfinite(curve.dt[np.argmax(curve.lengths)]))
        if fin.size >= 2 and top_measured and dt > float(fin.max()) + margin:
            return refuse(f"the measured interval {dt * 1e3:.3g} ms is longer than the model "
                          f"gives for any simulated size (longest {fin.max() * 1e3:.3g} ms at "
                          f"up to {curve.lengths.max() * 1e3:.3g} mm"
                          + (f", + 3 x the {dt_scatter * 1e3:.2g} ms replicate scatter"  # type: ignore[operator]
                             if margin else "")
                          + "): the model does not explain the record (model calibration did "
                          "not bracket the measured interval)")
        gap = _unsized_neighbours(curve, geometric.length)
        if gap is not None:
            return refuse(unmeasured_here("geometric", geometric.length, gap)
                          + " (model calibration did not bracket the measured interval)")
        order = np.argsort(curve.lengths, kind="stable")
        measured = order[np.isfinite(curve.dt[order])]
        if measured.size and measured[0] != order[0] and dt < curve.dt[measured[0]]:
            L0, d0 = float(curve.lengths[measured[0]]), float(curve.dt[measured[0]])
            return refuse(f"the measured interval {dt * 1e3:.3g} ms is shorter than the "
                          f"detector reads on the smallest simulated size it measures at this "
                          f"record's conditions ({d0 * 1e3:.3g} ms at {L0 * 1e3:.3g} mm), and "
                          "it measured none of the smaller ones: the spall is below what the "
                          f"detector resolves here, ~{L0 * 1e3:.3g} mm (model calibration did "
                          "not bracket the measured interval)", bound=L0)
        return keep_geometric("model calibration did not bracket the measured interval; "
                              "geometric size kept")
    notes = geometric.notes
    if bearing is not None:
        v = bearing.outer_race_radius * geometric.omega_cage
        lo, hi = CALIBRATION_SLOPE_BAND[0] * v, CALIBRATION_SLOPE_BAND[1] * v
        good = [sv for sv in sols if lo <= sv[2] <= hi]
        if not good:
            flat = [sv for sv in sols if sv[2] > hi]
            slopes = ", ".join(f"{sv[2] / v:.2g}" for sv in sols)
            if flat:
                return refuse(
                    f"the calibration curve is flat at the measured interval (local dL/d(dt) "
                    f"{slopes} x r0 omega_c, above {CALIBRATION_SLOPE_BAND[1]:g}): the "
                    "detector gives this interval on simulated records of a range of sizes, "
                    "so the interval does not determine the size")
            return refuse(
                f"the calibration curve is steeper than the kinematics allow at the measured "
                f"interval (local dL/d(dt) {slopes} x r0 omega_c, below "
                f"{CALIBRATION_SLOPE_BAND[0]:g}): the detector switched events between the "
                "simulated sizes next to it, so which event the record's interval spans is "
                "not known")
        if len(good) < len(sols):
            notes = notes + (f"{len(sols) - len(good)} of {len(sols)} calibration solutions "
                             "dropped: their local slope is outside the kinematic range",)
        sols = good
    cross_scatter = math.nan
    if len(sols) > 1:
        # several monotone pieces span dt: two simulated points compete for one place and one
        # of them is a failed detection. A robust line through all the finite points there
        # (:func:`local_line`, across the pieces) follows the points that agree and ignores
        # the one a lobe off: the piece whose solution lies nearest its solution is kept
        ok = np.isfinite(curve.dt) & np.isfinite(curve.lengths)
        order = np.argsort(curve.lengths[ok], kind="stable")
        Lf, df = curve.lengths[ok][order], curve.dt[ok][order]
        mid = 0.5 * (min(v[0] for v in sols) + max(v[0] for v in sols))
        k = int(np.clip(np.searchsorted(Lf, mid), 1, Lf.size - 1)) if Lf.size >= 2 else 0
        line = local_line(Lf, df, k) if k else None
        if line is not None:
            at = (dt - line[0]) / line[1]
            pick = min(sols, key=lambda v: abs(v[0] - at))
            notes = notes + (
                "the calibrated dt(L) curve is not monotone at the measured interval (pieces "
                "give " + ", ".join(f"{v[0] * 1e3:.3g}" for v in sols) + " mm); a robust "
                f"line through the simulated points there gives {at * 1e3:.3g} mm, so the "
                f"{pick[0] * 1e3:.3g} mm solution is kept",)
            sols = [pick]
            cross_scatter = line[2]
    L, dldt, ambiguity = _combine_solutions(sols)
    # a piece can span simulated sizes the detector did not measure: the record, measured
    # at such a size, is then one of the few runs that pass there - a selection
    gap = _unsized_neighbours(curve, L)
    if gap is not None:
        return refuse(unmeasured_here("calibrated", L, gap))
    span = unmeasured_between(curve.lengths, curve.dt, L) if measured_bracket else None
    if span is not None:
        return refuse(f"the calibrated size {L * 1e3:.3g} mm is read between the simulated "
                      f"sizes {span[0] * 1e3:.3g} and {span[1] * 1e3:.3g} mm, across "
                      + ", ".join(f"{v * 1e3:.3g}" for v in span[2])
                      + " mm where the detector measured none of the simulated records, even "
                      "with the sizes next to the solution simulated: the model does not "
                      "confirm the measured interval there")
    su = speed_uncertainty if speed_uncertainty is not None else (
        0.002 if geometric.cage_source == "measured BPFO" else 0.01)
    comp = {
        "statistical": abs(dldt) * geometric.dt_stderr,
        "sampling": abs(dldt) / (fs * math.sqrt(6.0)),
        "speed": abs(dldt) * geometric.dt * su,
    }
    if dt_scatter is not None and math.isfinite(dt_scatter):
        comp["record_to_record"] = (abs(dldt) * dt_scatter
                                    * math.sqrt(1.0 + 1.0 / max(1, n_replicates)))
    if math.isfinite(scatter) or math.isfinite(cross_scatter):
        notes = notes + ("calibrated size read on a robust (Theil-Sen) line through the four "
                         "simulated points next to the solution, not interpolated through "
                         "them",)
    if math.isfinite(cross_scatter):
        scatter = cross_scatter if not math.isfinite(scatter) else max(scatter, cross_scatter)
    if math.isfinite(scatter) and scatter > 0:
        # the simulated points' own deviation from the local line the size is read on
        comp["calibration_fit"] = abs(dldt) * scatter
    if ambiguity > 0:
        comp["calibration_ambiguity"] = ambiguity
        notes = notes + ("the calibrated dt(L) curve is not monotone: several sizes give the "
                         "measured interval; their half-range is part of the uncertainty",)
    unc = math.sqrt(sum(v * v for v in comp.values()))
    # every simulated size whose dt lies within 2 sigma of the measured one (sigma of the
    # measured dt: pass-to-pass, record-to-record, sampling) explains the record as well:
    # a non-monotone floor of the detector (small sizes all giving about the same dt) can
    # hold such points far from the piece's solution, which the local slope cannot show
    sig_dt = math.sqrt(geometric.dt_stderr**2 + 1.0 / (6.0 * fs * fs) + (
        dt_scatter**2 if dt_scatter is not None and math.isfinite(dt_scatter) else 0.0))
    fin = np.isfinite(curve.dt)
    near = curve.lengths[fin][np.abs(curve.dt[fin] - dt) <= 2.0 * sig_dt]
    span = np.concatenate([near, [v[0] for v in sols]])
    if np.max(np.abs(span - L)) > 2.0 * max_relative_uncertainty * L:
        return refuse(f"simulated sizes from {span.min() * 1e3:.3g} to {span.max() * 1e3:.3g} "
                      f"mm all give intervals within 2 sigma ({2e3 * sig_dt:.2g} ms) of the "
                      f"measured {dt * 1e3:.3g} ms, sizes more than "
                      f"{2 * max_relative_uncertainty:.0%} from the {L * 1e3:.3g} mm solution: "
                      "the interval does not determine the size", comp)
    if unc > max_relative_uncertainty * L:
        worst = max(comp, key=lambda k: comp[k])
        return refuse(f"the calibrated size {L * 1e3:.3g} mm would carry a 1-sigma "
                      f"uncertainty of {unc * 1e3:.2g} mm ({unc / L:.0%}, mostly "
                      f"{worst.replace('_', ' ')}), above {max_relative_uncertainty:.0%}: the "
                      "calibration does not pin the size", comp)
    ratio = abs(dldt) * geometric.dt / geometric.length if geometric.length else 1.0
    spread = geometric.spread * ratio if geometric.spread is not None else None
    regime = geometric.regime
    if regime != "contact-loss" and depth is not None and ball_radius is not None:
        # the simulations used the geometric ball-path profile: the regime is the one the
        # physics implies for the calibrated length at that depth
        regime = physical_regime(L, depth, ball_radius)
    return SpallSize(L, unc, regime, "model-calibrated", True,
                     geometric.min_resolvable, geometric.dt, geometric.dt_stderr,
                     geometric.omega_cage, geometric.cage_source, comp, spread,
                     notes, cal, geometric.exit_model)


def default_candidates(geometric_length: float | None = None, n: int = 6,
                       bearing: Bearing | None = None) -> np.ndarray:
    """Coarse candidate sizes for calibration: 0.3-6 mm (geometric spacing), widened to
    include x0.4 .. x1.5 of the geometric estimate, capped below the raceway's ball spacing."""
    lo, hi = 0.3e-3, 6e-3
    if geometric_length is not None and math.isfinite(geometric_length):
        lo, hi = min(lo, 0.4 * geometric_length), max(hi, 1.5 * geometric_length)
    if bearing is not None:  # a spall longer than the ball spacing is outside the models
        hi = min(hi, 0.9 * math.pi * bearing.pitch_diameter / bearing.n_balls)
    return np.geomspace(lo, hi, n)
