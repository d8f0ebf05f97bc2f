"""Reference-signal generator: operating point, kinematics, events, RK4 run, decimation, noise.

:func:`simulate` runs one of the lumped models of :mod:`bearingdx.dynamics` for a bearing with
a defect (:mod:`bearingdx.defects`) at an operating point, and returns a :class:`Simulation`:
the decimated :class:`~bearingdx.signal.Signal` (sensor acceleration first), the ground-truth
entry/exit times of every defect pass, optional per-ball contact forces at the internal rate,
and a full record of every parameter and default used.

Kinematics. The cage angle Theta_c(t) and shaft angle Theta_s(t) are integrated from a
piecewise-constant speed on segments of ``SEGMENT_STEPS`` internal steps: omega_s from the
rpm (or ``rpm_profile``), omega_c = omega_s (1 - gamma)/2 (section 3.2) times (1 - slip_k)
with an optional cage slip drawn per ball pass (uniform in [0, 2 slip], so ``slip`` is the
mean). The kernel and the event times use the same Theta_c, so the events are exact to
rounding. Entry: ball centre at the leading edge; exit: at :meth:`OuterRaceSpall.exit_arc`
(the trailing edge for ``rectangular``; bridged at mid-spall or bottoming x_b before the
trailing edge for ``geometric``, physics.md section 2).
"""

from __future__ import annotations

import math
import threading
import time
import warnings as _warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .bearings import Bearing, as_dict
from .defects import (
    KIND_INNER,
    KIND_NONE,
    KIND_OUTER,
    PROFILE_CODES,
    Defect,
    Healthy,
    InnerRaceSpall,
    OuterRaceSpall,
)
from .dynamics import (
    IP_KIND,
    IP_L1,
    IP_L2,
    IP_M1,
    IP_M2,
    IP_MODEL,
    IP_NBALL,
    IP_NOUT,
    IP_PROFILE,
    IP_RECF,
    IP_SEGLEN,
    MODEL_CODES,
    MODEL_DOFS,
    MODEL_REFERENCES,
    N_IP,
    N_P,
    N_REC,
    P_CC,
    P_COSLIM,
    P_CP,
    P_CR,
    P_CS,
    P_DEPTH,
    P_FR,
    P_H,
    P_K,
    P_KP,
    P_KR,
    P_KS,
    P_LEN,
    P_MP,
    P_MR,
    P_MS,
    P_OFF,
    P_RB,
    P_SPAN,
    P_THD,
    SENSOR_DOF,
    ContactLaw,
    DynamicsParams,
    check_model,
    contact_law_from_representation,
    design_decimator,
    drop_profile,
    dry_contact_law,
    get_params,
    new_work,
    run_chunk,
    static_equilibrium,
)
from .errors import ParameterError
from .kinematics import check_rpm, fault_frequencies
from .progress import ProgressCallback, check_cancel, report
from .signal import Signal

G0 = 9.80665                 # m/s^2 per g
SEGMENT_STEPS = 128          # internal steps per constant-speed kinematic segment
CHUNK_STEPS = SEGMENT_STEPS * 512   # steps per kernel call (progress / cancel granularity)
MIN_SAMPLES_PER_EVENT = 2.0  # warn when the entry-exit interval spans fewer output samples

RpmProfile = Callable[[np.ndarray], np.ndarray] | tuple[Sequence[float], Sequence[float]]


