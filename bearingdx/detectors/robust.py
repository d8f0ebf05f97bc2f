"""Robust multi-pass entry/exit detector (Sawalhi & Randall 2011; diagnosis notes).

Method
------
1. Two bands: the *exit* band around the structural resonance rung by the trailing-edge
   impulse (the context's demodulation band, e.g. from the kurtogram, else a small
   spectral-kurtosis search), and the *entry* band below it, where the low-frequency
   de-stressing step lives.
2. Exit impulses: local maxima of the exit-band envelope about one fault period apart (the
   period from the measured BPFO, so slip is included), above the noise floor. A pass whose
   peak was another burst of its own pass (the entry's, a ringing lobe's) is first moved
   onto the burst the median pass shows, when such passes are a minority
   (:func:`_realign_lobes`); then each pass is
   aligned on the median exit envelope (sub-sample cross-correlation). When the exit
   response beats, every pass is moved by -1, 0 or +1 beat onto the lobe the others sit on
   (:func:`unwrap_lobes`).
3. Synchronous average of the power envelopes over all passes, aligned on the exits with
   sub-sample precision (``upsample`` x fs grid, linear interpolation of the smooth
   envelope); passes with outlying energy are left out.
4. Exit onset (:func:`exit_onset`) in the best resolved of several wide bands
   (:func:`timing_bands`): the instant the impact's own amplitude reaches half its peak
   above the pedestal the unloading left (powers add), on the unsmoothed average; with beats,
   the lobe rising most above the profile one beat earlier. The band above the exit band
   overrides it when it shows the impact clearly later (the earlier rise was the unloading)
   and that burst recurs in the odd and in the even passes alike (one knock in one pass can
   make it on its own).
5. Entry instant: the first significant rise of the averaged entry envelope before the exit,
   found on the (beat-smoothed) average and timed at its half height on the unsmoothed one;
   the step/impulse and split-half checks decide whether it is an entry at all, and an
   entry closer to the exit than the entry band resolves (1.5/B, plus the band's onset lead:
   a sharp entry reads up to ~0.59/B early) is refused (:func:`entry_resolution_gate`).
   When the exit's largest lobe comes after a first lobe of the same burst that starts
   clearly after the entry, the exit onset is that first lobe's (:func:`first_lobe_of_burst`);
   so is it when another candidate timing band's onset comes clearly earlier (beyond 3
   combined sigmas: an impact starts its response in every band at once) and the chosen band
   shows a rise there - tried when the first lobe is not one, or proves to be the entry's
   own. The same picking on each pass, guided by the average, gives per-pass entry times.
6. The interval is measured again on the odd and on the even passes
   (:func:`split_half_dt`); a significant disagreement beyond 10 % of dt (the halves time
   different events, and nothing in the record tells which is the impact) leaves the
   interval unmeasured (:func:`halves_gate`, ``extra["exit_rejected_reason"]``). When the
   halves agree and the full average lies beyond 3 standard errors and 10 % from their
   mean, the full average locked on another lobe and the halves' mean is the interval
   (:func:`halves_consensus`, ``extra["halves_consensus"]``, a warning). Nor is it measured
   when the exit onset timed on the record's linear-prediction residual, where the ringing
   left by the entry is predicted away, lies clearly (3 sigma) off the signal's: that
   ringing interferes with the impact's response, or the trailing-edge kink was timed
   (:func:`_residual_conflict`).
7. When the per-pass intervals form two tight groups further apart than the entry band
   resolves (the passes timed two lobes of the entry's response) and the average sits on
   the shorter one, the interval is the longer group's: the entry is the first lobe
   (:func:`entry_lobe_mixture`, ``extra["entry_lobe_mixture"]``, a warning). A record
   holding many passes of which fewer than ``SPARSE_PASSES`` show an exit impulse is not
   measured (the halves cannot check it).

:meth:`RobustDetector.detect` runs these steps in this order, one module-level function each
(the private ``_`` helpers below the public ones).

Timing errors against the model's kinematic ground truth (entry at the leading edge, exit at
re-contact): docs/diagnosis.md, "Entry/exit detection and sizing".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numba import njit
from scipy.signal import fftconvolve

from ..errors import ParameterError
from ..preprocess import ar_residual
from ._dsp import (
    BandRecord,
    analytic_band,
    find_exit_peaks,
    kurtosis_band,
    onset_lead,
    periodic_band,
    rising_crossing,
    robust_floor,
    track_exit_peaks,
)
from .base import DetectionContext, Detections, DetectorBase, Parameter, check_input


def choose_bands(x: np.ndarray, fs: float, context: DetectionContext,
                 exit_band: tuple[float, ...] | None,
                 entry_band: tuple[float, ...] | None) -> tuple[tuple[float, float],
                                                              tuple[float, float], list[str]]:
    """Exit and entry bands (Hz): given, else from the context, else chosen here."""
    notes: list[str] = []
    nyq = fs / 2
    if exit_band is None:
        exit_band = context.band_hz
    if exit_band is None:
        exit_band = kurtosis_band(x, fs, min_freq=_entry_low(fs, context), levels=3)
        how = "a spectral-kurtosis search"
        # spectral kurtosis is fooled by isolated impulses: when its band does not show about
        # one impulse per ball pass, take the band whose envelope repeats at the fault rate
        env = np.abs(analytic_band(x - x.mean(), fs, *exit_band))
        expected = x.size / (context.fault_period * fs)
        n_k = find_exit_peaks(env, fs, context.fault_period).size
        if n_k < 0.5 * expected:
            alt = periodic_band(x, fs, _entry_low(fs, context), 1.0 / context.fault_period)
            env_a = np.abs(analytic_band(x - x.mean(), fs, *alt))
            if find_exit_peaks(env_a, fs, context.fault_period).size > n_k:
                exit_band = alt
                how = ("the strength of its fault-rate envelope lines (the kurtosis band held "
                       "too few impulses)")
        notes.append(f"exit band {exit_band[0]:.0f}-{exit_band[1]:.0f} Hz chosen by {how}")
    lo_x, hi_x = float(exit_band[0]), min(float(exit_band[1]), nyq)
    if not 0 <= lo_x < hi_x:
        raise ParameterError(f"exit band must be (low, high) with 0 <= low < high <= fs/2, "
                             f"got {exit_band}")
    if entry_band is None:
        entry_band = context.entry_band_hz
    if entry_band is None:
        # the entry step is a jump in acceleration: broadband, strongest at low frequency.
        # Its band reaches from well above the shaft harmonics up to the exit band's top,
        # so its envelope edge is sharp but the noise above the bearing's response is left out.
        entry_band = (_entry_low(fs, context), hi_x)
    lo_e, hi_e = float(entry_band[0]), min(float(entry_band[1]), nyq)
    if not 0 <= lo_e < hi_e:
        raise ParameterError(f"entry band must be (low, high) with 0 <= low < high <= fs/2, "
                             f"got {entry_band}")
    return (lo_x, hi_x), (lo_e, hi_e), notes


def beat_period(pw: np.ndarray, tau: np.ndarray, span: float) -> float:
    """Spacing (s) between the main burst of the averaged exit power profile (near tau = 0)
    and the next burst within ``span`` after it, when the envelope dips below half the main
    peak in between and comes back above a quarter of it (beating / ringing modes); 0 when
    the exit response decays without such beats."""
    from scipy.signal import find_peaks

    amp = np.sqrt(np.maximum(pw, 0.0))
    i0 = int(np.searchsorted(tau, 0.0))
    i1 = int(np.searchsorted(tau, span))
    seg = amp[i0:i1]
    if seg.size < 5 or seg.max() <= 0:
        return 0.0
    pk, _ = find_peaks(seg, prominence=0.15 * float(seg.max()))
    if pk.size < 2:
        return 0.0
    main = int(pk[np.argmax(seg[pk])])
    later = [int(k) for k in pk if k > main and seg[k] >= 0.25 * seg[main]]
    if not later:
        return 0.0
    k = later[0]
    if seg[main:k + 1].min() > 0.5 * seg[main]:
        return 0.0
    return float(tau[i0 + k] - tau[i0 + main])


def measured_period(t_exit: np.ndarray, period: float) -> float:
    """Mean ball-pass period (s) from the exit instants, slip included.

    Least-squares slope of t_k against the pass number k. The pass numbers are counted
    from consecutive gaps, k_i = k_(i-1) + round((t_i - t_(i-1)) / P), P the nominal period
    refined once by the first fit: numbering every pass from the first one,
    round((t_k - t_0) / P), is off by one from k ~ 1 / (2 s) on (s the slip; 25-35 passes
    at 1.5-2 % slip), which made the period *shorter* than the slip-free one.

    Parameters
    ----------
    t_exit : ndarray
        Exit instants (s); NaN entries are ignored, missed passes allowed.
    period : float
        Nominal (slip-free) fault period (s), used to count the passes in each gap.

    Returns
    -------
    float
        The period (s); NaN with fewer than 3 passes or 3 distinct pass numbers.
    """
    t = np.sort(t_exit[np.isfinite(t_exit)])
    if t.size < 3:
        return math.nan
    est = period
    slope = math.nan
    for _ in range(2):
        k = np.concatenate(([0.0], np.cumsum(np.maximum(1.0, np.round(np.diff(t) / est)))))
        if np.unique(k).size < 3:
            return math.nan
        slope = float(np.polyfit(k, t, 1)[0])
        est = slope
    return slope


def _entry_low(fs: float, context: DetectionContext) -> float:
    """Low edge of the default bands: above the shaft and fault-rate harmonics."""
    return max(8.0 * context.fault_frequencies.bpfo, 0.01 * fs)


def exit_onsets(env: np.ndarray, fs: float, period: float, threshold: float,
                peaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sub-sample exit instants (s) at the half-height of each peak's rising edge, and each
    peak's SNR over the envelope floor."""
    base, sig = robust_floor(env)
    back = max(2, int(0.2 * period * fs))
    t = np.full(peaks.size, np.nan)
    snr = np.zeros(peaks.size)
    for k, p in enumerate(peaks):
        h = env[p]
        idx = rising_crossing(env, base + threshold * (h - base), p - back, p)
        t[k] = idx / fs
        snr[k] = (h - base) / max(sig, 1e-300)
    return t, snr


def timing_bands(band_x: tuple[float, float], low: float, fs: float
                 ) -> list[tuple[float, float]]:
    """Candidate bands (Hz) to time the exit onset in: every band from an octave edge
    f_0 x 2^k, f_0 = max(``low``, the exit band's low edge) (up to the exit band's low
    edge x 2; no lower, where the entry step and the unloading dominate) to an edge at least
    4 x higher or to 0.95 fs/2 (when none fits, the exit band widened to twice its width).
    Wide bands: a zero-phase band-limited onset is smeared over
    ~1/bandwidth, so only a band several octaves wide resolves it to a small fraction of a
    millisecond."""
    top = 0.95 * fs / 2
    los = []
    f = max(low, band_x[0])
    while f < min(2.0 * max(band_x[0], low), top / 4):
        los.append(f)
        f *= 2.0
    out = []
    for lo in los:
        his = [lo * 2.0**k for k in range(2, 12) if lo * 2.0**k < 0.8 * top] + [top]
        out += [(float(lo), float(hi)) for hi in his]
    return out or [(band_x[0], min(top, 2 * band_x[1] - band_x[0]))]


#: Where the exit onset is searched around the aligned exits (fractions of the fault period).
EXIT_WINDOW = (-0.03, 0.06)


def exit_onset(pw: np.ndarray, tau: np.ndarray, base: np.ndarray, period: float,
               bandwidth: float, threshold: float = 0.5,
               window: tuple[float, float] = EXIT_WINDOW, lobe_span: float = 0.0,
               first_lobe: bool = False) -> tuple[float, float] | None:
    """Onset (s, relative to the alignment) of the exit impact in a floor-removed averaged
    power profile ``pw`` and its timing uncertainty (s).

    The impact is the largest power peak within ``window`` (periods) or, when the response
    beats with period ``lobe_span`` (s), of the lobes within two beats before that peak
    reaching half its amplitude, the one rising most above the profile one beat earlier.
    The onset is the instant the impact's own amplitude reaches ``threshold`` of its peak,
    the power of the pedestal (lowest power in the 0.05 period before the peak: what the
    unloading left, or the floor) removed - powers of incoherent parts add - interpolated.
    Uncertainty: the noise jitter of that crossing, sigma / slope (sigma the robust scatter
    of ``pw`` over the pre-entry samples ``base``, a boolean mask; the power slope at the
    crossing), combined with the band's onset resolution 1 / ``bandwidth``.
    With ``first_lobe`` (and no beats) the impact is the first lobe of the burst whose
    largest lobe is that peak (:func:`first_lobe_of_burst`).
    None when the peak is not 6 sigma clear or no rise is found."""
    from scipy.signal import find_peaks

    step = tau[1] - tau[0]
    _, sig = robust_floor(pw[base])
    j0 = int(np.searchsorted(tau, window[0] * period))
    j1 = int(np.searchsorted(tau, window[1] * period))
    if j1 - j0 < 3:
        return None
    jp = j0 + int(np.argmax(pw[j0:j1]))
    if pw[jp] < 6.0 * max(sig, 1e-300):
        return None
    if lobe_span > 0:
        # beating modes make lobes one beat apart, before the impact (the entry's ringing)
        # and after it (the impact's own beats, decaying): the impact's lobe is the one that
        # jumps highest above the lobe one beat before it
        amp = np.sqrt(np.maximum(pw, 0.0))
        nb = max(1, int(lobe_span / step))
        jl = max(j0, jp - 2 * nb)
        lobes, _ = find_peaks(amp[jl:jp + 1])
        lobes = [jl + int(k) for k in lobes if amp[jl + k] >= 0.5 * amp[jp]] or [jp]
        jumps = [amp[k] - amp[max(0, k - 3 * nb // 2):max(1, k - nb // 2)].max()
                 for k in lobes]
        jp = lobes[int(np.argmax(jumps))]
    elif first_lobe:
        jp = first_lobe_of_burst(np.sqrt(np.maximum(pw, 0.0)), jp,
                                 max(2, int(0.05 * period / step)))
    jm0 = max(0, jp - max(2, int(0.05 * period / step)))
    jm = jm0 + int(np.argmin(pw[jm0:jp + 1]))
    if jp - jm < 1:
        return None
    level = pw[jm] + threshold**2 * (pw[jp] - pw[jm])
    ix = rising_crossing(pw, level, jm, jp)
    if not math.isfinite(ix):
        return None
    k = min(int(ix), tau.size - 2)
    slope = (pw[k + 1] - pw[k]) / step
    if slope <= 0:
        return None
    unc = math.hypot(max(sig, 1e-300) / slope, 1.0 / bandwidth)
    return float(np.interp(ix, np.arange(tau.size), tau)), unc


def first_lobe_of_burst(amp: np.ndarray, jp: int, span: int) -> int:
    """Index of the first lobe of the burst whose largest lobe is at ``jp`` in an amplitude
    profile ``amp``: walking back at most ``span`` samples at a time, a preceding local
    maximum reaching half the largest lobe and followed by a dip below half its own height
    is an earlier lobe of the same response (modes that beat or ring up after the impact
    put their largest lobe after its first one); the walk repeats from it. An impact starts
    its response in every band at once, so its onset is the first lobe's, not the
    largest's."""
    from scipy.signal import find_peaks

    top = amp[jp]
    while True:
        lo = max(0, jp - span)
        if jp - lo < 3:
            return jp
        pk, _ = find_peaks(amp[lo:jp])
        prev = [lo + int(k) for k in pk
                if amp[lo + k] >= 0.5 * top and amp[lo + k:jp].min() < 0.5 * amp[lo + k]]
        if not prev:
            return jp
        jp = prev[-1]


def unwrap_lobes(env: np.ndarray, fs: float, t_exit: np.ndarray, beat: float,
                 n_iter: int = 3) -> tuple[np.ndarray, int]:
    """Bring every pass's exit pick onto the same lobe of a beating response.

    With beating modes each pass's own pick lands on the rising edge of its largest lobe,
    the impact's or a beat before or after it, at random from pass to pass; an average over
    such a mixture shows both. Each pass's envelope window (-2 .. +3 beats around its pick)
    is compared with the median window at shifts of -1, 0 and +1 ``beat`` (s) and moved by
    the shift that correlates best; repeated ``n_iter`` times. Which lobe is the impact is
    decided afterwards on the now unmixed average (:func:`exit_onset`). Returns the moved
    times and how many passes moved."""
    step = 1.0 / (2 * fs)
    tau = np.arange(-2.0 * beat, 3.0 * beat, step)
    t = t_exit.copy()
    moved = np.zeros(t.size, dtype=bool)
    for _ in range(n_iter):
        win, used = aligned_windows(env, fs, t, tau)
        if used.size < 4:
            break
        tpl = np.median(win, axis=0)
        tpl = tpl - tpl.mean()
        best = np.zeros(used.size)
        score = np.full(used.size, -np.inf)
        for shift in (-beat, 0.0, beat):
            w, u = aligned_windows(env, fs, t[used] + shift, tau)
            c = np.full(used.size, -np.inf)
            w = w - w.mean(axis=1, keepdims=True)
            norm = np.linalg.norm(w, axis=1) * np.linalg.norm(tpl)
            c[u] = (w @ tpl) / np.where(norm > 0, norm, 1.0)
            better = c > score + (0.0 if shift == 0.0 else 0.02)
            if shift == 0.0:
                better = c >= score - 0.02
            best = np.where(better, shift, best)
            score = np.where(better, c, score)
        if not np.any(best):
            break
        t[used] = t[used] + best
        moved[used] |= best != 0
    return t, int(moved.sum())


def aligned_windows(env: np.ndarray, fs: float, t_ref: np.ndarray, tau: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Envelope sampled at ``t_ref[i] + tau`` for every pass whose window lies in the record;
    returns (windows (n_ok, len(tau)), index of the passes used)."""
    n = env.size
    ok = np.flatnonzero((t_ref + tau[0] >= 0) & ((t_ref + tau[-1]) * fs <= n - 2)
                        & np.isfinite(t_ref))
    if ok.size == 0:
        return np.empty((0, tau.size)), ok
    return _interp_rows(np.ascontiguousarray(env, dtype=np.float64),
                        np.ascontiguousarray(t_ref[ok], dtype=np.float64),
                        np.ascontiguousarray(tau, dtype=np.float64), float(fs)), ok


@njit(cache=True, nogil=True)
def _interp_rows(env: np.ndarray, t0: np.ndarray, tau: np.ndarray, fs: float) -> np.ndarray:
    """``env`` linearly interpolated at ``(t0[i] + tau[j]) * fs`` samples, one row per t0
    (the windows of every pass are the detector's largest array: a compiled loop makes
    no temporaries)."""
    n = env.size
    out = np.empty((t0.size, tau.size))
    for i in range(t0.size):
        for j in range(tau.size):
            pos = (t0[i] + tau[j]) * fs
            k = int(np.floor(pos))
            frac = pos - k
            out[i, j] = env[k] * (1 - frac) + env[min(k + 1, n - 1)] * frac
    return out


def entry_onset(pw: np.ndarray, tau: np.ndarray, threshold: float, rise: float,
                base_stop: float, search_start: float, n_sigma: float = 6.0
                ) -> tuple[float, float]:
    """Entry instant (relative to the exit, s) and its strength.

    ``pw`` is a floor-removed *power* profile (mean |a|^2 minus the noise power), so noise
    fluctuates symmetrically about zero there. The entry is the first rise after
    ``search_start`` above ``n_sigma`` robust sigmas of the pre-entry baseline
    (tau <= ``base_stop``); its instant is the half-height point (``threshold``) of the
    *amplitude* sqrt(pw) between zero and the local maximum within ``rise`` s - or, when
    the profile still rises at the end of that window (the first crossing was a weak
    forerunner of the lobe), the lobe's own first maximum, if it comes more than
    ``rise`` / 2 before the exit. The crossing is that of the rise's first lobe to reach the
    level (a dip before a larger lobe of the entry's ringing does not restart the rise).
    Returns (NaN, 0) when no rise is found.
    """
    step = tau[1] - tau[0]
    _, sig = robust_floor(pw[tau <= base_stop])
    i_s = int(np.searchsorted(tau, search_start))
    i_0 = int(np.searchsorted(tau, 0.0))
    if i_0 <= i_s + 2:
        return math.nan, 0.0
    seg = pw[i_s:i_0 + 1]
    peak_all = float(seg.max())
    sig = max(sig, 1e-9 * max(peak_all, 1e-300))
    level = max(n_sigma * sig, 0.01 * peak_all)
    up = np.flatnonzero(seg > level)
    if up.size == 0:
        return math.nan, 0.0
    i_c = i_s + int(up[0])
    i_p_end = min(i_c + max(2, int(rise / step)), i_0)
    i_p = i_c + int(np.argmax(pw[i_c:i_p_end + 1]))
    i_clear = int(np.searchsorted(tau, -0.5 * rise))
    if i_p == i_p_end < i_clear:
        # still rising at the end of the rise window (the crossing was on a weak forerunner
        # of the lobe): the reference is the lobe's own maximum - half the height of a flank
        # is not the lobe's half height - when it has one clear of the exit's own rise
        # (1/B of the band before the exit, B = 2 / rise)
        falls = np.flatnonzero(np.diff(pw[i_p:i_clear + 1]) < 0)
        if falls.size:
            i_p += int(falls[0])
    amp = np.sqrt(np.maximum(pw, 0.0))
    a_half = threshold * amp[i_p]
    # the rise's first lobe to reach that level: the entry starts its response with its first
    # lobe, and a dip before a larger lobe of the ringing does not restart it
    j = i_c + int(np.argmax(amp[i_c:i_p + 1] >= a_half))
    idx = rising_crossing(amp, a_half, i_s, j)
    if not math.isfinite(idx):
        return math.nan, 0.0
    return float(np.interp(idx, np.arange(tau.size), tau)), float(pw[i_p] / sig)


def _entry_rise(smoothed: np.ndarray, raw: np.ndarray | None, tau: np.ndarray,
                threshold: float, rise: float, w_pre: float, lobe_span: float
                ) -> tuple[float, float]:
    """Entry instant (s, relative to the exit) and strength (:func:`entry_onset`) found on
    the (beat-smoothed) profile ``smoothed`` and, when the unsmoothed ``raw`` is given,
    timed on it within a beat ``lobe_span`` (s) plus the rise time ``rise`` (s)."""
    tau_a, strength = entry_onset(smoothed, tau, threshold, rise, base_stop=-w_pre,
                                  search_start=-w_pre)
    if raw is not None and math.isfinite(tau_a):
        # the boxcar merged the beats to find the rise, but it moves the half-height of
        # a hump earlier by up to half its length: time the rise on the unsmoothed average
        tau_r, _ = entry_onset(raw, tau, threshold, rise, base_stop=-w_pre,
                               search_start=tau_a - 0.5 * lobe_span - rise)
        if math.isfinite(tau_r) and abs(tau_r - tau_a) <= lobe_span + rise:
            tau_a = tau_r
    return tau_a, strength


def template_shifts(win: np.ndarray, template: np.ndarray, step: float, max_lag: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Per-row shift (s) that best aligns each row of ``win`` with ``template`` (both sampled
    every ``step`` s): cross-correlation over integer lags up to ``max_lag`` refined by a
    parabola; also the normalised correlation at the best lag."""
    nl = max(1, int(round(max_lag / step)))
    m = win.shape[1]
    if m <= 2 * nl + 2:
        return np.zeros(win.shape[0]), np.zeros(win.shape[0])
    tpl = template[nl:m - nl] - template[nl:m - nl].mean()
    lags = np.arange(-nl, nl + 1)
    if nl <= 16:
        c = np.empty((win.shape[0], lags.size))
        for j, lag in enumerate(lags):
            seg = win[:, nl + lag:m - nl + lag]
            c[:, j] = (seg - seg.mean(axis=1, keepdims=True)) @ tpl
    else:  # many lags: the same products by FFT (tpl sums to zero, so no segment means;
        # the loop above stays for the few lags of the fine alignment, whose bits it fixes)
        c = fftconvolve(win, tpl[None, ::-1], mode="valid", axes=1)
    k = np.clip(np.argmax(c, axis=1), 1, lags.size - 2)
    r = np.arange(win.shape[0])
    a, b, cc = c[r, k - 1], c[r, k], c[r, k + 1]
    den = a - 2 * b + cc
    frac = np.where(den < 0, 0.5 * (a - cc) / np.where(den < 0, den, -1.0), 0.0)
    shift = (lags[k] + np.clip(frac, -1, 1)) * step
    norm = np.linalg.norm(win[:, nl:m - nl] - win[:, nl:m - nl].mean(axis=1, keepdims=True),
                          axis=1) * np.linalg.norm(tpl)
    quality = np.where(norm > 0, b / np.where(norm > 0, norm, 1.0), 0.0)
    return shift, quality


def align_to_template(env: np.ndarray, fs: float, t_ref: np.ndarray, tau: np.ndarray,
                      max_lag: float, step: float) -> np.ndarray:
    """Refine the instants ``t_ref`` (s) so each pass's envelope window best matches the
    median window (cross-correlation, sub-sample)."""
    win, used = aligned_windows(env, fs, t_ref, tau)
    if used.size < 2:
        return t_ref
    tpl = np.median(win, axis=0)
    shifts, _ = template_shifts(win, tpl, step, max_lag)
    out = t_ref.copy()
    out[used] = t_ref[used] + shifts
    return out

def inlier_passes(win: np.ndarray, n_mad: float = 6.0) -> np.ndarray:
    """Rows of ``win`` whose total energy is not far above the others' (robust z-score)."""
    e = np.log(np.maximum(win.sum(axis=1), 1e-300))
    med = np.median(e)
    mad = 1.4826 * np.median(np.abs(e - med))
    return e <= med + n_mad * max(mad, 0.05)


def power_profile(win: np.ndarray, base_mask: np.ndarray, how: str = "mean") -> np.ndarray:
    """Floor-removed power profile <|a|^2> - floor of aligned power-envelope windows, the
    floor being the pre-entry level (the noise power)."""
    avg = np.mean(win, axis=0) if how == "mean" else np.median(win, axis=0)
    return avg - float(np.median(avg[base_mask]))


def _smoothed(profile: np.ndarray, kernel: np.ndarray | None) -> np.ndarray:
    """``profile`` convolved with the boxcar ``kernel`` (same length); unchanged for None."""
    return profile if kernel is None else np.convolve(profile, kernel, mode="same")


#: A burst that recurs in every pass is about as strong in the average of the odd passes as
#: in that of the even ones: the weaker half must reach this fraction of the stronger's
#: power (half its amplitude); one unrelated impulse in one pass's window shows in one
#: half only.
HALVES_BALANCE = 0.25

#: Significance (robust sigmas of the pre-entry baseline) the entry rise must reach in each
#: half (odd / even passes) of the record: 3 sigma, a one-sided false-alarm probability of
#: ~1e-3 per half for Gaussian noise, so both halves together ~1e-6.
HALF_SIGMA = 3.0
#: Significance (robust sigmas of the pre-entry baseline) of the exit peak in the band above
#: the exit band for that band to time the impact (a clear, not a marginal, event).
EXIT_SIGMA = 10.0


def impulse_check_band(band_x: tuple[float, float], band_e: tuple[float, float], fs: float
                       ) -> tuple[float, float]:
    """Band (Hz) where an impulse is sharpest and a de-stressing step weakest relative to it:
    everything above the exit band up to 0.95 fs/2 when the sampling rate leaves room (at
    least half the exit band's width), else the upper half of the exit band."""
    top = 0.95 * fs / 2
    width = band_x[1] - band_x[0]
    if top - band_x[1] >= 0.5 * width:
        return band_x[1], top
    mid = 0.5 * (band_x[0] + min(band_x[1], top))
    return max(mid, band_e[0]), min(band_x[1], top)


def impulse_ratio(pw: np.ndarray, tau: np.ndarray, tau_a: float, rise: float,
                  exit_span: float, sig: float, n_sigma: float = 6.0) -> float:
    """Peak power of a floor-removed profile ``pw`` around a candidate entry ``tau_a`` (s,
    before the exit at tau = 0) over its peak at the exit, in a band above the entry step.

    The exit impact is an impulse (flat force spectrum); the entry is a de-stressing step
    whose force spectrum falls as 1/f. Through the same transfer path, in a high band the
    step is therefore *weaker* than the impulse that follows it: a candidate at least as
    strong as the "exit" there is itself an impulse (an earlier impact, or the first lobe of
    beating modes whose second lobe was taken for the exit), not an entry. NaN when neither
    event stands ``n_sigma`` robust sigmas (``sig``) above the noise there (no evidence).
    """
    cand = (tau >= tau_a - 0.25 * rise) & (tau <= min(tau_a + rise, 0.25 * tau_a))
    ex = (tau >= 0.0) & (tau <= exit_span)
    if not cand.any() or not ex.any():
        return math.nan
    e_a, e_c = float(pw[cand].max()), float(pw[ex].max())
    if max(e_a, e_c) < n_sigma * sig:
        return math.nan
    return e_a / max(e_c, 1e-300)


def halves_peak_sigma(win: np.ndarray, base_mask: np.ndarray, how: str, sel: np.ndarray,
                      smooth_kernel: np.ndarray | None) -> tuple[float, float]:
    """Peak power within ``sel`` (a boolean mask over the window samples) of the averages
    of the odd and of the even passes of ``win`` separately, each over the robust sigma of
    that half's baseline ``base_mask``: whether an event recurs in independent halves of the
    passes, as one in every pass does, or was made by a few passes. NaN when a half has
    fewer than two passes or ``sel`` is empty."""
    out = []
    for rows in (win[0::2], win[1::2]):
        if rows.shape[0] < 2 or not sel.any():
            return math.nan, math.nan
        prof = _smoothed(power_profile(rows, base_mask, how), smooth_kernel)
        _, sig = robust_floor(prof[base_mask])
        out.append(float(prof[sel].max()) / max(sig, 1e-300))
    return out[0], out[1]


def split_half_entry(win: np.ndarray, base_mask: np.ndarray, tau: np.ndarray, how: str,
                     tau_a: float, rise: float, smooth_kernel: np.ndarray | None
                     ) -> tuple[float, float]:
    """Significance of the entry rise at ``tau_a`` (s, relative to the exit) on the averages
    of the odd and of the even passes separately (:func:`halves_peak_sigma`): each half's
    peak power within [tau_a - rise / 4, tau_a + rise] (and before half the interval). A
    real entry stands out in both independent halves; a rise made by a few passes or by
    noise does not."""
    sel = (tau >= tau_a - 0.25 * rise) & (tau <= min(tau_a + rise, 0.5 * tau_a))
    return halves_peak_sigma(win, base_mask, how, sel, smooth_kernel)


def split_half_dt(win_e: np.ndarray, win_t: np.ndarray, tau: np.ndarray,
                  base_mask: np.ndarray, period: float, bandwidth: float, p: dict,
                  rise: float, smooth_kernel: np.ndarray | None, lobe_span: float,
                  window: tuple[float, float], first_lobe: bool = False
                  ) -> tuple[float, float]:
    """Entry-exit interval (s) measured on the averages of the odd and of the even passes
    separately, each with the full record's rules: the exit onset in the timing band
    (windows ``win_t``, :func:`exit_onset` within the full record's search ``window``,
    periods) and the entry as the first significant rise of the entry band (windows
    ``win_e``, :func:`entry_onset`, on the beat-smoothed average, timed on the unsmoothed
    one). (odd passes' interval, even passes'); NaN for a half where either event is not
    found."""
    out = []
    for sl in (slice(0, None, 2), slice(1, None, 2)):
        if win_e[sl].shape[0] < 2:
            return math.nan, math.nan
        pw_t = power_profile(win_t[sl], base_mask, p["average"])
        got = exit_onset(pw_t, tau, base_mask, period, bandwidth, p["threshold"],
                         window=window, lobe_span=lobe_span, first_lobe=first_lobe)
        raw = power_profile(win_e[sl], base_mask, p["average"])
        tau_a, _ = _entry_rise(_smoothed(raw, smooth_kernel),
                               raw if smooth_kernel is not None else None, tau,
                               p["threshold"], rise, p["max_dt_fraction"] * period, lobe_span)
        out.append((got[0] if got is not None else math.nan) - tau_a)
    return out[0], out[1]


#: Fewest exit impulses a record that holds at least twice as many passes must show for its
#: interval to be measured: the halves (:func:`split_half_dt`, :func:`halves_gate`) then
#: average >= 5 passes each, and the per-pass spread is known to ~25 % (1 / sqrt(2 (n-1))).
SPARSE_PASSES = 10

#: Significance (in standard errors of their difference) beyond which the odd- and
#: even-pass intervals disagree (3 sigma: a two-sided false alarm of ~0.3 % for Gaussian
#: pass-to-pass noise).
HALVES_Z = 3.0
#: A halves disagreement smaller than this fraction of the interval is within the accuracy
#: the sizing aims at (10 %, the issue's largest acceptable error) and is not acted on; a
#: larger significant one leaves the interval unmeasured (docs/diagnosis.md, "Sixth
#: round").
HALVES_TOLERANCE = 0.1


def exit_lobe_conflict(tau_c: float, unc: float, onsets: list[tuple[float, float]],
                       beat: float) -> str:
    """Why the exit onset ``tau_c`` (s, uncertainty ``unc``) of the best resolved timing band
    cannot be trusted when the exit response beats (period ``beat``, s): another candidate
    band's onset (``onsets``: (onset, uncertainty), s) lies more than ``HALVES_Z`` combined
    standard errors *and* more than half a beat from it ('' when none does, or without
    beats).

    An impact starts its response in every band at once, so the bands' onsets agree within
    their uncertainties. With beats the response is a train of lobes one beat apart and each
    band picks the lobe that jumps most (:func:`exit_onset`); bands that disagree by a lobe
    time different events - the impact and a beat of its ringing, or a bottoming impact and
    the exit - and nothing in the average tells which lobe is the exit (the earlier was right
    in some model records, the later in others: docs/diagnosis.md, "Exit lobes the bands
    disagree on"). The interval is then not measured."""
    if not beat or not math.isfinite(tau_c):
        return ""
    far = [(o, u) for o, u in onsets
           if abs(o - tau_c) > max(HALVES_Z * math.hypot(u, unc), 0.5 * beat)]
    if not far:
        return ""
    o, u = min(far, key=lambda v: v[1])
    d = abs(o - tau_c)
    return (f"the exit onset is ambiguous: another timing band puts it {d * 1e3:.3g} ms "
            f"{'earlier' if o < tau_c else 'later'} than the best resolved one does "
            f"({d / beat:.1f} beats of the exit's ringing, {d / math.hypot(u, unc):.0f} "
            "standard errors): the bands time different lobes, so the interval is not "
            "measured")


def _insignificant(diff: float, se: float, ref: float) -> bool:
    """A difference (s) within ``HALVES_Z`` of its standard error ``se`` or within
    ``HALVES_TOLERANCE`` of the interval ``ref`` (s): not acted on."""
    return diff <= HALVES_Z * se or diff <= HALVES_TOLERANCE * ref


def halves_gate(dt: float, half_dt: tuple[float, float], per_pass: np.ndarray) -> str:
    """Why the odd- and even-pass intervals ``half_dt`` (s, :func:`split_half_dt`) do not
    confirm the record's ``dt`` (s); '' when they do or cannot be compared. Their
    difference has a standard error of 2 s / sqrt(n) (s the per-pass scatter of the
    ``per_pass`` intervals, n of them; each half is a mean over n / 2). A difference beyond
    ``HALVES_Z`` of that *and* beyond ``HALVES_TOLERANCE`` dt means the halves time
    different events - an exit a lobe of the ringing apart, the trailing-edge kink before
    the impact, an entry a lobe late - and neither the halves nor the full average tell
    which one is the impact (choosing the earlier exit was right on some model records and
    wrong on as many others: docs/diagnosis.md, "Sixth round"), so the interval is not
    measured."""
    a, b = half_dt
    if not (math.isfinite(a) and math.isfinite(b)) or per_pass.size < 4:
        return ""
    diff = abs(a - b)
    se = 2.0 * float(np.std(per_pass, ddof=1)) / math.sqrt(per_pass.size)
    if _insignificant(diff, se, dt):
        return ""
    return (f"the odd and the even passes give entry-exit intervals of {a * 1e3:.4g} and "
            f"{b * 1e3:.4g} ms ({diff / max(se, 1e-300):.0f} standard errors apart, "
            f"{diff / dt:.0%} of the interval): the two halves of the record time different "
            "events (a lobe of the exit's ringing, the trailing-edge kink, or another rise) "
            "and nothing tells which is the impact, so the interval is not measured; the "
            "double impact is not resolved")


def halves_consensus(dt: float, half_dt: tuple[float, float], per_pass: np.ndarray,
                     band_e: tuple[float, float]) -> tuple[float, str]:
    """The odd- and even-pass intervals' consensus when the full average contradicts it.

    The full record's interval ``dt`` (s) and the mean m of the halves ``half_dt`` (s,
    :func:`split_half_dt`) are the same estimate from the same passes (each half is an
    average over half of them), so they differ only by noise: with s the per-pass scatter
    of the ``per_pass`` intervals (n of them), m has a standard error s / sqrt(n) and so
    does dt; their difference, taken as independent (conservative), sqrt(2) s / sqrt(n).
    When the halves agree with each other (the :func:`halves_gate` acceptance: within
    ``HALVES_Z`` standard errors of their difference, or within ``HALVES_TOLERANCE`` of m),
    m lies beyond the exit's smear in the entry band (:func:`entry_resolution_gate`
    without the onset lead: closer, the halves timed the smear, no event), and dt lies
    beyond ``HALVES_Z`` standard errors *and* ``HALVES_TOLERANCE`` of m from it, the full
    average locked on another event (a lobe one beat away) that neither half shows; two
    independent halves agreeing outweigh it. Returns (m, warning) then, else (NaN, '')."""
    a, b = half_dt
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(dt)) or per_pass.size < 4:
        return math.nan, ""
    if a <= 0 or b <= 0:
        return math.nan, ""
    m = 0.5 * (a + b)
    s = float(np.std(per_pass, ddof=1))
    se_diff = 2.0 * s / math.sqrt(per_pass.size)
    if not _insignificant(abs(a - b), se_diff, m):
        return math.nan, ""
    if entry_resolution_gate(m, band_e, 0.0):
        return math.nan, ""
    se_full = math.sqrt(2.0) * s / math.sqrt(per_pass.size)
    off = abs(dt - m)
    if _insignificant(off, se_full, m):
        return math.nan, ""
    return m, (f"the full average gives an entry-exit interval of {dt * 1e3:.4g} ms, but the "
               f"odd and the even passes agree on {a * 1e3:.4g} and {b * 1e3:.4g} ms "
               f"({off / max(se_full, 1e-300):.0f} standard errors from the full average): "
               "the full average locked on another event (a lobe of the exit's ringing) "
               f"that neither half shows; the halves' mean {m * 1e3:.4g} ms is used")


def two_groups(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The best split of the values ``v`` into a low and a high group (least within-group
    sum of squares, each group >= 2 values) and Ashman's D of the split,
    sqrt(2) |m_high - m_low| / sqrt(s_low^2 + s_high^2): how far apart the groups are in
    units of their own spread. The best split of one Gaussian sample already gives D ~ 2.7
    (2.1-3.6 on the per-pass intervals of our campaign records, up to ~6 on 20 values by
    chance: ``MIXTURE_D``); two separate events give far more."""
    v = np.sort(np.asarray(v, dtype=float))
    n = v.size
    if n < 4:
        return v, v[:0], 0.0
    k = np.arange(2, n - 1)
    c1, c2 = np.cumsum(v), np.cumsum(v**2)
    ss_lo = c2[k - 1] - c1[k - 1] ** 2 / k
    ss_hi = (c2[-1] - c2[k - 1]) - (c1[-1] - c1[k - 1]) ** 2 / (n - k)
    j = int(k[np.argmin(ss_lo + ss_hi)])
    lo, hi = v[:j], v[j:]
    spread = math.sqrt(lo.var() + hi.var())
    d = math.sqrt(2.0) * (hi.mean() - lo.mean()) / max(spread, 1e-300)
    return lo, hi, float(d)


#: Ashman's D beyond which the per-pass intervals are two groups, not one noisy one
#: (:func:`two_groups`). One Gaussian sample split in two, the smaller part >= 25 %, gives a
#: median D of 3.1 and a 99.9th percentile of 5.7 at 20 values, 4.1 at 40 (3000 draws
#: each; Student t3 samples less), so at >= ``MIXTURE_MIN_PASSES`` values a D of 6 is two
#: events.
MIXTURE_D = 6.0
MIXTURE_MIN_PASSES = 20
#: The smaller group must hold at least this fraction of the passes: a handful of passes
#: picking another lobe is pass-to-pass noise, which the 5-MAD rule already handles.
MIXTURE_FRACTION = 0.25


def entry_lobe_mixture(per_pass: np.ndarray, dt: float, band_e: tuple[float, float]
                       ) -> tuple[float, float, str]:
    """The entry of a record whose passes time two different lobes of it.

    The entry's response in a narrow, low entry band can ring in lobes (beating modes) of
    similar height, so each pass's own pick (the half height of its largest rise) lands on
    the first or a later lobe by noise, and the per-pass intervals ``per_pass`` (s) form
    two tight groups one lobe apart (:func:`two_groups` over >= ``MIXTURE_MIN_PASSES``
    passes, D >= ``MIXTURE_D``, the smaller >= ``MIXTURE_FRACTION`` of the passes, further
    apart than the entry band's resolution 1 / B of ``band_e`` (Hz), so two events). The
    entry is where the de-stressing starts, the *first* lobe: the longer group. When the
    averaged interval ``dt`` (s) sits on the shorter group, the average was timed on a
    later lobe. Returns (the longer group's median interval, the boundary between the
    groups (s; passes below it timed the later lobe), warning) then, else (NaN, NaN, '')."""
    v = per_pass[np.isfinite(per_pass)]
    if v.size < MIXTURE_MIN_PASSES or not math.isfinite(dt):
        return math.nan, math.nan, ""
    lo, hi, d = two_groups(v)
    sep = float(np.median(hi) - np.median(lo))
    if (d < MIXTURE_D or min(lo.size, hi.size) < MIXTURE_FRACTION * v.size
            or sep < 1.0 / (band_e[1] - band_e[0])
            or abs(dt - np.median(lo)) >= abs(dt - np.median(hi))):
        return math.nan, math.nan, ""
    m = float(np.median(hi))
    return m, 0.5 * (lo.max() + hi.min()), (
        f"the passes time the entry on two lobes {sep * 1e3:.3g} ms apart ({hi.size} give "
        f"{m * 1e3:.4g} ms, {lo.size} give {np.median(lo) * 1e3:.4g} ms; Ashman's D {d:.1f}) "
        f"and the average was timed on the later one: the entry is the first lobe (the "
        f"de-stressing starts there), so the interval is {m * 1e3:.4g} ms, the median of the "
        "passes that timed it")


#: Shortest entry-exit interval the entry band resolves, in units of its 1/B, on top of the
#: band's onset lead: a zero-phase band-limited envelope of width B smears the exit impact
#: over ~1/B before it, and the entry is timed half a rise (~0.5/B) into its own rise, so
#: closer than 1.5/B the entry's half-height sits on the exit's smear. (It was 1/B, the
#: smear alone; docs/diagnosis.md, "Sixth round".)
ENTRY_RESOLUTION = 1.5


def entry_resolution(band_e: tuple[float, float], lead: float) -> float:
    """Shortest entry-exit interval (s) the entry band ``band_e`` (Hz) of onset lead
    ``lead`` (s) resolves: ``ENTRY_RESOLUTION`` / B + ``lead``."""
    return ENTRY_RESOLUTION / (band_e[1] - band_e[0]) + lead


def entry_resolution_gate(dt: float, band_e: tuple[float, float], lead: float) -> str:
    """'' when an entry ``dt`` (s) before the exit can be told from the exit in the entry
    band ``band_e`` (Hz) whose onset lead (:func:`onset_lead`) is ``lead`` (s).

    Closer than ``ENTRY_RESOLUTION`` / B before the exit, the rise can be the exit impact's
    own smear in that band, or an entry timed on it. The test is on the shortest true
    interval the reading allows, ``dt`` - ``lead``: a sharp entry reads up to ``lead``
    early, so a measured ``dt`` just past 1.5/B can come from a true interval the band does
    not resolve (docs/diagnosis.md, "Eleventh round")."""
    res = entry_resolution(band_e, lead)
    if dt >= res:
        return ""
    return (f"the entry candidate {dt * 1e3:.3g} ms before the exits is closer than the entry "
            f"band resolves, {ENTRY_RESOLUTION:g}/B + its onset lead = {res * 1e3:.3g} ms "
            f"({band_e[0]:.0f}-{band_e[1]:.0f} Hz: its envelope smears the exit impact over "
            "1/B, the entry is timed half a rise into its own, and a sharp entry reads up to "
            f"{lead * 1e3:.2g} ms early): the double impact is not resolved")


def entry_gate(dt: float, impulse: float, impulse_band: tuple[float, float],
               halves: tuple[float, float]) -> str:
    """Why a candidate entry ``dt`` (s) before the exits is not one ('' when it is).

    (1) An entry is a de-stressing step, not an impulse: its power relative to the exit's in
    ``impulse_band`` (Hz, above the exit resonance; :func:`impulse_ratio`) must stay below 1.
    (2) It is significant on independent halves of the passes: both ``halves``
    (:func:`split_half_entry`, sigmas) reach ``HALF_SIGMA``.
    """
    if math.isfinite(impulse) and impulse >= 1.0:
        return (f"the burst {dt * 1e3:.3g} ms before the exits is as strong as the exit "
                f"impulse in {impulse_band[0]:.0f}-{impulse_band[1]:.0f} Hz (power ratio "
                f"{impulse:.2f} >= 1): an impulse (an earlier impact or a lobe of beating "
                "modes), not the de-stressing step of an entry; the double impact is not "
                "resolved")
    if not all(math.isfinite(h) and h >= HALF_SIGMA for h in halves):
        got = ", ".join(f"{h:.1f}" for h in halves)
        return (f"the entry {dt * 1e3:.3g} ms before the exits does not stand {HALF_SIGMA:g} "
                f"sigma above the noise in both the odd and the even passes ({got} sigma): not "
                "significant against the pass-to-pass noise; the double impact is not resolved")
    return ""


# --- the steps of RobustDetector.detect, in the order of the module docstring -------------


@dataclass(frozen=True, eq=False)
class _Grid:
    """Lag grid of the synchronous averages, relative to the exit alignment.

    Attributes
    ----------
    tau : ndarray
        Lags (s) of the averages' samples relative to the current exit instants.
    step : float
        Grid spacing (s): 1 / (``upsample`` fs).
    w_pre : float
        Longest entry-exit interval searched (s); lags at or before -w_pre are the pre-entry
        baseline (the noise floor).
    """

    tau: np.ndarray
    step: float
    w_pre: float

    @property
    def base(self) -> np.ndarray:
        """Boolean mask of the pre-entry baseline samples, tau <= -w_pre."""
        return self.tau <= -self.w_pre

    def shifted(self, d: float) -> _Grid:
        """The grid relative to exit instants moved ``d`` s later (tau - d)."""
        return replace(self, tau=self.tau - d)


@dataclass(frozen=True, eq=False)
class _Averages:
    """Exit-aligned power-envelope windows of the passes and their synchronous averages.

    Attributes
    ----------
    win_e : ndarray, shape (n_used, n_tau)
        Entry-band power windows (units of x^2), one row per pass in ``used``.
    used : ndarray of int
        Index (into the exit instants) of each row's pass.
    keep : ndarray of bool
        Rows whose window energy is not outlying in either band (:func:`inlier_passes`).
    avg_e, avg_x : ndarray, shape (n_tau,)
        Floor-removed averages of the kept rows (:func:`power_profile`, units of x^2) in the
        entry band and in the exit timing band.
    """

    win_e: np.ndarray
    used: np.ndarray
    keep: np.ndarray
    avg_e: np.ndarray
    avg_x: np.ndarray


@dataclass(frozen=True, eq=False)
class _ExitTiming:
    """Where the exit onset was timed.

    Attributes
    ----------
    tau_c : float
        Onset (s) relative to the exit alignment it was measured on.
    unc : float
        Its timing uncertainty (s, :func:`exit_onset`); NaN when the impulse-check band
        timed it (:func:`_high_band_override`, not estimated there).
    band : tuple of float
        The band (Hz) it was timed in.
    win : ndarray, shape (n_used, n_tau)
        That band's exit-aligned power windows (units of x^2).
    window : tuple of float
        The search window (fault periods, relative to the same alignment).
    """

    tau_c: float
    unc: float
    band: tuple[float, float]
    win: np.ndarray
    window: tuple[float, float]


@dataclass(frozen=True, eq=False)
class _ImpulseBand:
    """The exit-aligned average in the impulse-check band (:func:`impulse_check_band`).

    Attributes
    ----------
    band : tuple of float
        The band (Hz).
    win : ndarray, shape (n_used, n_tau)
        Its exit-aligned power windows (units of x^2).
    pw, pw_raw : ndarray, shape (n_tau,)
        Floor-removed average of the kept passes, beat-smoothed (when smoothing) and not.
    sig : float
        Noise (units of x^2) of the smoothed average: the standard error of the mean over
        the kept passes' pre-entry baseline, never below the profile's own robust ripple
        there.
    """

    band: tuple[float, float]
    win: np.ndarray
    pw: np.ndarray
    pw_raw: np.ndarray
    sig: float


def _band_windows(rec: BandRecord, bands: list[tuple[float, float]], t_ref: np.ndarray,
                  tau: np.ndarray) -> list[np.ndarray]:
    """Power envelope (units of x^2) of the record in each of ``bands`` (Hz) sampled at
    ``t_ref + tau`` (s) for every pass whose window lies in the record
    (:func:`aligned_windows`). Two bands share an inverse FFT at a time (two threads; a
    long record's analytic signals are large)."""
    return [aligned_windows(np.abs(z)**2, rec.fs, t_ref, tau)[0]
            for i in range(0, len(bands), 2) for z in rec.analytic(bands[i:i + 2])]


def _kept_profile(win: np.ndarray, keep: np.ndarray, grid: _Grid, how: str) -> np.ndarray:
    """Floor-removed average (:func:`power_profile`) of the kept rows of ``win`` (units of
    x^2), the floor from the grid's pre-entry baseline."""
    return power_profile(win[keep], grid.base, how)


def _exit_peaks(env_x: np.ndarray, fs: float, period: float, expected: float,
                min_passes: int, band_x: tuple[float, float]) -> tuple[np.ndarray, list[str]]:
    """Exit impulses (sample indices) in the exit-band envelope ``env_x``: its local maxima
    about one fault ``period`` (s) apart above the floor, else, when too few of the
    ``expected`` passes stand clear, the fault-period tracking of :func:`track_exit_peaks`
    if it finds a steady train. Returns the peaks and the warnings to show; raises
    ParameterError with fewer than ``min_passes`` (exit band ``band_x``, Hz, named in the
    message)."""
    notes: list[str] = []
    peaks = find_exit_peaks(env_x, fs, period)
    if peaks.size < max(min_passes, 0.5 * expected) and expected >= min_passes:
        # impulses too weak for a per-pass threshold: follow the fault period instead
        tracked = track_exit_peaks(env_x, fs, period)
        gaps = np.diff(tracked)
        # real impulses repeat with the fault period to within slip; maxima picked from
        # noise wander across the whole search window
        steady = gaps.size >= 3 and (1.4826 * np.median(np.abs(gaps - np.median(gaps)))
                                     < 0.03 * period * fs)
        if steady and tracked.size > peaks.size:
            notes.append(f"only {peaks.size} of ~{expected:.0f} exit impulses stand clear of "
                         "the floor: passes located by period tracking")
            peaks = tracked
    if peaks.size < min_passes:
        raise ParameterError(
            f"robust detector: found {peaks.size} exit impulses in {band_x[0]:.0f}-"
            f"{band_x[1]:.0f} Hz, need at least {min_passes}; check the band, the "
            "rpm and that the record shows an outer-race fault")
    return peaks, notes


def _sparse_reason(n: int, expected: float, intervals: bool = False) -> str:
    """Why ``n`` exit impulses (or, with ``intervals``, per-pass entry-exit intervals) in a
    record expected to hold ``expected`` passes are too few to measure the interval from
    ('' when they are enough, :data:`SPARSE_PASSES`)."""
    if n >= min(0.5 * expected, SPARSE_PASSES):
        return ""
    if intervals:
        # the halves gate's standard error and the interval's own come from the per-pass
        # scatter: from a handful of passes it is unknown
        return (f"only {n} of ~{expected:.0f} expected passes show both an entry and an "
                f"exit: fewer than {SPARSE_PASSES} per-pass intervals leave their scatter, "
                "and so the check of the odd against the even passes, unknown, so the "
                "interval is not measured (a longer record, or a band where the impacts "
                "stand out)")
    # a record holding many passes of which a handful clear the floor: those are
    # where noise added to a weak impulse, and the odd/even halves (a few passes
    # each) cannot check what their average timed
    return (f"only {n} of ~{expected:.0f} expected exit impulses stand "
            "clear of the noise floor and period tracking finds no steady train: "
            f"fewer than {SPARSE_PASSES} passes cannot be checked against each "
            "other (odd and even halves), so the interval is not measured (a "
            "longer record, or a band where the impacts stand out)")


def _align_exits(env_x: np.ndarray, fs: float, t_exit: np.ndarray, period: float
                 ) -> np.ndarray:
    """Exit instants (s) refined twice by sub-sample cross-correlation of each pass's exit
    envelope ``env_x`` with the median one (:func:`align_to_template`, lags of +-3 samples,
    windows -0.03 .. 0.06 ``period``)."""
    # refine the per-pass alignment by cross-correlation with the median exit envelope
    # (far less noise-sensitive than each pass's own threshold crossing)
    step_a = 1.0 / (2 * fs)  # half-sample grid; the parabola refines further
    tau_x = np.arange(-0.03 * period, 0.06 * period, step_a)
    for _ in range(2):
        t_exit = align_to_template(env_x, fs, t_exit, tau_x, max_lag=3.0 / fs, step=step_a)
    return t_exit


def _realign_lobes(env_x: np.ndarray, fs: float, t_exit: np.ndarray, period: float,
                   w_pre: float, w_post: float, bandwidth: float) -> tuple[np.ndarray, int]:
    """Exit instants (s) of the passes whose exit-band peak was another burst of the same
    pass, moved onto the burst the median pass shows, and how many moved.

    Where the exit band holds several bursts of comparable height - the entry's response,
    the impact's, the ringing a lobe after it - each pass's own maximum can be any of them,
    and the passes aligned on different bursts average into a profile with copies of the
    entry before the true one. Each pass's exit envelope window (-``w_pre`` .. ``w_post``
    around its exit) is cross-correlated with the median window over lags up to
    ``w_post``. Only moves to another burst are applied - beyond the envelope's resolution
    in the exit band (1 / ``bandwidth``, the band width in Hz) and the fine alignment's
    reach (3 samples, :func:`_align_exits`); smaller ones re-time a pass within its
    burst, which the fine alignment does - and only when they concern a minority of the
    passes: the median pass is taken to show the right burst, which a majority on the move
    contradicts (the lag range, 0.15 period, then spans other bursts of the pattern)."""
    step = 1.0 / fs
    tau = np.arange(-w_pre - w_post, 2 * w_post, step)
    out = t_exit.copy()
    moved = np.zeros(t_exit.size, dtype=bool)
    for _ in range(2):  # the second pass aligns on the median of the mended passes
        win, used = aligned_windows(env_x, fs, out, tau)
        if used.size < 3:
            break
        shifts, _ = template_shifts(win, np.median(win, axis=0), step, w_post)
        far = np.abs(shifts) > max(3.0 / fs, 1.0 / bandwidth)
        if not 2 * int((far | moved[used]).sum()) < used.size:
            break
        out[used[far]] += shifts[far]
        moved[used[far]] = True
    return out, int(moved.sum())


def _averages(pow_e: np.ndarray, pow_t: np.ndarray, fs: float, t_ref: np.ndarray,
              grid: _Grid, how: str, min_passes: int) -> _Averages:
    """Synchronous averages of the entry-band and timing-band power envelopes ``pow_e``,
    ``pow_t`` (units of x^2) aligned on the exits ``t_ref`` (s), outlying passes left out;
    ParameterError with fewer than ``min_passes`` kept."""
    win_e, used = aligned_windows(pow_e, fs, t_ref, grid.tau)
    win_x, _ = aligned_windows(pow_t, fs, t_ref, grid.tau)
    keep = inlier_passes(win_e) & inlier_passes(win_x)
    if keep.sum() < min_passes:
        raise ParameterError("robust detector: too few complete passes in the record")
    return _Averages(win_e, used, keep, _kept_profile(win_e, keep, grid, how),
                     _kept_profile(win_x, keep, grid, how))


def _beat(smooth: float | None, avg_x: np.ndarray, tau: np.ndarray, span: float
          ) -> tuple[float, list[str]]:
    """Smoothing length (s) of the averaged profiles: ``smooth`` when given, else the beat
    period of the averaged exit power ``avg_x`` within ``span`` (s) after the exit
    (:func:`beat_period`; 0 when the response does not beat), with the warning to show."""
    if smooth is not None:
        return float(smooth), []
    beat = beat_period(avg_x, tau, span)
    if not beat:
        return 0.0, []
    return beat, [f"the exit response rings with beats every {beat * 1e3:.3g} ms: averaged "
                  "profiles smoothed over one beat"]


def _unwrap_beats(pow_t: np.ndarray, env_x: np.ndarray, fs: float, t_exit: np.ndarray,
                  period: float, beat: float) -> tuple[np.ndarray, list[str]]:
    """Exit instants (s) each moved by -1, 0 or +1 ``beat`` (s) onto the lobe the others sit
    on in the timing band's power envelope ``pow_t`` (:func:`unwrap_lobes`) and aligned
    again (:func:`_align_exits`), with the warning to show; ``t_exit`` itself when none
    moved."""
    t_new, n_moved = unwrap_lobes(pow_t, fs, t_exit, beat)
    if not n_moved:
        return t_exit, []
    return _align_exits(env_x, fs, t_new, period), [
        f"{n_moved} exit pick(s) moved by one beat onto the lobe the other passes were "
        "aligned on"]


def _boxcar(smooth: float, step: float) -> np.ndarray | None:
    """Boxcar kernel one beat ``smooth`` (s) long on a grid of ``step`` (s); None when not
    smoothing (``smooth`` 0)."""
    if not smooth:
        return None
    # a boxcar as long as a beat of ringing modes merges each event's bursts into
    # one hump; both onsets shift alike, so the interval is kept
    m = max(1, int(round(smooth / step)))
    return np.ones(m) / m


def _impulse_band(rec: BandRecord, band_x: tuple[float, float],
                  band_e: tuple[float, float], t_exit: np.ndarray, grid: _Grid,
                  keep: np.ndarray, how: str, kernel: np.ndarray | None) -> _ImpulseBand:
    """The exit-aligned average in the band above the exit resonance
    (:func:`impulse_check_band`) and its noise level."""
    # the band above the exit resonance: there an impact is sharpest and the entry's
    # de-stressing (a step, spectrum falling as 1/f) weakest
    band_i = impulse_check_band(band_x, band_e, rec.fs)
    win_i = _band_windows(rec, [band_i], t_exit, grid.tau)[0]
    pw_raw = _kept_profile(win_i, keep, grid, how)
    pw = _smoothed(pw_raw, kernel)
    # noise of the averaged profile from the pass-to-pass scatter (standard error of the
    # mean over the kept passes, pre-entry baseline), never below its own ripple there
    base_i = win_i[keep][:, grid.base]
    sig = max(robust_floor(pw[grid.base])[1],
              float(np.median(np.std(base_i, axis=0))) / math.sqrt(max(base_i.shape[0], 1)))
    return _ImpulseBand(band_i, win_i, pw, pw_raw, sig)


def _time_exit_in_bands(rec: BandRecord, cands: list[tuple[float, float]],
                        t_exit: np.ndarray, grid: _Grid, keep: np.ndarray, period: float,
                        threshold: float, how: str, lobe_span: float
                        ) -> tuple[_ExitTiming | None, list[tuple[float, float]]]:
    """Exit onset in each candidate band ``cands`` (Hz, :func:`timing_bands`) on the
    averages aligned on ``t_exit`` (s): the best resolved one (least uncertainty, None when
    no band shows a clear onset) and every band's (onset, uncertainty) (s)."""
    best: _ExitTiming | None = None
    onsets: list[tuple[float, float]] = []  # every candidate band's (onset, uncertainty)
    for cb, win_c in zip(cands, _band_windows(rec, cands, t_exit, grid.tau), strict=True):
        got = exit_onset(_kept_profile(win_c, keep, grid, how), grid.tau, grid.base, period,
                         cb[1] - cb[0], threshold, lobe_span=lobe_span)
        if got is None:
            continue
        onsets.append(got)
        if best is None or got[1] < best.unc:
            best = _ExitTiming(got[0], got[1], cb, win_c, EXIT_WINDOW)
    return best, onsets


def _high_band_override(imp: _ImpulseBand, band_x: tuple[float, float], tau_c: float,
                        band_t: tuple[float, float], grid: _Grid, keep: np.ndarray, how: str,
                        period: float, fs: float, threshold: float,
                        kernel: np.ndarray | None, lobe_span: float
                        ) -> tuple[_ExitTiming, str] | None:
    """The exit timed in the impulse-check band ``imp`` when it shows the impact clearly
    later than the onset ``tau_c`` (s, 0 when no band timed it) found in ``band_t`` (Hz),
    and the later burst recurs in both the odd and the even ``keep`` passes
    (:func:`halves_peak_sigma` >= ``HALF_SIGMA`` in each, the weaker >= ``HALVES_BALANCE``
    of the stronger), with its warning; None otherwise. Its
    uncertainty is not estimated (NaN)."""
    # The strongest burst of the candidate bands need not be the impact: where the resonance is
    # low (or above Nyquist) the ball's unloading rings it too, as one slow hump from the
    # entry to the impact. The impact is the *sharp* event, so when the band above the
    # exit band shows the exit clearly (>= EXIT_SIGMA), and its rise (within 0.1 period
    # after the exit-band alignment) comes clearly later (by more than 3 samples), the
    # earlier rise was the unloading and the impact is the later event
    tau, step, band_i, pw_i = grid.tau, grid.step, imp.band, imp.pw
    i0 = int(np.searchsorted(tau, 0.0))
    lo_w, hi_w = i0 - int(0.02 * period / step), i0 + int(0.1 * period / step)
    if not (band_i[0] >= band_x[1] and hi_w < tau.size
            and float(pw_i[lo_w:hi_w + 1].max()) >= EXIT_SIGMA * imp.sig):
        return None
    # the burst located on the (beat-merged) profile, its rise timed on the
    # unsmoothed one: a boxcar moves a rise earlier by up to half its length
    j_pk = lo_w + int(np.argmax(pw_i[lo_w:hi_w + 1]))
    half = max(kernel.size if kernel is not None else 0, 4) * step / period
    win_wi = (tau[j_pk] / period - half, tau[j_pk] / period + 0.5 * half)
    got_i = exit_onset(imp.pw_raw, tau, grid.base, period, band_i[1] - band_i[0],
                       threshold, window=win_wi, lobe_span=lobe_span)
    tau_i = got_i[0] if got_i is not None else tau_c
    if not tau_i - tau_c > 3.0 / fs:
        return None
    # the impact recurs in every pass, so both halves of the passes show it about equally;
    # one unrelated impulse (a knock) that landed in one pass's window can make the
    # average's high-band burst on its own, in one half only
    sel = (tau >= tau_i) & (tau <= tau[j_pk] + 0.5 * half * period)
    h = halves_peak_sigma(imp.win[keep], grid.base, how, sel, kernel)
    if not (all(math.isfinite(v) and v >= HALF_SIGMA for v in h)
            and min(h) >= HALVES_BALANCE * max(h)):
        return None
    note = (f"exit impact timed in {band_i[0]:.0f}-{band_i[1]:.0f} Hz, "
            f"{(tau_i - tau_c) * 1e3:.3g} ms after the rise in "
            f"{band_t[0]:.0f}-{band_t[1]:.0f} Hz (that burst starts with "
            "the unloading, not at the impact)")
    return _ExitTiming(tau_i, math.nan, band_i, imp.win, win_wi), note


def _time_exit(rec: BandRecord, band_x: tuple[float, float],
               band_t: tuple[float, float], cands: list[tuple[float, float]],
               imp: _ImpulseBand, t_exit: np.ndarray, grid: _Grid, keep: np.ndarray,
               period: float, threshold: float, how: str, kernel: np.ndarray | None,
               beat: float
               ) -> tuple[_ExitTiming | None, bool, list[tuple[float, float]], list[str]]:
    """Where the exit onset is timed: the best resolved of the candidate bands ``cands``
    (Hz, :func:`_time_exit_in_bands`), overridden by the impulse-check band when it shows
    the impact clearly later (:func:`_high_band_override`). ``band_t`` (Hz) is the timing
    band named when no candidate band shows an onset. Returns (the timing, None when no
    band timed it: the exits stay the exit band's aligned peaks; whether the impulse band
    overrode the candidate bands; every candidate band's (onset, uncertainty) (s); the
    warnings to show)."""
    best, onsets = _time_exit_in_bands(rec, cands, t_exit, grid, keep, period, threshold,
                                       how, beat)
    if best is None:
        notes = ["no band shows a clear exit onset: the exits are the exit band's aligned "
                 "envelope peaks"]
    else:
        band_t = best.band
        notes = [f"exit onset timed in {band_t[0]:.0f}-{band_t[1]:.0f} Hz (of {len(cands)} "
                 f"candidate bands, the best resolved: +-{best.unc * 1e3:.2g} ms)"]
    tau_c = best.tau_c if best is not None else 0.0
    got = _high_band_override(imp, band_x, tau_c, band_t, grid, keep, how, period, rec.fs,
                              threshold, kernel, beat)
    if got is None:
        return best, False, onsets, notes
    return got[0], True, onsets, notes + [got[1]]


def _earlier_exit_lobe(timing: _ExitTiming | None, overridden: bool,
                       onsets: list[tuple[float, float]], keep: np.ndarray, grid: _Grid,
                       period: float, fs: float, threshold: float, how: str, beat: float
                       ) -> list[tuple[float, tuple[float, float] | None]]:
    """Candidate exit onsets (s, same alignment as ``timing``) earlier than ``timing``'s, in
    the order they are tried against the entry (:func:`_first_lobe_move`): the first lobe
    of its burst (:func:`_first_lobe_onset`), then, unless the high band overrode the
    timing, the timing band's rise near another band's clearly earlier onset
    (:func:`_cross_band_onset`); each with its cross-band search window (periods; None for
    the first lobe). Empty without a timing band or when the profiles are beat-smoothed
    (``beat`` > 0: the lobes are merged, :func:`exit_onset` picks among them)."""
    if timing is None or beat:
        return []
    pw_t = _kept_profile(timing.win, keep, grid, how)
    out: list[tuple[float, tuple[float, float] | None]] = []
    first = _first_lobe_onset(pw_t, timing, grid, period, fs, threshold)
    if first is not None:
        out.append((first, None))
    if not overridden:
        # tried when the first-lobe walk gave nothing, and also when what it gave proves to
        # be the entry's lobe (it can walk back over the unloading to the entry): that
        # candidate must not hide another band's earlier onset of the impact
        got = _cross_band_onset(pw_t, timing, onsets, grid, period, fs, threshold)
        if got is not None:
            out.append(got)
    return out


def exit_band_shows(avg_x: np.ndarray, tau: np.ndarray, onset: float, tau_c: float,
                    bandwidth: float, period: float) -> bool:
    """Whether the exit band's average power profile ``avg_x`` (on lags ``tau``, s) shows a
    burst at ``onset`` (s): within -1/2 .. +1 of its envelope resolution 1 / ``bandwidth``
    (Hz) of it, the power reaches a quarter of the exit burst's (``tau_c`` - 1/bandwidth ..
    ``tau_c`` + 0.05 ``period``) - its amplitude half, the lobe rule of
    :func:`first_lobe_of_burst`.

    An impact starts its response in every band at once, the exit's resonance band
    included, where it rings most; an earlier lobe of a wider timing band that the exit band
    does not show is another event (the trailing-edge kink, or a resonance of the
    structure above the exit band), not the impact's onset (model record s117 #7: the
    first-lobe walk went 0.95 ms earlier, to where the exit band's power was 2 % of the
    exit's: -33 %)."""
    res = 1.0 / bandwidth
    at = (tau >= onset - 0.5 * res) & (tau <= onset + res)
    ex = (tau >= tau_c - res) & (tau <= tau_c + 0.05 * period)
    if not (at.any() and ex.any()):
        return True
    return bool(avg_x[at].max() >= 0.25 * avg_x[ex].max())


def _first_lobe_onset(pw_t: np.ndarray, timing: _ExitTiming, grid: _Grid, period: float,
                      fs: float, threshold: float) -> float | None:
    """Onset (s, same alignment as ``timing``) of the first lobe of the exit's burst in the
    timing band's profile ``pw_t`` when it comes clearly (> 3 samples) before ``timing``'s
    onset (:func:`first_lobe_of_burst`); None otherwise."""
    # modes that beat or ring up after the impact can put the largest lobe of the exit's
    # response after its first one: the first lobe of the burst (first_lobe_of_burst) is
    # the candidate onset, checked against the entry below
    b = timing.band
    got_f = exit_onset(pw_t, grid.tau, grid.base, period, b[1] - b[0], threshold,
                       window=timing.window, first_lobe=True)
    if got_f is not None and got_f[0] < timing.tau_c - 3.0 / fs:
        return got_f[0]
    return None


def _cross_band_onset(pw_t: np.ndarray, timing: _ExitTiming,
                      onsets: list[tuple[float, float]], grid: _Grid, period: float,
                      fs: float, threshold: float
                      ) -> tuple[float, tuple[float, float]] | None:
    """The timing band re-timed near another candidate band's clearly earlier onset: the
    onset (s) and its search window (periods, same alignment as ``timing``); None when no
    band's onset is clearly earlier or the timing band shows no rise there."""
    # an impact starts its response in every band at once, so the candidate bands'
    # onsets agree within their uncertainties; one clearly earlier than the chosen
    # band's (beyond 3 combined sigmas) means the chosen band was timed on a later lobe
    # of the burst (a first lobe without a deep dip after it, which the walk above
    # needs): the chosen band is re-timed within 3 combined sigmas of that onset
    tau_c, t_unc = timing.tau_c, timing.unc
    early = [(u, o) for o, u in onsets if o < tau_c - 3.0 * math.hypot(u, t_unc)]
    if not early:
        return None
    u, o = min(early)  # the best resolved of them
    sc = 3.0 * math.hypot(u, t_unc)
    win_x = ((o - sc) / period, (o + sc) / period)
    b = timing.band
    got_x = exit_onset(pw_t, grid.tau, grid.base, period, b[1] - b[0], threshold,
                       window=win_x)
    if got_x is not None and abs(got_x[0] - o) <= sc and got_x[0] < tau_c - 3.0 / fs:
        return got_x[0], win_x
    return None


def _first_lobe_move(candidates: list[tuple[float, tuple[float, float] | None]],
                     timing: _ExitTiming | None, tau_c: float, tau_a: float, rise: float,
                     shown: Callable[[float], bool] | None = None
                     ) -> tuple[tuple[float, float, tuple[float, float], bool, str] | None,
                                str]:
    """Whether the exit onset moves to an earlier lobe: the first of the ``candidates``
    (:func:`_earlier_exit_lobe`: onset s, relative to the alignment before the shifts, and
    its cross-band search window in periods or None) that starts more than the entry's rise
    time ``rise`` (s) after the entry ``tau_a`` (s, relative to the exit ``tau_c``) and that
    the exit band ``shown`` (a test of the onset, :func:`exit_band_shows`; all when None).
    Returns (the new onset, the shift (s, negative: earlier), the halves' exit search
    window (periods, before the shifts: the full record's for the first lobe, the
    cross-band one otherwise), whether the halves walk back to the first lobe too, the
    warning) when it moves, else None; and the warning when the first candidate after the
    entry was dropped because the exit band does not show it ('' when none was)."""
    dropped = ""
    if timing is None or not math.isfinite(tau_a):
        return None, dropped
    for first, cross in candidates:
        if not first - tau_c > tau_a + rise:
            continue
        # the earlier lobe starts more than the entry's own rise time (2 / B of the
        # entry band) after the entry: it is not the entry's lobe but the first lobe of
        # the exit's response, whose onset is the impact - if the exit band shows it
        shift = first - tau_c
        if shown is not None and not shown(first):
            dropped = dropped or (f"an earlier lobe {-shift * 1e3:.3g} ms before the exit onset "
                                  "in the timing band is not shown by the exit band: not taken "
                                  "as the impact's onset")
            continue
        note = (f"exit onset moved {-shift * 1e3:.3g} ms earlier, to the first lobe "
                "of the exit's response (its largest lobe comes later: modes "
                "ringing up after the impact)"
                + ("; another candidate band's onset showed it" if cross else ""))
        if cross is not None:
            # relative to the alignment before the shifts: the halves' window below
            # subtracts the total shift (tau_c)
            return (first, shift, cross, False, note), dropped
        # the halves search where the full record did (relative to the alignment before
        # the shifts, like the cross-band window) and walk back to the first lobe alike
        return (first, shift, timing.window, True, note), dropped
    return None, dropped


#: Significance (combined standard errors) beyond which the exit onsets timed on the signal
#: and on its linear-prediction residual disagree (3 sigma, as ``HALVES_Z``).
RESIDUAL_Z = 3.0


def _residual_conflict(x: np.ndarray, fs: float, timing: _ExitTiming | None,
                       t_exit: np.ndarray, grid: _Grid, keep: np.ndarray, period: float,
                       threshold: float, how: str) -> str:
    """Why the exit onset at ``t_exit`` (s) is not confirmed by the linear-prediction
    residual of the record ``x`` (:func:`bearingdx.preprocess.ar_residual`, its order by
    the residual's kurtosis): its onset there, in the same timing band and within
    ``EXIT_WINDOW``, lies beyond ``RESIDUAL_Z`` combined standard errors of the current
    one; '' when they agree or the residual shows no onset.

    The entry leaves the modes ringing (a lightly damped one for longer than the interval),
    and the re-contact excites them again: the two responses add with the phase the
    interval gives them, so the envelope can first *fall* at the impact (destructive
    interference) and rise only a lobe later, or show the trailing-edge kink as the larger
    rise. That depends on the interval modulo the mode's period, not on the noise, so every
    pass and both halves share it and no average-based check sees it. The residual of a
    linear predictor fitted to the record removes what the past predicts - the free
    ringing of the modes already excited - and keeps the innovations, the new excitations:
    its envelope rises at the impact whatever the phase of the ringing. It does not beat
    (the beats are the ringing), so its onset is searched without the lobe rules. Its own
    onset is not taken instead: the entry, its checks and the halves are timed against the
    signal's exit, and on the model records moving the exit to the residual's let as many
    wrong intervals through as it mended (docs/diagnosis.md, "Seventh round")."""
    if timing is None:
        return ""
    b = timing.band
    # the order is chosen (by kurtosis) on the first 2^16 samples: a long record would pay
    # five full-length filters for the same choice
    x_res, info = ar_residual(x[:1 << 16])
    if x.size > 1 << 16:
        x_res, info = ar_residual(x, info["order"])
    win = _band_windows(BandRecord.of(x_res, fs), [b], t_exit, grid.tau)[0]
    got = exit_onset(_kept_profile(win, keep, grid, how), grid.tau, grid.base, period,
                     b[1] - b[0], threshold)
    if got is None:
        return ""
    shift, unc = got
    se = math.hypot(unc, timing.unc if math.isfinite(timing.unc) else 0.0)
    if not abs(shift) > RESIDUAL_Z * se:
        return ""
    return (f"the exit onset timed on the signal and on its linear-prediction residual "
            f"(AR order {info['order']}, {b[0]:.0f}-{b[1]:.0f} Hz) differ by "
            f"{abs(shift) * 1e3:.3g} ms ({abs(shift) / se:.0f} standard errors; the residual "
            f"rises {'earlier' if shift < 0 else 'later'}): the ringing left by the entry "
            "interferes with the impact's response, or the trailing-edge kink was timed, "
            "so the interval is not measured; the double impact is not resolved")


def _entry_checks(dt: float, strength: float, tau_a: float, rise: float, imp: _ImpulseBand,
                  win_e: np.ndarray, grid: _Grid, how: str, kernel: np.ndarray | None,
                  period: float, band_e: tuple[float, float], lead_e: float
                  ) -> tuple[str, float, tuple[float, float]]:
    """Whether the averaged entry ``tau_a`` (s before the exit, ``dt`` = -tau_a, of
    ``strength`` sigmas) is an entry: found, a step rather than an impulse
    (:func:`impulse_ratio` in ``imp``), significant on both halves of the kept entry-band
    windows ``win_e`` (:func:`split_half_entry`) and resolved by the entry band
    (:func:`entry_resolution_gate`, onset lead ``lead_e``, s). Returns (reason, '' = an
    entry; the impulse ratio; the halves' significance in sigmas)."""
    if not math.isfinite(dt) or dt <= 0 or strength < 6.0:
        return ("no entry event found before the exits: the double impact is not "
                "resolved (spall too small for this sampling rate, or the entry band "
                "holds no step)"), math.nan, (math.nan, math.nan)
    # (1) an entry is a step, not an impulse: check it in the band above the exit's
    # resonance, where a step is weaker than the impulse that follows it
    # (pw_i was sampled at t_exit + tau before the shift by tau_c: still aligned)
    ratio_i = impulse_ratio(imp.pw, grid.tau, tau_a, rise, 0.03 * period, imp.sig)
    # (2) a real entry is found at the same place on independent halves of the passes
    halves = split_half_entry(win_e, grid.base, grid.tau, how, tau_a, rise, kernel)
    rejected = entry_gate(dt, ratio_i, imp.band, halves)
    if not rejected:
        rejected = entry_resolution_gate(dt, band_e, lead_e)
    return rejected, ratio_i, halves


def _drop_picks(t_entry: np.ndarray, conf: np.ndarray, mask: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """``t_entry`` (s) and ``conf`` with the passes in ``mask`` unpicked (NaN, 0)."""
    return np.where(mask, np.nan, t_entry), np.where(mask, 0.0, conf)


def _per_pass_entries(avgs: _Averages, grid: _Grid, t_exit: np.ndarray, tau_a: float,
                      dt: float, rise: float, threshold: float, snr_x: np.ndarray,
                      strength: float, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-pass entry instants (s; NaN where not picked) and confidences: the half height
    (``threshold``) of each kept pass's own rise near the averaged entry ``tau_a`` (s,
    relative to the exits ``t_exit``); picks beyond 5 MADs (at least 2 samples) of the
    per-pass intervals' median are dropped."""
    t_entry = np.full(t_exit.size, np.nan)
    conf = np.zeros(t_exit.size)
    tau = grid.tau
    # per-pass entry picks: half height of each pass's own rise near the averaged one
    floor = float(np.median(avgs.win_e[:, grid.base]))
    amp = np.sqrt(np.maximum(avgs.win_e - floor, 0.0))
    lo_i = int(np.searchsorted(tau, tau_a - max(0.5 * dt, rise)))
    hi_i = int(np.searchsorted(tau, min(tau_a + rise, 0.5 * tau_a)))
    for row, i in enumerate(avgs.used):
        seg = amp[row]
        j = lo_i + int(np.argmax(seg[lo_i:hi_i + 1]))
        idx = rising_crossing(seg, threshold * seg[j], lo_i, j)
        if math.isfinite(idx) and avgs.keep[row]:
            t_entry[i] = t_exit[i] + float(np.interp(idx, np.arange(tau.size), tau))
            conf[i] = min(1.0, snr_x[i] / 10.0) * min(1.0, strength / 20.0)
    d = t_exit - t_entry
    ok = np.isfinite(d)
    if ok.sum() >= 3:  # a pass whose pick fell on something else is not a measurement
        med = np.median(d[ok])
        mad = 1.4826 * np.median(np.abs(d[ok] - med))
        t_entry, conf = _drop_picks(t_entry, conf, ok & (np.abs(d - med) > max(5 * mad, 2.0 / fs)))
    return t_entry, conf


def _own_stderr(per_pass: np.ndarray) -> float:
    """Standard error (s) of the mean of the per-pass intervals ``per_pass`` (s), s / sqrt(n);
    0 with fewer than 2."""
    n_ok = per_pass.size
    return float(np.std(per_pass, ddof=1)) / math.sqrt(n_ok) if n_ok > 1 else 0.0


def _halves_decision(dt: float, half_dt: tuple[float, float], per_pass: np.ndarray,
                     band_e: tuple[float, float], lead_e: float, refused: str, beat: float
                     ) -> tuple[float, float | None, str, bool, str]:
    """The interval after the split-half checks on the odd- and even-pass intervals
    ``half_dt`` (s, :func:`split_half_dt`): refused (:func:`halves_gate`, or for the reason
    ``refused`` found before the halves: too few passes or per-pass intervals,
    :func:`exit_lobe_conflict`), or replaced by the halves' consensus
    (:func:`halves_consensus`) - refused instead when the consensus is an interval the entry
    band ``band_e`` of onset lead ``lead_e`` (s) does not resolve
    (:func:`entry_resolution_gate`), or when it moves the interval by more than half a
    ``beat`` (s, 0 without beats) of the exit's ringing: a lobe ambiguity.
    ``per_pass`` are the finite per-pass intervals (s). Returns (interval (s, NaN when
    refused), its standard error (s) or None, the refusal reason, whether the consensus was
    used, the warnings to show, '; '-joined, or '')."""
    exit_rejected = refused or halves_gate(dt, half_dt, per_pass)
    if exit_rejected:
        return math.nan, None, exit_rejected, False, exit_rejected
    m_h, why = halves_consensus(dt, half_dt, per_pass, band_e)
    if not why:
        return dt, None, "", False, ""
    unresolved = entry_resolution_gate(m_h, band_e, lead_e)
    if unresolved:
        why = (f"the odd and the even passes agree on an entry-exit interval of "
               f"{m_h * 1e3:.4g} ms against the full average's {dt * 1e3:.4g} ms, and "
               f"{unresolved}")
        return math.nan, None, why, False, why
    if beat and abs(m_h - dt) > 0.5 * beat:
        # a lobe apart (exit_lobe_conflict): two halves agreeing do not tell which lobe is
        # the exit, they can share the later one
        why = (f"the full average gives an entry-exit interval of {dt * 1e3:.4g} ms and the "
               f"odd and the even passes agree on {half_dt[0] * 1e3:.4g} and "
               f"{half_dt[1] * 1e3:.4g} ms, {abs(m_h - dt) / beat:.1f} beats of the exit's "
               "ringing apart: they time different lobes, so the interval is not measured")
        return math.nan, None, why, False, why
    # the per-pass intervals stay as picked (guided by the full average);
    # the halves' disagreement is the interval's standard error
    return m_h, max(_own_stderr(per_pass), 0.5 * abs(half_dt[0] - half_dt[1])), "", True, why


class RobustDetector(DetectorBase):
    """Multi-pass A/C detector: separate entry/exit bands, exit-aligned synchronous average,
    sub-sample half-height onsets, median over passes."""

    name = "robust"
    description = ("multi-pass: exit impulses in the resonance band, entry step in a lower "
                   "band, synchronous average aligned on the exits, sub-sample onsets")
    parameters = (
        Parameter("exit_band", "floats", None, "Hz",
                  "exit-impulse band (low, high); default: the context band or a kurtosis "
                  "search", minimum=0.0),
        Parameter("entry_band", "floats", None, "Hz",
                  "entry-step band (low, high); default: max(8 BPFO, 0.01 fs) .. exit band top",
                  minimum=0.0),
        Parameter("threshold", "float", 0.5, "",
                  "onset level as a fraction of each rise (0.5 = half height)", 0.05, 0.95),
        Parameter("max_dt_fraction", "float", 0.4, "",
                  "longest entry-exit interval searched, as a fraction of the fault period",
                  0.05, 0.8),
        Parameter("upsample", "int", 4, "", "sub-sample grid of the synchronous average", 1, 64),
        Parameter("average", "str", "mean", "", "how the passes' power envelopes are averaged",
                  choices=("median", "mean")),
        Parameter("min_passes", "int", 3, "", "fewest exit impulses accepted", 1, 10000),
        Parameter("smooth", "float", None, "s",
                  "boxcar smoothing of the averaged profiles; default: one beat period when "
                  "the exit response rings with beats, else none; 0 = never", 0.0, 0.05),
    )

    def detect(self, signal: np.ndarray, fs: float, context: DetectionContext) -> Detections:
        """Entry and exit instants (s) of every ball pass in ``signal`` (sampled at ``fs``,
        Hz) and the entry-exit interval (s): the steps 1-7 of the module docstring, numbered
        alike below. Raises ParameterError when too few exit impulses or complete passes
        are found."""
        p = self.params
        how, thr = p["average"], p["threshold"]
        x = check_input(signal, fs, context)
        x = x - x.mean()
        T = context.fault_period
        warnings: list[str] = []
        # 1. bands
        band_x, band_e, notes = choose_bands(x, fs, context, p["exit_band"], p["entry_band"])
        warnings += notes
        # exit timing: from the resonance band's low edge up to near Nyquist, the sharpest
        # edge available that excludes the low-frequency entry response
        band_t = (band_x[0], min(0.95 * fs / 2, 2 * band_x[1] - band_x[0]))
        rec = BandRecord.of(x, fs)
        z = rec.analytic([band_x, band_e] + ([band_t] if band_t != band_x else []))
        env_x = np.abs(z[0])
        pow_e = np.abs(z[1]) ** 2
        pow_t = (env_x if band_t == band_x else np.abs(z[2])) ** 2
        del z
        # 2. exit impulses, aligned on the median exit envelope
        expected = x.size / (T * fs)
        peaks, notes = _exit_peaks(env_x, fs, T, expected, p["min_passes"], band_x)
        warnings += notes
        sparse = _sparse_reason(peaks.size, expected)
        t_exit, snr_x = exit_onsets(env_x, fs, T, thr, peaks)
        t_exit, n_moved = _realign_lobes(env_x, fs, t_exit, T, p["max_dt_fraction"] * T,
                                         0.15 * T, band_x[1] - band_x[0])
        if n_moved:
            warnings.append(f"{n_moved} pass(es) realigned onto the exit burst the others "
                            "show (their own exit-band peak was another burst)")
        t_exit = _align_exits(env_x, fs, t_exit, T)

        # 3. synchronous averages of the *power* envelopes aligned on the exits: noise power
        # adds (E|s + n|^2 = |s|^2 + sigma^2), so removing the pre-entry floor and taking the
        # root gives an SNR-independent amplitude profile. Passes hit by an unrelated
        # impulse (window energy far above the others) are left out.
        w_pre = p["max_dt_fraction"] * T
        w_post = 0.15 * T
        step = 1.0 / (fs * p["upsample"])
        grid = _Grid(np.arange(-w_pre - 0.15 * T, w_post, step), step, w_pre)
        avgs = _averages(pow_e, pow_t, fs, t_exit, grid, how, p["min_passes"])
        smooth, notes = _beat(p["smooth"], avgs.avg_x, grid.tau, 0.6 * w_post)
        warnings += notes
        if smooth:
            t_unwrapped, notes = _unwrap_beats(pow_t, env_x, fs, t_exit, T, smooth)
            if notes:
                t_exit = t_unwrapped
                avgs = _averages(pow_e, pow_t, fs, t_exit, grid, how, p["min_passes"])
                warnings += notes
        keep = avgs.keep
        n_out = int((~keep).sum())
        if n_out:
            warnings.append(f"{n_out} pass(es) left out of the average (outlying energy)")
        ker = _boxcar(smooth, step)
        avg_e, avg_x = _smoothed(avgs.avg_e, ker), _smoothed(avgs.avg_x, ker)
        imp = _impulse_band(rec, band_x, band_e, t_exit, grid, keep, how, ker)

        # 4. exit onset: the re-contact impact is timed in the band where its onset is best
        # resolved (exit_timing_band), not in the exit band, whose low part also carries the
        # slow unloading hump and whose narrowness smears the onset over ~1/bandwidth
        cands = timing_bands(band_x, _entry_low(fs, context), fs)
        timing, overridden, onsets, notes = _time_exit(rec, band_x, band_t, cands, imp,
                                                       t_exit, grid, keep, T, thr, how, ker,
                                                       smooth)
        warnings += notes
        tau_c = timing.tau_c if timing is not None else 0.0
        conflict = "" if timing is None or overridden else exit_lobe_conflict(
            tau_c, timing.unc, onsets, smooth)
        # 5. entry; the exit's first lobe when it starts clearly after the entry
        earlier = _earlier_exit_lobe(timing, overridden, onsets, keep, grid, T, fs, thr, how,
                                     smooth)
        tau0 = grid.tau  # the lags before the shift, on which the candidates are timed
        t_exit = t_exit + tau_c
        grid = grid.shifted(tau_c)
        rise = 2.0 / (band_e[1] - band_e[0])
        lead_e = onset_lead(band_e, thr)
        raw_e = _kept_profile(avgs.win_e, keep, grid, how) if ker is not None else None
        tau_a, strength = _entry_rise(avg_e, raw_e, grid.tau, thr, rise, w_pre, smooth)
        # the halves' exit search window (periods, relative to the alignment before the
        # shifts) and whether they walk back to the first lobe
        win_w = timing.window if timing is not None else EXIT_WINDOW
        moved_first = False
        move, dropped = _first_lobe_move(
            earlier, timing, tau_c, tau_a, rise,
            lambda t: exit_band_shows(avg_x, tau0, t, tau_c, band_x[1] - band_x[0], T))
        if dropped:
            warnings.append(f"{dropped} ({band_x[0]:.0f}-{band_x[1]:.0f} Hz)")
        if move is not None:
            tau_c, shift, win_w, moved_first, note = move
            warnings.append(note)
            t_exit = t_exit + shift
            grid = grid.shifted(shift)
            tau_a = tau_a - shift
        dt_avg = -tau_a if math.isfinite(tau_a) else math.nan
        rejected, ratio_i, halves = _entry_checks(dt_avg, strength, tau_a, rise, imp,
                                                  avgs.win_e[keep], grid, how, ker, T, band_e,
                                                  lead_e)
        t_entry = np.full(t_exit.size, np.nan)
        conf = np.zeros(t_exit.size)
        half_dt = (math.nan, math.nan)
        exit_rejected = ""
        dt_se: float | None = None
        consensus = mixture = False
        if rejected:
            warnings.append(rejected)
            dt_avg = math.nan
        else:
            t_entry, conf = _per_pass_entries(avgs, grid, t_exit, tau_a, dt_avg, rise, thr,
                                              snr_x, strength, fs)
            # 6. (3) the interval itself, entry and exit, on independent halves of the passes
            if timing is not None:
                b = timing.band
                half_dt = split_half_dt(avgs.win_e[keep], timing.win[keep], grid.tau,
                                        grid.base, T, b[1] - b[0], p, rise, ker, smooth,
                                        (win_w[0] - tau_c / T, win_w[1] - tau_c / T),
                                        moved_first)
            d = t_exit - t_entry
            few = _sparse_reason(int(np.isfinite(d).sum()), expected, intervals=True)
            refused = sparse or conflict or few or _residual_conflict(
                x, fs, timing, t_exit, grid, keep, T, thr, how)
            dt_avg, dt_se, exit_rejected, consensus, note = _halves_decision(
                dt_avg, half_dt, d[np.isfinite(d)], band_e, lead_e, refused, smooth)
            if note:
                warnings.append(note)
            if exit_rejected:
                t_entry, conf = _drop_picks(t_entry, conf, np.ones(t_entry.size, dtype=bool))
            else:
                # 7. passes timing two lobes of the entry
                m_e, cut, why = entry_lobe_mixture(d, dt_avg, band_e)
                if why:
                    warnings.append(why)
                    t_entry, conf = _drop_picks(t_entry, conf, np.isfinite(d) & (d < cut))
                    dt_avg, dt_se, consensus, mixture = m_e, None, False, True
        if t_exit.size < 10:
            warnings.append(f"only {t_exit.size} ball passes: the spread is poorly known")
        period = measured_period(t_exit, T)
        band_c = timing.band if timing is not None else band_x
        # both onsets are half heights of zero-phase band-limited envelopes: each reads its
        # event up to onset_lead early, by how much the record cannot tell (uniform, and
        # independent between the entry and the exit band)
        dt_sys = (math.hypot(lead_e, onset_lead(band_c, thr)) / math.sqrt(12)
                  if math.isfinite(dt_avg) else None)
        params = dict(p)
        params.update(exit_band=band_x, entry_band=band_e, exit_timing_band=band_c,
                      smooth=smooth)
        return Detections(
            self.name, t_entry, t_exit, conf, dt_estimate=dt_avg, dt_stderr=dt_se,
            dt_systematic=dt_sys, dt_resolution=entry_resolution(band_e, lead_e),
            parameters=params, warnings=tuple(warnings),
            extra={"tau_s": grid.tau, "average_entry": avg_e, "average_exit": avg_x,
                   "entry_strength": strength, "exit_snr": snr_x, "period_s": period,
                   "exit_band_hz": band_x, "entry_band_hz": band_e,
                   "entry_resolved": not rejected, "entry_rejected_reason": rejected,
                   "exit_rejected_reason": exit_rejected,
                   "impulse_check_band_hz": imp.band, "impulse_ratio": ratio_i,
                   "average_impulse": imp.pw,
                   "split_half_entry_sigma": halves, "split_half_dt_s": half_dt,
                   "halves_consensus": consensus, "entry_lobe_mixture": mixture},
        )