@dataclass(frozen=True)
class OperatingPoint:
    """Where the bearing runs.

    Parameters
    ----------
    rpm : float
        Shaft speed, rev/min (nominal; the speed of the fault frequencies reported).
    radial_load : float
        Radial load on the shaft along +y, N.
    T_inner, T_outer : float, optional
        Inner / outer raceway temperatures, K (contact law; lubricant T0 when None).
    rpm_profile : callable or (times_s, rpms), optional
        Shaft speed over time: ``f(t_s) -> rpm`` (vectorised) or breakpoints for linear
        interpolation (held constant outside). Overrides ``rpm`` in the kinematics.
    slip : float
        Mean fractional cage slip (0 = pure rolling); drawn per ball pass, seeded.
    """

    rpm: float
    radial_load: float
    T_inner: float | None = None
    T_outer: float | None = None
    rpm_profile: RpmProfile | None = None
    slip: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "rpm", check_rpm(self.rpm))
        if not (math.isfinite(self.radial_load) and self.radial_load > 0):
            raise ParameterError(f"radial load must be a positive force in N, got "
                                 f"{self.radial_load}")
        if not 0.0 <= self.slip < 0.25:
            raise ParameterError(f"slip must be a fraction in [0, 0.25) (e.g. 0.01 for 1 %), "
                                 f"got {self.slip}")
        if isinstance(self.rpm_profile, tuple | list):
            t, r = (np.asarray(v, dtype=float) for v in self.rpm_profile)
            if t.ndim != 1 or t.shape != r.shape or len(t) < 1 or np.any(np.diff(t) <= 0):
                raise ParameterError("rpm_profile must be (times, rpms) of equal length with "
                                     "increasing times")
            if np.any(~np.isfinite(r)) or np.any(r <= 0):
                raise ParameterError("rpm_profile speeds must be positive rev/min")
            object.__setattr__(self, "rpm_profile", (tuple(t.tolist()), tuple(r.tolist())))

    def rpm_at(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if self.rpm_profile is None:
            return np.full_like(t, self.rpm)
        if callable(self.rpm_profile):
            r = np.broadcast_to(np.asarray(self.rpm_profile(t), dtype=float), t.shape)
        else:
            tt, rr = self.rpm_profile
            r = np.interp(t, tt, rr)
        if np.any(~np.isfinite(r)) or np.any(r <= 0):
            raise ParameterError("rpm_profile gave a non-positive or non-finite speed")
        return np.array(r, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        prof: Any = None
        if self.rpm_profile is not None:
            prof = ("callable" if callable(self.rpm_profile)
                    else {"t_s": list(self.rpm_profile[0]), "rpm": list(self.rpm_profile[1])})
        return {"rpm": self.rpm, "radial_load_n": self.radial_load, "T_inner_k": self.T_inner,
                "T_outer_k": self.T_outer, "rpm_profile": prof, "slip": self.slip}


def rpm_drift(rpm: float, fraction: float, period: float = 1.0, seed: int = 0
              ) -> Callable[[np.ndarray], np.ndarray]:
    """A slowly drifting speed for ``OperatingPoint.rpm_profile``: rpm (1 + fraction
    sin(2 pi t / period + phi)) with a seeded random phase phi (rev/min)."""
    check_rpm(rpm)
    if not 0 <= fraction < 0.5 or not period > 0:
        raise ParameterError("drift fraction must be in [0, 0.5) and its period positive")
    phi = float(np.random.default_rng([int(seed), 3]).uniform(0, 2 * np.pi))

    def profile(t: np.ndarray) -> np.ndarray:
        return rpm * (1.0 + fraction * np.sin(2 * np.pi * np.asarray(t) / period + phi))

    return profile


@dataclass(frozen=True, eq=False)
class Events:
    """Ground-truth defect passes, sorted by entry time (s); ``ball`` is the ball index.

    ``t_entry`` / ``t_exit``: the physical events (ball centre at the leading edge; exit
    where :func:`bearingdx.spall.exit_position` puts it for the profile and regime).
    ``t_loss`` / ``t_recontact``: where this *massless-ball* model's kinematic path loses and
    regains contact - the ball path drops below / rises back above the static approach
    ``approach`` (m) of the ball at the spall - NaN when the path never drops that far (contact
    kept; the exit then shows as the path's kink at ``t_exit``). In the model's signals the
    exit impulse of a geometric spall that loses contact comes at ``t_recontact``, not at the
    physical ``t_exit`` (docs/physics/dynamics.md).
    """

    t_entry: np.ndarray
    t_exit: np.ndarray
    ball: np.ndarray
    regime: str = "none"
    t_loss: np.ndarray | None = None
    t_recontact: np.ndarray | None = None
    approach: float = float("nan")

    def __len__(self) -> int:
        return len(self.t_entry)

    @property
    def intervals(self) -> np.ndarray:
        return self.t_exit - self.t_entry

    @property
    def impulse_intervals(self) -> np.ndarray:
        """Entry to the model's exit impulse per pass (s): to re-contact where the ball loses
        contact, else to the physical exit (the path's kink) - the interval a detector
        should read on this model's signal."""
        if self.t_recontact is None:
            return self.intervals
        iv = self.t_recontact - self.t_entry
        return np.where(np.isfinite(iv), iv, self.intervals)

    @property
    def impulse_interval(self) -> float:
        """Median of :attr:`impulse_intervals` (s); NaN without passes."""
        iv = self.impulse_intervals
        return float(np.median(iv)) if iv.size else float("nan")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"t_entry_s": self.t_entry.tolist(),
                             "t_exit_s": self.t_exit.tolist(), "ball": self.ball.tolist(),
                             "regime": self.regime}
        if self.t_loss is not None and self.t_recontact is not None:
            d["t_loss_s"] = self.t_loss.tolist()
            d["t_recontact_s"] = self.t_recontact.tolist()
            d["approach_m"] = self.approach
        return d


@dataclass(frozen=True, eq=False)
class ContactForces:
    """Per-ball contact force (N) at the internal rate: ``values[i, j]`` at t = t0 + i dt."""

    values: np.ndarray
    dt: float
    t0: float = 0.0

    def time(self) -> np.ndarray:
        return self.t0 + np.arange(self.values.shape[0]) * self.dt


@dataclass(eq=False)
class Simulation:
    """Result of :func:`simulate`.

    ``signal`` (channels ``acc_y`` = the model's sensor DOF first, then ``acc_x``,
    ``disp_<dof>`` in m, ``acc_<dof>``, ``force_x``/``force_y`` the total contact force on
    the shaft in N); ``events`` the kinematic entry/exit times; ``forces`` per-ball contact
    forces at the internal rate when asked; ``states`` the displacement of every DOF at fs
    (m); ``final_state`` the 10 states at the end of the run.
    """

    signal: Signal
    events: Events
    bpfo_hz: float
    internal_step_s: float
    n_steps: int
    wall_s: float
    model: str
    defect: Defect
    forces: ContactForces | None
    states: dict[str, np.ndarray]
    final_state: np.ndarray
    warnings: list[str] = field(default_factory=list)
    record: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = {"wall_s": self.wall_s, "n_steps": self.n_steps,
             "internal_step_s": self.internal_step_s, "bpfo_hz": self.bpfo_hz,
             "model": self.model, "fs_hz": self.signal.fs, "duration_s": self.signal.duration,
             "channels": list(self.signal.channels), "units": list(self.signal.units),
             "events": self.events.to_dict(), "n_events": len(self.events),
             "warnings": list(self.warnings)}
        d.update({k: v for k, v in self.record.items() if k not in d})
        return d

    def save(self, path: str | Path, *, float32: bool = False,
             include_forces: bool = True, channels: Sequence[str] | None = None) -> Path:
        """Write the native HDF5 (bearingdx.io.write_signal) with the events (and forces) as
        extra datasets and the whole record as attributes. ``float32`` halves the size;
        ``channels`` keeps only those channels."""
        from .io import write_signal

        sig = self.signal if channels is None else self.signal.select(list(channels))
        if float32:
            sig = Signal(sig.samples.astype(np.float32), sig.fs, sig.units, sig.channels,
                         sig.start_time, sig.metadata)
        extra: dict[str, np.ndarray] = {
            "t_entry_s": self.events.t_entry, "t_exit_s": self.events.t_exit,
            "event_ball": self.events.ball.astype(np.int32),
        }
        if self.events.t_recontact is not None and self.events.t_loss is not None:
            extra["t_loss_s"] = self.events.t_loss
            extra["t_recontact_s"] = self.events.t_recontact
        if include_forces and self.forces is not None:
            extra["contact_force_per_ball_n"] = self.forces.values
        attrs = {"simulation": _jsonable(self.to_dict())}
        return write_signal(sig, path, extra=extra, attrs=attrs)


def _jsonable(obj: Any) -> Any:
    import json

    from .cli.output import to_json

    return json.loads(to_json(obj))


# --- contact law selection --------------------------------------------------------------------

def resolve_contact(model: str, bearing: Bearing, op: OperatingPoint,
                    contact: Any = None, *, film: str = "formula",
                    lubricant: Any = None) -> tuple[ContactLaw, list[str]]:
    """The contact law of a model at an operating point and any warnings.

    ``contact`` may be a :class:`ContactLaw` (used as is), a contact representation (built
    with :func:`contact_law_from_representation`) or None: ``tehl-5dof`` then calls
    :func:`bearingdx.contact.contact_representation` with ``film`` ("formula" fast
    Hamrock-Dowson x Gupta, "solver" numerical TEHL, cached); the other models use the dry
    Hertz law at T_inner, T_outer.
    """
    warns: list[str] = []
    if isinstance(contact, ContactLaw):
        return contact, warns
    if contact is not None:
        law = contact_law_from_representation(contact, clearance=bearing.clearance)
        warns += [f"contact: {w}" for w in getattr(contact, "warnings", [])]
        return law, warns
    if model == "tehl-5dof":
        from .contact import contact_representation
        from .lubricant import NO4106

        rep = contact_representation(bearing, op.rpm, op.radial_load, op.T_inner, op.T_outer,
                                     lubricant or NO4106, film=film)  # type: ignore[arg-type]
        law = contact_law_from_representation(rep, clearance=bearing.clearance)
        warns += [f"contact: {w}" for w in rep.warnings]
        return law, warns
    return dry_contact_law(bearing, op.T_inner, op.T_outer), warns


# --- kinematics and events --------------------------------------------------------------------

def _kinematics(bearing: Bearing, op: OperatingPoint, n_steps: int, dt: float,
                seed: int, phi0: float) -> dict[str, np.ndarray]:
    n_seg = -(-n_steps // SEGMENT_STEPS)
    seg_T = SEGMENT_STEPS * dt
    t_knots = np.arange(n_seg + 1) * seg_T
    t_mid = (np.arange(n_seg) + 0.5) * seg_T
    ws = 2.0 * np.pi * op.rpm_at(t_mid) / 60.0
    wc_nom = 0.5 * (1.0 - bearing.gamma) * ws
    if op.slip > 0:
        theta_nom = np.concatenate([[0.0], np.cumsum(wc_nom * seg_T)])[:-1]
        pass_idx = np.floor(theta_nom * bearing.n_balls / (2 * np.pi)).astype(np.int64)
        rng = np.random.default_rng([int(seed), 1])
        draws = rng.uniform(0.0, 2.0 * op.slip, size=int(pass_idx[-1]) + 1)
        wc = wc_nom * (1.0 - draws[pass_idx])
    else:
        wc = wc_nom
    th_c = phi0 + np.concatenate([[0.0], np.cumsum(wc * seg_T)])
    th_s = np.concatenate([[0.0], np.cumsum(ws * seg_T)])
    return {"t": t_knots, "wc": wc, "ws": ws, "th_c": th_c, "th_s": th_s}


def _crossings(G: np.ndarray, t: np.ndarray, base: float, t_max: float) -> tuple[np.ndarray,
                                                                                 np.ndarray]:
    """Times where the increasing piecewise-linear G(t) hits base + 2 pi n; returns (t, n)."""
    n_lo = math.ceil((G[0] - base) / (2 * np.pi))
    n_hi = math.floor((G[-1] - base) / (2 * np.pi))
    if n_hi < n_lo:
        return np.empty(0), np.empty(0, dtype=np.int64)
    n = np.arange(n_lo, n_hi + 1)
    tt = np.interp(base + 2 * np.pi * n, G, t)
    keep = tt < t_max
    return tt[keep], n[keep]


def contact_arcs(bearing: Bearing, defect: OuterRaceSpall | InnerRaceSpall,
                 approach: float) -> tuple[float, float] | None:
    """Arcs from the leading edge (m) where the ball path of ``defect`` drops below and rises
    back above ``approach`` (m); None when it never drops that far."""
    from .spall import bottoming_offset

    L, d, rb = defect.length, defect.depth, bearing.ball_diameter / 2.0
    if approach <= 0:
        return 0.0, L
    if defect.profile == "rectangular":
        return (0.0, L) if d > approach else None
    deepest = min(d, rb - math.sqrt(max(rb * rb - 0.25 * L * L, 0.0)))
    if deepest <= approach:
        return None
    e = bottoming_offset(approach, rb)       # r_b - sqrt(r_b^2 - e^2) = approach
    return e, L - e


def defect_events(bearing: Bearing, defect: Defect, kin: Mapping[str, np.ndarray],
                  duration: float, approach: float | None = None) -> Events:
    """Entry/exit times of every complete defect pass within [0, duration).

    ``approach`` (m), the static contact approach of the ball at the spall, adds the model's
    contact-loss and re-contact times (:class:`Events`).
    """
    if isinstance(defect, Healthy):
        e = np.empty(0)
        return Events(e, e, np.empty(0, dtype=np.int64), "none", e, e,
                      float("nan") if approach is None else approach)
    span = defect.span(bearing)
    L = defect.length
    arcs = {"entry": 0.0, "exit": defect.exit_arc(bearing)}
    loss = None if approach is None else contact_arcs(bearing, defect, approach)
    if loss is not None:
        arcs["loss"], arcs["recontact"] = loss
    z = bearing.n_balls
    if isinstance(defect, OuterRaceSpall):
        G = kin["th_c"]
        lead = defect.centre_angle - 0.5 * span
    else:
        G = kin["th_s"] - kin["th_c"]
        lead = -defect.centre_angle - 0.5 * span
    cols: dict[str, list[np.ndarray]] = {k: [] for k in arcs}
    bb = []
    for j in range(z):
        off = 2 * np.pi * j / z
        base = lead - off if isinstance(defect, OuterRaceSpall) else lead + off
        hits = {k: _crossings(G, kin["t"], base + span * a / L, np.inf)
                for k, a in arcs.items()}
        n_common = hits["entry"][1]
        for k in arcs:
            n_common = np.intersect1d(n_common, hits[k][1])
        sel = {k: hits[k][0][np.searchsorted(hits[k][1], n_common)] for k in arcs}
        ok = (sel["entry"] >= 0) & (sel["exit"] < duration)
        if "recontact" in sel:
            ok &= sel["recontact"] < duration
        for k in arcs:
            cols[k].append(sel[k][ok])
        bb.append(np.full(int(ok.sum()), j, dtype=np.int64))
    t_entry = np.concatenate(cols["entry"])
    order = np.argsort(t_entry, kind="stable")
    get = {k: np.concatenate(v)[order] for k, v in cols.items()}
    nan = np.full(len(t_entry), np.nan)
    return Events(get["entry"], get["exit"], np.concatenate(bb)[order],
                  defect.regime(bearing), get.get("loss", nan), get.get("recontact", nan),
                  float("nan") if approach is None else float(approach))


# --- main entry point -------------------------------------------------------------------------

def simulate(
    bearing: Bearing,
    op: OperatingPoint,
    defect: Defect | None = None,
    model: str = "tehl-5dof",
    fs: float = 48000.0,
    duration: float = 1.0,
    seed: int = 0,
    *,
    snr_db: float | None = None,
    internal_step: float = 1e-6,
    params: DynamicsParams | str | Mapping[str, float] | None = None,
    contact: Any = None,
    film: str = "formula",
    units: str = "m/s^2",
    return_forces: bool = False,
    initial: str = "equilibrium",
    phase: float = 0.0,
    clearance_convention: str | None = None,
    load_path: str = "bearing",
    progress: ProgressCallback | None = None,
    cancel: threading.Event | None = None,
) -> Simulation:
    """Simulate the vibration of a bearing with a defect (paper section 3).

    Parameters
    ----------
    bearing : Bearing
        Geometry and material.
    op : OperatingPoint
        Speed (or speed profile), radial load, raceway temperatures, cage slip.
    defect : Healthy, OuterRaceSpall or InnerRaceSpall, optional
        None means healthy.
    model : {"tehl-5dof", "dry-5dof", "4dof", "2dof"}
        See :mod:`bearingdx.dynamics`.
    fs : float
        Output sampling rate, Hz. The internal rate is ``M fs`` with the integer M such that
        the step 1/(M fs) <= ``internal_step``; outputs are FIR-decimated, never picked.
    duration : float
        Output length, s (``round(duration fs)`` samples starting at t = 0).
    seed : int
        Seeds the cage slip draws and the sensor noise.
    snr_db : float, optional
        Adds white Gaussian sensor noise to every acceleration channel at this SNR (signal
        power = the channel's variance), dB.
    internal_step : float
        Upper bound of the RK4 step, s (1 us default: the 15 kHz resonator needs it).
    params : DynamicsParams, preset name or dict of overrides, optional
        Default the Sawalhi-Randall family (``"paper-table3"`` for the paper's Table 3).
    contact : ContactLaw or ContactRepresentation, optional
        Overrides the model's contact law (see :func:`resolve_contact`).
    film : {"formula", "solver"}
        Film source of ``tehl-5dof`` when ``contact`` is None.
    units : {"m/s^2", "g"}
        Units of the acceleration channels.
    return_forces : bool
        Keep per-ball contact forces at the internal rate (float32, n_steps x Z; ~36 MB per
        simulated second for 9 balls).
    initial : {"equilibrium", "rest"}
        Start from the static equilibrium of the t = 0 ball positions (default; no start
        transient) or from zero displacement.
    phase : float
        Angle of ball 0 at t = 0, rad (0 = along +x).
    clearance_convention : {"half", "paper"}, optional
        Override the contact law's convention (c/2 per side, or Eq. 22's c).
    load_path : {"bearing", "shaft"}
        ``bearing`` (default): the bearing carries ``op.radial_load`` at static equilibrium
        and k_s acts about it; ``shaft``: Eq. 31 literally (F_r on the shaft, shared with the
        shaft spring k_s to ground - with k_s = 7.42e7 N/m the bearing then carries ~8 % of
        it). See :func:`bearingdx.dynamics.static_equilibrium`.
    progress, cancel
        Progress callback and cancel event (:mod:`bearingdx.progress`).
    """
    t_wall = time.perf_counter()
    model = check_model(model)
    defect = Healthy() if defect is None else defect
    if not isinstance(defect, Healthy | OuterRaceSpall | InnerRaceSpall):
        raise ParameterError(f"defect must be Healthy, OuterRaceSpall or InnerRaceSpall, got "
                             f"{type(defect).__name__}")
    defect.validate(bearing)
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be positive (s), got {duration}")
    if units not in ("m/s^2", "g"):
        raise ParameterError(f"units must be 'm/s^2' or 'g', got {units!r}")
    if initial not in ("equilibrium", "rest"):
        raise ParameterError(f"initial must be 'equilibrium' or 'rest', got {initial!r}")
    if snr_db is not None and not math.isfinite(snr_db):
        raise ParameterError(f"snr_db must be a finite number of dB, got {snr_db}")
    if film not in ("formula", "solver"):
        raise ParameterError(f"film must be 'formula' or 'solver', got {film!r}")
    prm = get_params(params)
    warns: list[str] = list(prm.flags)
    report(progress, 0.0, "contact law")
    law, w = resolve_contact(model, bearing, op, contact, film=film)
    warns += w
    if clearance_convention is not None:
        law = ContactLaw(law.K_contact, law.c_contact, law.film_offset, law.clearance,
                         clearance_convention, law.source, law.details)  # type: ignore[arg-type]
    dec = design_decimator(fs, internal_step)
    dt = 1.0 / dec.internal_rate
    n_out = int(round(duration * fs))
    if n_out < 1:
        raise ParameterError(f"duration {duration} s at fs = {fs} Hz gives no sample")
    n_steps = (n_out - 1) * dec.M + dec.lookahead_steps + 1
    kin = _kinematics(bearing, op, n_steps, dt, seed, phase)
    ff = fault_frequencies(bearing, op.rpm)

    z = bearing.n_balls
    ball_off = 2 * np.pi * np.arange(z) / z
    P = np.zeros(N_P)
    P[[P_MS, P_CS, P_KS, P_MP, P_CP, P_KP, P_MR, P_CR, P_KR]] = (
        1.0 / prm.m_s, prm.c_s, prm.k_s, 1.0 / prm.m_p, prm.c_p, prm.k_p, 1.0 / prm.m_r,
        prm.c_r, prm.k_r)
    if model == "4dof":
        P[P_CR] = P[P_KR] = 0.0
    P[P_K] = law.K_contact
    P[P_CC] = law.c_contact
    P[P_OFF] = law.offset
    P[P_H] = dt
    IP = np.zeros(N_IP, dtype=np.int64)
    IP[IP_MODEL] = MODEL_CODES[model]
    IP[IP_NBALL] = z
    IP[IP_SEGLEN] = SEGMENT_STEPS
    IP[IP_M1], IP[IP_M2] = dec.M1, dec.M2
    IP[IP_L1], IP[IP_L2] = len(dec.h1), len(dec.h2)
    IP[IP_NOUT] = n_out
    IP[IP_RECF] = int(bool(return_forces))
    if isinstance(defect, Healthy):
        IP[IP_KIND] = KIND_NONE
    else:
        span = defect.span(bearing)
        IP[IP_KIND] = KIND_OUTER if isinstance(defect, OuterRaceSpall) else KIND_INNER
        IP[IP_PROFILE] = PROFILE_CODES[defect.profile]
        P[P_SPAN] = span
        P[P_LEN] = defect.length
        P[P_DEPTH] = defect.depth
        P[P_RB] = bearing.ball_diameter / 2.0
        P[P_COSLIM] = math.cos(0.5 * span)
        P[P_THD] = defect.centre_angle

    # initial state and the force applied to the shaft
    y = np.zeros(10)
    phi = kin["th_c"][0] + ball_off
    drop = _static_drop(bearing, defect, phi, 0.0)
    x0, applied = static_equilibrium(model, prm, law, op.radial_load, phi, drop, load_path)
    P[P_FR] = applied
    if initial == "equilibrium":
        y[:5] = x0
    # quasi-static approach at the spall (outer) or at the load-zone centre (inner) with
    # the ball over the spall carrying nothing: where its path loses / regains contact
    ang = defect.centre_angle if isinstance(defect, OuterRaceSpall) else math.pi / 2
    phi_u = ang + ball_off
    drop_u = np.zeros(z)
    drop_u[0] = 1.0
    xu, _ = static_equilibrium(model, prm, law, op.radial_load, phi_u, drop_u, load_path)
    approach = ((xu[0] - xu[2]) * math.cos(ang) + (xu[1] - xu[3]) * math.sin(ang)
                - law.offset)
    events = defect_events(bearing, defect, kin, n_out / fs, approach)

    seg_thc = np.mod(kin["th_c"][:-1], 2 * np.pi)
    seg_ths = np.mod(kin["th_s"][:-1], 2 * np.pi)
    W = new_work(len(dec.h1), len(dec.h2))
    buf1 = np.zeros((2 * len(dec.h1), N_REC))
    buf2 = np.zeros((2 * len(dec.h2), N_REC))
    out = np.zeros((n_out, N_REC))
    cb = np.empty(z)
    sb = np.empty(z)
    forces = np.empty((n_steps, z), dtype=np.float32) if return_forces else None
    fchunk = np.empty((CHUNK_STEPS if return_forces else 1, z))
    i = 0
    report(progress, 0.02, "integrating")
    while i < n_steps:
        check_cancel(cancel)
        i_end = min(i + CHUNK_STEPS, n_steps)
        run_chunk(i, i_end, y, P, IP, W, kin["wc"], kin["ws"], seg_thc, seg_ths, ball_off,
                  dec.h1, dec.h2, buf1, buf2, out, fchunk, cb, sb)
        if forces is not None:
            forces[i:i_end] = fchunk[: i_end - i]
        if not np.all(np.isfinite(y)):
            raise ParameterError(
                f"the integration diverged at t = {i_end * dt:.4g} s (internal step "
                f"{dt:.3g} s); reduce internal_step or check the parameters")
        i = i_end
        report(progress, 0.02 + 0.93 * i / n_steps, f"t = {i * dt:.3f} s")

    # --- channels
    dofs = MODEL_DOFS[model]
    sy, sx = SENSOR_DOF[model]
    idx = {"xs": 0, "ys": 1, "xp": 2, "yp": 3, "yb": 4}
    acc_scale = 1.0 if units == "m/s^2" else 1.0 / G0
    cols = [out[:, 5 + idx[sy]] * acc_scale, out[:, 5 + idx[sx]] * acc_scale]
    names = ["acc_y", "acc_x"]
    ulist = [units, units]
    for d in dofs:
        cols.append(out[:, idx[d]])
        names.append(f"disp_{d}")
        ulist.append("m")
    for d in dofs:
        cols.append(out[:, 5 + idx[d]] * acc_scale)
        names.append(f"acc_{d}")
        ulist.append(units)
    cols += [out[:, 10], out[:, 11]]
    names += ["force_x", "force_y"]
    ulist += ["N", "N"]
    samples = np.column_stack(cols)
    if snr_db is not None:
        rng = np.random.default_rng([int(seed), 2])
        for k, u in enumerate(ulist):
            if u == units:
                col = samples[:, k]
                sigma = math.sqrt(float(np.var(col)) / 10.0 ** (snr_db / 10.0))
                samples[:, k] = col + rng.normal(0.0, sigma, size=col.shape)

    # --- warnings
    if len(events):
        min_iv = float(np.min(events.intervals))
        if min_iv * fs < MIN_SAMPLES_PER_EVENT:
            warns.append(
                f"fs = {fs:g} Hz cannot resolve the spall: the entry-exit interval "
                f"({min_iv * 1e3:.3g} ms) spans {min_iv * fs:.2g} samples (< "
                f"{MIN_SAMPLES_PER_EVENT:g}); raise fs to at least "
                f"{MIN_SAMPLES_PER_EVENT / min_iv:.0f} Hz to separate entry and exit")
    if dt > 2e-6 and model != "2dof":
        warns.append(f"internal step {dt * 1e6:.3g} us is coarse for the "
                     f"{prm.modes()['resonator_hz'] / 1e3:.1f} kHz resonator; 1 us is advised")
    for wmsg in warns:
        _warnings.warn(wmsg, stacklevel=2)

    wall = time.perf_counter() - t_wall
    record = {
        "bearing": as_dict(bearing),
        "operating_point": op.to_dict(),
        "defect": defect.to_dict(),
        "model_reference": MODEL_REFERENCES[model],
        "params": prm.to_dict(),
        "contact_law": law.to_dict(),
        "film": film if model == "tehl-5dof" and contact is None else None,
        "decimation": dec.to_dict(),
        "seed": int(seed),
        "snr_db": snr_db,
        "units": units,
        "initial": initial,
        "load_path": load_path,
        "shaft_force_n": applied,
        "phase_rad": phase,
        "sensor_dof": {"acc_y": sy, "acc_x": sx},
        "fault_frequencies_hz": ff.to_dict(),
        "segment_steps": SEGMENT_STEPS,
        "return_forces": bool(return_forces),
        "notes": _event_notes(events),
    }
    metadata = {"rpm": op.rpm, "source": "bearingdx.simulate", "model": model,
                "defect": defect.to_dict(), "bearing": bearing.name,
                "radial_load_n": op.radial_load, "seed": int(seed),
                "internal_step_s": dt, "provenance": record, "warnings": list(warns)}
    signal = Signal(samples, fs, tuple(ulist), tuple(names), 0.0, metadata)
    states = {d: samples[:, names.index(f"disp_{d}")] for d in dofs}
    report(progress, 1.0, "done")
    return Simulation(
        signal=signal, events=events, bpfo_hz=ff.bpfo, internal_step_s=dt, n_steps=n_steps,
        wall_s=wall, model=model, defect=defect,
        forces=None if forces is None else ContactForces(forces, dt),
        states=states, final_state=y.copy(), warnings=warns, record=record)


def _event_notes(events: Events) -> list[str]:
    if events.t_loss is None or not len(events) or not np.any(np.isfinite(events.t_loss)):
        return []
    iv = float(np.nanmedian(events.t_recontact - events.t_entry))
    return [f"the ball loses contact inside the spall (massless-ball model): its load returns "
            f"{iv * 1e3:.3f} ms after entry (Events.t_recontact), where the model's exit "
            f"impulse is, while the physical exit ({events.regime}) is "
            f"{float(np.median(events.intervals)) * 1e3:.3f} ms after entry (Events.t_exit)"]


def _static_drop(bearing: Bearing, defect: Defect, phi: np.ndarray, theta_s: float) -> np.ndarray:
    """Additional displacement of each ball at angles ``phi`` (same law as the kernel)."""
    if isinstance(defect, Healthy):
        return np.zeros_like(phi)
    span = defect.span(bearing)
    if isinstance(defect, OuterRaceSpall):
        u = np.angle(np.exp(1j * (phi - defect.centre_angle)))
        arc = (u + 0.5 * span) / span * defect.length
    else:
        u = np.angle(np.exp(1j * (phi - theta_s - defect.centre_angle)))
        arc = (0.5 * span - u) / span * defect.length
    arc = np.where(np.abs(u) < 0.5 * span, arc, -1.0)
    return drop_profile(arc, defect.length, defect.depth, bearing.ball_diameter / 2.0,
                        defect.profile)
