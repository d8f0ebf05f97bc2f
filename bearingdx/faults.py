"""Bearing fault identification from a squared envelope spectrum, and the one-call pipeline.

Decision statistic (docs/diagnosis.md, "Thresholds"): for stationary Gaussian noise the complex
envelope is circular Gaussian, the squared envelope is exponentially distributed and, by the
central limit theorem over a long record, each SES bin at a non-zero cyclic frequency is
asymptotically complex Gaussian; its power ``P = |SES|^2`` is therefore chi-square with 2
degrees of freedom (exponential). With ``m`` the median of ``P`` (``mean * ln 2``),

    Pr(P > t m) = 2^(-t).

A fault line is *detected* when ``P_peak / median(local floor)`` exceeds ``t`` chosen so that
the family-wise false-alarm probability over *all* bins searched (every harmonic of every
candidate fault, each within its slip window) is ``pfa`` (Bonferroni / Sidak):

    t = -log2(1 - (1 - pfa)^(1 / n_bins)),   threshold_db = 10 log10(t).

With ``pfa = 1e-3`` and a few hundred bins this is about 13 dB. Correlated bins (Hann window)
make the test conservative. The floor median comes from a finite window (>= 40 bins), which
adds roughly +-1 dB of uncertainty to the ratio.

Real spectra are not Gaussian noise: other periodic sources put lines into the SES, and one
of them can fall into a fault's slip window (CWRU 118: the 18th harmonic of an fr / 5 comb
sits 0.4 % from BPFO). Such a line is explained away when the comb it belongs to is
significant on its own teeth - a one-sided Fisher exact test of hits on the teeth against
hits between them, Bonferroni over the orders tried - and the line does not stand above the
comb's local tooth level by the detection threshold (:func:`comb_explanation`); fractional
shaft orders of present shaft sub-harmonics (looseness: a comb of narrow lines j fr / q,
:func:`looseness_comb`, in this band or in any band of the search) are treated like shaft
harmonics unless they stand above that comb's teeth by the detection margin.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import statistics
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.fft as sfft
from numba import njit

from .bearings import Bearing, get_bearing
from .envelope import (
    EnvelopeSpectrum,
    check_band,
    envelope_spectra,
    envelope_spectrum,
    local_floor,
)
from .errors import ParameterError
from .kinematics import LABELS, FaultFrequencies, check_rpm, fault_frequencies
from .progress import ProgressCallback, check_cancel, report
from .signal import Signal

__all__ = [
    "FaultIdentification", "Diagnosis", "identify_fault", "diagnose", "detection_threshold_db",
    "FAULT_NAMES", "comb_explanation", "fisher_greater", "looseness_comb",
    "subharmonic_tooth_level",
]

FAULT_NAMES = {"bpfo": "outer", "bpfi": "inner", "2bsf": "ball"}
#: modulation sidebands h f0 +- k fm (|k| <= this) that belong to the fault family and so
#: never testify for a competing comb (:func:`comb_explanation`): a stationary outer-race
#: defect is modulated only by shaft-rate load changes (a few orders: CWRU 234 shows +-3 fr);
#: an inner-race defect is windowed by the load zone once per revolution and a ball defect
#: once per cage revolution (many harmonics of fr / FTF)
_COMB_SIDEBAND_ORDERS = {"bpfo": 5, "bpfi": 5, "2bsf": 5}
_MOD = {"bpfi": "fr", "2bsf": "ftf", "bpfo": "fr"}
_KEY = {v: k for k, v in FAULT_NAMES.items()}


def tree_bands(fs: float, min_bandwidth: float) -> list[tuple[float, float]]:
    """Bands of the fast-kurtogram 1/3-binary tree (levels 0, 1, 1.6, 2, ...) at least
    ``min_bandwidth`` Hz wide, widest first."""
    out = []
    nb_list = [1]
    k = 1
    while True:
        row = [2**k, 3 * 2 ** (k - 1)]
        nb_list += row
        if fs / 2 / row[0] < min_bandwidth:
            break
        k += 1
    for nb in sorted(set(nb_list)):
        w = fs / 2 / nb
        if w >= min_bandwidth or nb == 1:
            out += [(i * w, (i + 1) * w) for i in range(nb)]
    return out


def detection_threshold_db(pfa: float, n_bins: int) -> float:
    """Power-ratio threshold (dB over the median floor) for a family-wise false-alarm
    probability ``pfa`` over ``n_bins`` independent exponential (chi-square-2) bins."""
    if not 0 < pfa < 1:
        raise ParameterError(f"false-alarm probability must be in (0, 1), got {pfa}")
    n = max(int(n_bins), 1)
    per_bin = -math.expm1(math.log1p(-pfa) / n)
    return 10.0 * math.log10(-math.log2(per_bin))


def _db(ratio: float) -> float:
    """10 log10(ratio), floored at -300 dB so the evidence stays finite (JSON-safe)."""
    return 10 * math.log10(ratio) if ratio > 1e-30 else -300.0


def _family_pvalues(ratio: np.ndarray, n_bins: np.ndarray) -> np.ndarray:
    """Probability that the largest of ``n_bins`` noise bins exceeds ``ratio`` x median,
    elementwise (1 where ``ratio`` is not a positive number)."""
    r = np.asarray(ratio, dtype=float)
    ok = np.isfinite(r) & (r > 0)
    per_bin = np.minimum(2.0 ** (-np.where(ok, r, 1.0)), 1 - 1e-16)
    return np.where(ok, -np.expm1(np.asarray(n_bins) * np.log1p(-per_bin)), 1.0)


def _family_pvalue(ratio: float, n_bins: int) -> float:
    """Probability that the largest of ``n_bins`` noise bins exceeds ``ratio`` x median."""
    return float(_family_pvalues(np.asarray(ratio), np.asarray(n_bins)))


def _window_threshold(p: float, n_bins: int) -> float:
    """Ratio t with Pr(max of ``n_bins`` exponential bins > t x median) = ``p``."""
    return 10 ** (detection_threshold_db(p, max(n_bins, 1)) / 10)


def _json_safe(obj: Any) -> Any:
    """A copy with non-finite floats as None and numpy scalars as Python ones (JSON-safe)."""
    t = type(obj)  # the common leaves first: the band search converts ~30000 per record
    if t is float:
        return obj if math.isfinite(obj) else None
    if t is int or t is bool or t is str or obj is None:
        return obj
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _clip_index(i: np.ndarray, top: int) -> np.ndarray:
    """Integer indices ``i`` clipped to ``[0, top]``: ``np.clip``'s result without its
    per-call overhead, which the fault search pays thousands of times per record."""
    return np.minimum(np.maximum(i, 0), top)


def _excluded_cum(excluded: np.ndarray) -> np.ndarray:
    """Running count of excluded bins, ``cum[b] - cum[a]`` = excluded bins in ``[a, b)``."""
    out = np.zeros(excluded.size + 1, dtype=np.int64)
    np.cumsum(excluded, out=out[1:])
    return out


def _teeth(
    R: np.ndarray, df: float, pos: np.ndarray, orders: np.ndarray, n: int | np.ndarray,
    excluded: np.ndarray, hit_pfa: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Comb teeth at ``pos`` (Hz): hit flags, peak frequencies, orders and peak ratios of the
    teeth kept, and their indices into ``pos``.

    Window: +-(1 + m / 2n) bins (the fundamental's +-1/2 bin scaled by m/n; ``n`` a scalar or
    one order per position, so that several combs are evaluated in one call); a tooth whose
    window, widened by one bin, touches an ``excluded`` bin (boolean mask over the SES bins)
    is dropped; a hit exceeds the ``hit_pfa`` threshold of the maximum over its window."""
    nR = R.size
    tol = 1.0 + orders / (2.0 * n)
    lo = np.ceil(pos / df - tol).astype(np.int64)
    hi = np.floor(pos / df + tol).astype(np.int64)
    # running count of excluded bins (callers may pass it precomputed, length nR + 1)
    cum = excluded if excluded.size == nR + 1 else _excluded_cum(excluded)
    kept, jpk, rpk = _window_peaks(np.asarray(R, dtype=np.float64), lo, hi, cum)
    w = np.maximum(hi[kept] - lo[kept] + 1, 1)
    thr_w = -np.log2(-np.expm1(np.log1p(-hit_pfa) / w))  # _window_threshold, vectorised
    return rpk > thr_w, jpk * df, orders[kept], rpk, kept


@njit(cache=True, nogil=True)
def _window_peaks(
    R: np.ndarray, lo: np.ndarray, hi: np.ndarray, cum: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_teeth`'s windows ``[lo, hi]`` compiled (a comb test has thousands): the
    indices of the windows kept (inside ``[1, nR - 2]``, no excluded bin within one bin of
    the window, by the running count ``cum``), and each kept window's first peak bin and
    its value."""
    nR = R.size
    kept = np.empty(lo.size, np.int64)
    jpk = np.empty(lo.size, np.int64)
    rpk = np.empty(lo.size)
    n = 0
    for i in range(lo.size):
        a, b = lo[i], hi[i]
        if a < 1 or b > nR - 2 or cum[min(b + 2, nR)] - cum[max(a - 1, 0)] != 0:
            continue
        best, j = -np.inf, a
        for k in range(a, b + 1):
            if R[k] > best:
                best, j = R[k], k
        kept[n], jpk[n], rpk[n] = i, j, best
        n += 1
    return kept[:n], jpk[:n], rpk[:n]


def _tooth_level(on: np.ndarray, orders: np.ndarray, ratios: np.ndarray) -> dict[str, Any]:
    """The comb's hits (orders and ratios, for :func:`local_tooth_ratio`) and their median
    ratio (its typical tooth; NaN when there is none)."""
    return {"tooth_ratio": float(np.median(ratios[on])) if np.any(on) else float("nan"),
            "hit_orders": [int(round(m)) for m in orders[on]],
            "hit_ratios": [float(r) for r in ratios[on]]}


def local_tooth_ratio(comb: dict[str, Any], order: int) -> float:
    """Median ratio of the comb's hits within +-max(n / 2, 8) orders of ``order`` - its level
    where the tested line sits (comb teeth usually decay with frequency); NaN when the comb
    has no hit there."""
    m = np.asarray(comb.get("hit_orders", []), dtype=float)
    r = np.asarray(comb.get("hit_ratios", []), dtype=float)
    sel = np.abs(m - order) <= max(comb.get("order", order) / 2, 8)
    return float(np.median(r[sel])) if np.any(sel) else float("nan")


def known_comb_level(
    R: np.ndarray, df: float, fc: float, f_line: float, excluded: np.ndarray, *,
    fmax: float, sigma_hz: float = 0.0, hit_pfa: float = 0.01,
) -> dict[str, Any] | None:
    """Evidence of an already established comb (fundamental ``fc``) in this SES: the order n
    of ``f_line`` on it, whether the line coincides (``1.5 df + n sigma``) and the median
    ratio of the hits below the line here (``tooth_ratio``, see :func:`_tooth_level`). None
    when the line is not on the comb."""
    n = int(round(f_line / fc))
    if n < 2:
        return None
    tol = 1.5 * df + n * sigma_hz
    if abs(f_line - n * fc) > tol:
        return None
    m = np.arange(1, int(0.98 * fmax / fc))
    m = m[m % n != 0]
    excluded = _excluded_cum(excluded)
    on, _, m_on, r_on, _ = _teeth(R, df, m * fc, m.astype(float), n, excluded, hit_pfa)
    k1 = int(on.sum())
    # the comb was established in another band: its hits here give the tooth level
    return {"order": n, "fundamental_hz": fc, "fitted_fundamental_hz": fc,
            "fundamental_sigma_hz": sigma_hz, "source": "established in another band",
            "hits_on_comb": k1, "tested_on_comb": int(on.size),
            **_tooth_level(on, m_on, r_on),
            "line_offset_hz": abs(f_line - n * fc), "coincidence_tolerance_hz": tol,
            "significant": True, "explains": bool(k1 > 0)}


def fisher_greater(k1: int, n1: int, k2: int, n2: int) -> float:
    """One-sided Fisher exact p-value that ``k1 / n1`` exceeds ``k2 / n2``: the hypergeometric
    tail ``Pr(K >= k1)`` for ``k1 + k2`` successes drawn into groups of ``n1`` and ``n2``."""
    return float(_fisher_greater(int(k1), int(n1), int(k2), int(n2)))


@njit(cache=True, nogil=True)
def _fisher_greater(k1: int, n1: int, k2: int, n2: int) -> float:
    """:func:`fisher_greater` compiled: a band search asks for thousands of tables."""
    if k1 == 0:
        return 1.0
    kt, nt = k1 + k2, n1 + n2
    den = _log_choose(nt, n1)
    k_hi = min(kt, n1)
    terms = np.empty(max(k_hi - k1 + 1, 0))
    m = 0
    for k in range(k1, k_hi + 1):
        if n1 - k <= nt - kt:
            terms[m] = _log_choose(kt, k) + _log_choose(nt - kt, n1 - k) - den
            m += 1
    if m == 0:
        return 0.0
    mx = terms[:m].max()
    acc = 0.0
    for i in range(m):
        acc += math.exp(terms[i] - mx)
    return min(1.0, math.exp(mx) * acc)


@njit(cache=True, nogil=True)
def _log_choose(a: int, b: int) -> float:
    """ln C(a, b)."""
    return math.lgamma(a + 1) - math.lgamma(b + 1) - math.lgamma(a - b + 1)


@njit(cache=True, nogil=True)
def _fisher_greater_many(
    k1: np.ndarray, n1: np.ndarray, k2: np.ndarray, n2: np.ndarray,
) -> np.ndarray:
    """:func:`fisher_greater` elementwise (1 where a group has fewer than 3 positions)."""
    out = np.ones(k1.size)
    for i in range(k1.size):
        if n1[i] >= 3 and n2[i] >= 3:
            out[i] = _fisher_greater(k1[i], n1[i], k2[i], n2[i])
    return out


def comb_explanation(
    R: np.ndarray, df: float, f_line: float, excluded: np.ndarray, *,
    min_fundamental_hz: float, fmax: float, alpha: float = 0.01, hit_pfa: float = 0.01,
    max_order: int | None = None,
) -> dict[str, Any] | None:
    """Test whether a line at ``f_line`` is the n-th harmonic (n >= 2) of a lower-rate comb.

    A fault line can be a member of an unrelated periodic family: harmonics of a shaft
    sub-harmonic (looseness, rub), of another shaft or of a gear (e.g. CWRU 118 shows
    harmonics of about fr / 5; its 18th lies within 0.4 % of BPFO). For each order n with
    fundamental ``fc = f_line / n >= min_fundamental_hz`` the positions ``m fc``
    (m = 1 .. max_order n, m not a multiple of n, and away from the ``excluded`` bins - the fault's
    own harmonics, modulation sidebands and the shaft harmonics, which must not testify for
    the comb) are compared with the interleaved positions ``(m + 1/2) fc``: a position is a
    *hit* when the SES ratio to its median floor ``R`` exceeds the threshold of a
    ``hit_pfa`` false alarm over its window. One-sided Fisher exact test of "hits are more
    frequent on the comb than between its teeth", Bonferroni over the orders tried
    (``alpha / n_orders``) - the between-teeth rate makes the test immune to an SES that is
    simply rich in lines. When significant, the comb fundamental is refined by least squares
    on its hits, and the line *coincides* with the comb when it lies within
    ``1.5 df + n sigma(fc_fit)`` of ``n fc_fit``: a genuine fault line that merely lies near
    a comb harmonic is kept. A coinciding line is still kept by the caller when it passes
    its detection threshold over the comb's typical tooth (``tooth_ratio``, the median
    ratio of the hits *below* the line, m < n, where the fault family itself has no lines
    once its harmonics, sidebands and shaft lines are excluded; the teeth above it can be
    the fault's own far sidebands) instead of over the noise floor: the comb is then the
    floor at that position. No hit below the line: the comb is not established independently
    of the fault, and nothing is absorbed. A fault line on top of a weak comb (CWRU 105: BPFI
    lies within 0.05 Hz of the 27th harmonic of the rig's fr / 5 comb) stands far above it.

    Returns the evidence dict of the most significant order, or None when no order can be
    tested (``explains`` tells whether the line is explained).
    """
    nmax = int(f_line // max(min_fundamental_hz, 8 * df))
    if nmax < 2:
        return None
    excluded = _excluded_cum(excluded)
    n_orders = nmax - 1
    # every order's teeth (m fc) and between-teeth positions ((m + 1/2) fc) in one pass
    orders = np.arange(2, nmax + 1)
    mmax = (0.98 * fmax / (f_line / orders)).astype(np.int64) - 1
    if max_order is not None:
        mmax = np.minimum(max_order * orders, mmax)
    orders, mmax = orders[mmax >= 3], mmax[mmax >= 3]
    if orders.size == 0:
        return None
    n_rep = np.repeat(orders, mmax)
    m_rep = np.arange(n_rep.size) - np.repeat(np.cumsum(mmax) - mmax, mmax) + 1  # 1..mmax
    on_grid = m_rep % n_rep != 0
    n_all, m_all = n_rep[on_grid], m_rep[on_grid].astype(float)
    fc_all = f_line / n_all
    on, f_on, m_on, r_on, k_on = _teeth(R, df, m_all * fc_all, m_all, n_all, excluded, hit_pfa)
    off, _, _, _, k_off = _teeth(R, df, (m_all + 0.5) * fc_all, m_all + 0.5, n_all, excluded,
                                 hit_pfa)
    g_on, g_off = n_all[k_on], n_all[k_off]
    n_tested_on = np.bincount(g_on, minlength=nmax + 1)
    n_tested_off = np.bincount(g_off, minlength=nmax + 1)
    n_hits_on = np.bincount(g_on, weights=on, minlength=nmax + 1).astype(int)
    n_hits_off = np.bincount(g_off, weights=off, minlength=nmax + 1).astype(int)
    ns = np.unique(n_all)
    n1s, n2s = n_tested_on[ns], n_tested_off[ns]
    testable = (n1s >= 3) & (n2s >= 3)
    if not testable.any():
        return None
    ps = _fisher_greater_many(n_hits_on[ns], n1s, n_hits_off[ns], n2s)
    i = int(np.argmin(np.where(testable, ps, np.inf)))  # the lowest order of the smallest p
    n = int(ns[i])
    best: dict[str, Any] = {
        "order": n, "fundamental_hz": f_line / n, "hits_on_comb": int(n_hits_on[n]),
        "tested_on_comb": int(n1s[i]), "hits_between": int(n_hits_off[n]),
        "tested_between": int(n2s[i]), "p_value": float(ps[i])}
    sel = g_on == best["order"]
    on_n, m_n = on[sel], m_on[sel]
    best.update(_f=f_on[sel][on_n], _m=m_n[on_n], **_tooth_level(on_n, m_n, r_on[sel]))
    level = alpha / n_orders
    best["alpha_per_order"] = level
    best["n_orders"] = n_orders
    best["significant"] = bool(best["p_value"] < level)
    explains = False
    if best["significant"]:
        mm, ff = best.pop("_m"), best.pop("_f")
        fc_fit = float(np.sum(mm * ff) / np.sum(mm * mm))
        res = ff - mm * fc_fit
        sig = float(np.sqrt(np.sum(res**2) / max(mm.size - 1, 1) / np.sum(mm * mm)))
        n = best["order"]
        gap = abs(f_line - n * fc_fit)
        best.update(fitted_fundamental_hz=fc_fit, fundamental_sigma_hz=sig, line_offset_hz=gap,
                    coincidence_tolerance_hz=1.5 * df + n * sig)
        explains = gap <= 1.5 * df + n * sig
    else:
        best.pop("_m"), best.pop("_f")
    best["explains"] = bool(explains)
    return best


#: shaft sub-harmonic combs tested for looseness: fr / q for these q, on the first
#: ``_LOOSE_TEETH`` orders j fr / q with j coprime to q (docs/diagnosis.md, "Looseness")
_LOOSE_QS = (2, 3, 4)
_LOOSE_TEETH = 4
#: a comb line is narrow when its peak stands above the mean of the bins 3..8 away on each
#: side (outside the Hann main lobe, +-2 bins, so uncorrelated with the peak) by the same
#: false-alarm level as above the 81-bin median floor; a broad hump raises those bins too
_RING = (3, 8)
#: teeth closer than this many bins cannot be told apart from their neighbours' rings
_LOOSE_MIN_SPACING_BINS = 10


def _shaft_order_tol(c: float | np.ndarray, df: float) -> float | np.ndarray:
    """Half-width (Hz) of the window in which a line at the shaft order (or sub-harmonic
    order) ``c`` (Hz, scalar or array) is searched: 2 bins + 0.2 % (speed error)."""
    return 2 * df + 0.002 * c


def _window_bins(c: float, tol: float, df: float) -> tuple[int, int]:
    """First and last bin (never bin 0) of the window ``c +- tol`` (Hz) at bin spacing
    ``df``; the last may lie beyond the spectrum (callers check)."""
    return max(int(np.ceil((c - tol) / df)), 1), int(np.floor((c + tol) / df))


def _binom_tail(k_total: int, m: int, u: float) -> float:
    """Pr(at least ``m`` of ``k_total`` independent uniform p-values are <= ``u``)."""
    return float(sum(math.comb(k_total, k) * u**k * (1 - u) ** (k_total - k)
                     for k in range(m, k_total + 1)))


def looseness_comb(
    P: np.ndarray, R: np.ndarray, df: float, fr: float, q: int, *, enbw: float = 1.5,
    avoid: Sequence[tuple[float, float]] = (), n_teeth: int = _LOOSE_TEETH,
) -> dict[str, Any] | None:
    """Test for a shaft sub-harmonic comb ``j fr / q`` (looseness, rub) in an SES.

    ``P`` is the SES power (``amplitude**2``), ``R`` its ratio to the 81-bin running median
    (the chi-square-2 statistic of :func:`identify_fault`), ``df`` the bin spacing and ``fr``
    the shaft rate (Hz), ``enbw`` the spectral window's equivalent noise bandwidth in bins.

    Teeth: the first ``n_teeth`` orders ``j`` coprime to ``q`` (q = 2: j = 1, 3, 5, 7; q = 3:
    1, 2, 4, 5) whose search window ``j fr / q +- (2 bins + 0.2 %)`` does not overlap an
    ``avoid`` interval (Hz; the fault lines under test must not testify for their own
    explanation; the next order is taken instead). Each tooth is the largest bin of its
    window (``w`` bins) and must be a *narrow line*: its p-value is the larger of

    * ``p_floor``: the window maximum of ``R``, ``_family_pvalue(R, w)``, and
    * ``p_line``: the peak power over the mean of the bins 3..8 away on each side (outside
      the Hann main lobe, +-2 bins, hence independent of the peak; fewer when the teeth are
      closer), whose null is exact for exponential bins, ``Pr(P > t mean) = (1 + t/n)^-n``
      with ``n`` the ring bins over ``enbw`` (adjacent Hann bins are correlated), times
      ``w`` (Bonferroni over the window).

    A broad hump (slip, non-stationarity: 3-5 Hz in our model's SES) lifts the ring with the
    peak and fails ``p_line``; one strong line fails the comb rule. Comb p-value (several
    orders are demanded): with ``p_(m)`` the m-th smallest of the K tooth p-values,
    ``min_{m >= 2} Pr(Bin(K, p_(m)) >= m)`` times ``K - 1`` (Bonferroni over m) - valid for
    independent teeth under the null. The teeth with ``p <= p_(m*)`` of the minimising m are
    the orders reported present (``hit_orders``). ``fundamental_pvalue`` is the tooth
    p-value of ``fr / q`` itself (j = 1): :func:`identify_fault` demands that it pass the
    comb's level too. Looseness impacts at fr / q put their fundamental into the SES as
    strongly as their harmonics; a fault near a half order has shaft-rate sidebands
    ``h f0 +- k fr`` on every half order, weakest far from the carrier (our model's
    inner-race record, BPFI at 5.46 fr, 2 s: 0.4, 3.6, 18 and 98 x the floor at 0.5, 1.5,
    2.5 and 6.5 fr in the widest band - a significant comb of teeth, but no fundamental).

    Returns None when the comb cannot be tested here (teeth closer than
    ``_LOOSE_MIN_SPACING_BINS`` bins, or fewer than 3 teeth inside the spectrum); else a
    dict with ``q``, ``fundamental_hz``, ``orders``, ``frequencies_hz``, ``tooth_ratios``
    (``R``), ``line_ratios`` (peak over ring mean), ``tooth_pvalues``, ``window_bins``,
    ``p_value``, ``hit_orders``, ``fundamental_pvalue``, ``fundamental_ratio`` and
    ``tooth_level`` (median tooth ``R``).
    """
    return _looseness_combs(P, R, df, fr, (q,), enbw=enbw, avoid=avoid, n_teeth=n_teeth)[0]


def _looseness_combs(
    P: np.ndarray, R: np.ndarray, df: float, fr: float, qs: Sequence[int], *,
    enbw: float = 1.5, avoid: Sequence[tuple[float, float]] = (),
    n_teeth: int = _LOOSE_TEETH,
) -> list[dict[str, Any] | None]:
    """:func:`looseness_comb` for several q at once (one vectorised pass over the teeth)."""
    nP = P.size
    plan: list[tuple[int, list[int], int]] = []
    for q in qs:
        sp = fr / q / df
        if sp < _LOOSE_MIN_SPACING_BINS:
            continue
        ring_out = min(_RING[1], int(sp) - 6)
        js: list[int] = []
        j = 0
        while len(js) < n_teeth:
            j += 1
            if math.gcd(j, q) != 1:
                continue
            c = j * fr / q
            tol = _shaft_order_tol(c, df)
            if c + tol + (ring_out + 3) * df >= nP * df:
                break
            if any(c + tol >= a and c - tol <= b for a, b in avoid):
                continue
            js.append(j)
        if len(js) >= 3:
            plan.append((q, js, ring_out))
    out: dict[int, dict[str, Any]] = {}
    if plan:
        qq = np.concatenate([np.full(len(js), q) for q, js, _ in plan])
        jj = np.concatenate([np.asarray(js, dtype=float) for _, js, _ in plan])
        r_out = np.concatenate([np.full(len(js), ro) for _, js, ro in plan])
        c = jj * fr / qq
        tol = _shaft_order_tol(c, df)
        i0 = np.maximum(np.ceil((c - tol) / df).astype(int), 1)
        i1 = np.floor((c + tol) / df).astype(int)
        w = i1 - i0 + 1
        idx = i0[:, None] + np.arange(int(w.max()))[None, :]
        vals = np.where(idx <= i1[:, None], P[np.minimum(idx, nP - 1)], -np.inf)
        k = i0 + np.argmax(vals, axis=1)
        d = np.arange(_RING[0], _RING[1] + 1)
        use = d[None, :] <= r_out[:, None]  # ring offsets 3..ring_out on each side
        lo_v = P[_clip_index(k[:, None] - d[None, :], nP - 1)]
        hi_v = P[_clip_index(k[:, None] + d[None, :], nP - 1)]
        n_ring = 2 * use.sum(axis=1)
        ring = np.where(use, lo_v + hi_v, 0.0).sum(axis=1) / n_ring
        n_eff = n_ring / max(enbw, 1.0)
        t_line = P[k] / np.maximum(ring, 1e-300)
        p_line = np.minimum(1.0, w * (1.0 + t_line / n_eff) ** (-n_eff))
        r_floor = R[k]
        p_floor = _family_pvalues(r_floor, w)
        p_all = np.maximum(p_floor, p_line)
        for q, js, _ in plan:
            s = qq == q
            p, rf = p_all[s], r_floor[s].tolist()
            ps = np.sort(p)
            K = ps.size
            tails = [_binom_tail(K, m, float(ps[m - 1])) for m in range(2, K + 1)]
            m_best = 2 + int(np.argmin(tails))
            hit = p <= ps[m_best - 1]
            out[q] = {"q": q, "fundamental_hz": fr / q, "orders": js,
                      "frequencies_hz": [float(v) for v in k[s] * df],
                      "tooth_ratios": rf,
                      "line_ratios": [float(v) for v in t_line[s]],
                      "tooth_pvalues": [float(v) for v in p],
                      "window_bins": [int(v) for v in w[s]],
                      "p_value": min(1.0, (K - 1) * min(tails)),
                      "hit_orders": [int(v) for v, h in zip(js, hit, strict=True) if h],
                      "fundamental_pvalue": float(p[0]) if js[0] == 1 else 1.0,
                      "fundamental_ratio": float(rf[0]) if js[0] == 1 else float("nan"),
                      "tooth_level": float(statistics.median(rf))}
    return [out.get(q) for q in qs]


def subharmonic_tooth_level(R: np.ndarray, df: float, fr: float, q: int, p: int) -> float:
    """Median ratio ``R`` of the shaft sub-harmonic comb's teeth next to order ``p / q``: the
    orders ``p +- 1, p +- 2`` not multiples of ``q`` (integer shaft orders are not teeth of
    this comb alone), each the maximum over ``+-(2 bins + 0.2 %)``; the comb's level where a
    line at ``p fr / q`` sits. NaN without a neighbour inside the spectrum."""
    vals = []
    for pp in (p - 2, p - 1, p + 1, p + 2):
        if pp <= 0 or pp % q == 0:
            continue
        c = pp * fr / q
        i0, i1 = _window_bins(c, _shaft_order_tol(c, df), df)
        if i1 >= R.size or i1 < i0:
            continue
        vals.append(float(R[i0:i1 + 1].max()))
    return float(np.median(vals)) if vals else float("nan")


def _looseness_text(lc: dict[str, Any], where: str) -> str:
    """Why fractional shaft orders of ``lc["q"]`` are looseness lines (for the evidence)."""
    orders = ",".join(str(j) for j in lc["hit_orders"])
    return (f"shaft sub-harmonic comb fr/{lc['q']} at orders {orders} present (looseness) "
            f"{where}")


@dataclass(frozen=True)
class FaultIdentification:
    """Outcome of :func:`identify_fault`.

    ``fault`` is ``"outer" | "inner" | "ball" | "none"``; ``confidence`` in [0, 1] (for
    "none" the family-wise p-value of the strongest candidate evidence, i.e. how well noise
    alone explains it); ``detected_frequency_hz`` the measured fundamental of the winning
    fault line (slip included) or None; ``evidence`` one dict per examined line;
    ``subharmonics`` the single-line sub-harmonic tests and ``looseness`` the shaft
    sub-harmonic comb tests (:func:`looseness_comb`), one per q, with whether q is present.
    """

    fault: str
    confidence: float
    detected_frequency_hz: float | None
    evidence: list[dict[str, Any]]
    threshold_db: float
    pfa: float
    n_bins_tested: int
    scores: dict[str, float]
    slip_estimate: float | None = None
    warnings: list[str] = field(default_factory=list)
    combs: dict[str, Any] = field(default_factory=dict)
    subharmonics: list[dict[str, Any]] = field(default_factory=list)
    looseness: list[dict[str, Any]] = field(default_factory=list)


def _ratio_at(P: np.ndarray, idx: np.ndarray, floor: float) -> np.ndarray:
    """max(P[idx-1..idx+1]) / floor, vectorised over idx (clipped to the array)."""
    n = P.size
    best = np.zeros(idx.shape)
    for d in (-1, 0, 1):
        j = _clip_index(idx + d, n - 1)
        best = np.maximum(best, P[j])
    return best / floor


def identify_fault(
    spectrum: EnvelopeSpectrum,
    freqs: FaultFrequencies,
    *,
    slip: float = 0.02,
    n_harmonics: int = 3,
    pfa: float = 1e-3,
    sideband_pfa: float = 0.01,
    faults: Sequence[str] = ("bpfo", "bpfi", "2bsf"),
    comb_test: bool = True,
    comb_alpha: float = 0.01,
    comb_min_fundamental: float | None = None,
    known_combs: Sequence[tuple[float, float]] = (),
    known_subharmonics: Mapping[int, str] | None = None,
    explain_away: bool = True,
) -> FaultIdentification:
    """Identify outer / inner / ball / none from an (squared) envelope spectrum.

    For each candidate fault line f0 (BPFO, BPFI, 2 x BSF):

    1. Search the fundamental within ``f0 (1 +- slip)`` (plus 2 bins) with a harmonic comb:
       the candidate f maximising ``sum_h log max(1, r(h f))`` over h = 1..n_harmonics, where
       ``r`` is the power ratio to the local median floor of harmonic h. Harmonics are thus
       forced to be consistent with one slip value.
    2. Evaluate each harmonic at ``h f`` (+- (1 + h/2) bins): detected when its ratio exceeds
       the family-wise threshold (:func:`detection_threshold_db`) and it does not coincide with
       an integer shaft harmonic ``k fr`` (a discrete, non-bearing component).
    3. Check the modulation sidebands: ``h f +- fr`` for BPFI (and BPFO, informative only) and
       ``h f +- FTF`` for 2 x BSF, at a per-line false-alarm probability ``sideband_pfa``.
    4. A fault is eligible when its fundamental, or at least two harmonics, are detected; the
       eligible fault with the largest score ``sum_h prominence_db / h`` (+ half the sideband
       prominences) wins. None eligible -> ``"none"``.
    4b. Competing periodicities (``comb_test``): a harmonic that is the n-th (n >= 2) tooth
       of a comb that is significant on its own teeth (:func:`comb_explanation`) counts only
       when it exceeds the comb's local tooth level by the threshold of ``pfa`` over
       ``n_harmonics`` lines; its sidebands follow it. A line at a fractional shaft order
       ``p/q fr`` of a shaft sub-harmonic q present (looseness, below) is treated like a
       shaft harmonic unless it exceeds the q comb's fundamental or its neighbouring teeth
       here by that same margin.
    5. Explaining away: the winner's harmonics and their +-1, +-2 modulation sidebands (with
       their jitter-broadened skirts) are replaced by the floor and the other faults are
       re-examined; one still eligible is reported as a combined fault / ambiguity.

    Confidence of a fault: ``c_lines = sum_h s_h / h / sum_h 1/h`` with
    ``s_h = clip((prominence - threshold) / 10 dB + 0.5, 0, 1)`` for detected lines (0 else),
    times ``0.7 + 0.3 x (fraction of expected sidebands detected)`` for inner / ball faults,
    times ``1 - 0.5 S2/S1`` when a second fault survives step 5 (ambiguity). It is a graded
    evidence score, not a probability. For ``"none"`` the confidence is the family-wise
    p-value of the strongest eligibility statistic (fundamental ratio, or second-largest
    harmonic ratio): the probability that Gaussian noise alone gives evidence that strong.

    Parameters
    ----------
    spectrum : EnvelopeSpectrum
        Preferably a squared envelope spectrum (the chi-square-2 statistic assumes it).
    freqs : FaultFrequencies
        Kinematic fault frequencies at the measured speed.
    slip : float
        Fractional slip tolerance of the fault lines (0.01-0.03 typical).
    n_harmonics : int
        Harmonics examined per fault.
    pfa : float
        Family-wise false-alarm probability of a detection on Gaussian noise.
    sideband_pfa : float
        Per-line false-alarm probability of a sideband check.
    faults : sequence of str
        Candidate lines among ``bpfo, bpfi, 2bsf``.
    comb_test : bool
        Run the competing-comb test (:func:`comb_explanation`) on every fault with a
        detected harmonic, and treat fractional shaft orders ``p/q fr`` as looseness lines when
        a shaft sub-harmonic q (q = 2, 3, 4) is present: its comb of narrow lines
        ``j fr / q`` and its fundamental ``fr / q`` pass :func:`looseness_comb` at
        ``comb_alpha / 3`` here, or q is in ``known_subharmonics``. The line is still counted
        when it exceeds the comb's fundamental or its neighbouring teeth here
        (:func:`subharmonic_tooth_level`) by the threshold of ``pfa`` over ``n_harmonics``
        lines. (The 5 single lines ``j fr / q`` below fr are tested at ``sideband_pfa / 5``
        and reported in ``subharmonics``, but one line does not establish looseness: a broad
        hump or a fault's far sideband can pass it.)
    comb_alpha : float
        Family-wise level of the comb test over the orders tried.
    comb_min_fundamental : float, optional
        Lowest comb fundamental tried, Hz (default ``fr / 8``).
    known_combs : sequence of (fundamental_hz, sigma_hz)
        Combs established elsewhere (another band of the same record); a line on one of them
        is judged against its teeth in this spectrum.
    known_subharmonics : mapping q -> str, optional
        Shaft sub-harmonics established elsewhere (another band of the same record, see
        :func:`diagnose`), with the reason shown in the evidence; their fractional orders
        are judged against the comb's teeth in this spectrum.
    explain_away : bool
        Step 5 (default). Without it the winner's confidence carries no ambiguity factor,
        no combined-fault warning is given and the lines have no ``explained_by_*`` flags;
        the fault, the scores and every line's detection are the same. :func:`diagnose`'s
        band search screens its bands so and identifies the band it keeps in full.
    """
    if not 0 <= slip < 0.2:
        raise ParameterError(f"slip must be a fraction in [0, 0.2), got {slip}")
    if n_harmonics < 1:
        raise ParameterError(f"n_harmonics must be >= 1, got {n_harmonics}")
    for fname in faults:
        if fname not in FAULT_NAMES:
            raise ParameterError(f"unknown fault line {fname!r}; use bpfo, bpfi or 2bsf")
    if not 0 < comb_alpha < 1:
        raise ParameterError(f"comb_alpha must be in (0, 1), got {comb_alpha}")
    comb_min = freqs.fr / 8 if comb_min_fundamental is None else float(comb_min_fundamental)
    if comb_min <= 0:
        raise ParameterError(f"comb_min_fundamental must be > 0 Hz, got {comb_min}")
    f, amp = spectrum.freq, spectrum.amplitude
    P = amp * amp
    df = spectrum.resolution
    fmax = float(f[-1])
    warnings: list[str] = []

    # --- plan the search windows and count the bins tested (family-wise threshold) ----------
    plan: dict[str, list[tuple[int, float, float, float]]] = {}
    n_total = 0
    n_fund = 0
    for name in faults:
        f0 = freqs[name]
        rows = []
        for h in range(1, n_harmonics + 1):
            c = h * f0
            w = slip * c + 2 * df
            if c + w >= fmax:
                if h == 1:
                    warnings.append(
                        f"{LABELS[name]} at {c:.1f} Hz lies beyond the envelope spectrum "
                        f"({fmax:.1f} Hz); widen the demodulation band"
                    )
                break
            i0, i1 = int(np.ceil((c - w) / df)), int(np.floor((c + w) / df))
            hw = max(5 * (i1 - i0 + 1), 40)
            floor_amp = local_floor(amp, i0, i1, hw)
            rows.append((h, c, w, max(floor_amp, 1e-300) ** 2))
            n_total += i1 - i0 + 1
            if h == 1:
                n_fund += i1 - i0 + 1
        plan[name] = rows
    thr_db = detection_threshold_db(pfa, max(n_total, 1))
    thr = 10 ** (thr_db / 10)
    # (keyed by the spectrum: P, or the explained-away copy Q; both live until the return)
    ratio_cache: dict[int, np.ndarray] = {}

    def _ratio_array(P: np.ndarray) -> np.ndarray:
        """SES power over its running median (81 bins): the per-bin chi-square-2 ratio."""
        key = id(P)
        if key not in ratio_cache:
            from scipy.ndimage import median_filter

            ratio_cache[key] = P / np.maximum(median_filter(P, size=81, mode="nearest"), 1e-300)
        return ratio_cache[key]

    # shaft sub-harmonics (mechanical looseness, rub: fr / 2, fr / 3, fr / 4) present in the
    # SES: a fault line at a fractional shaft order p / q of a present q is a looseness line,
    # like the integer shaft harmonics (an fr / 2 comb with its 3rd-order sidebands is
    # indistinguishable from a BPFO at 3.5 fr), unless it stands above the comb's teeth
    subsync: dict[int, dict[str, Any]] = {}  # q -> reason, median tooth ratio here
    subsync_lines: list[dict[str, Any]] = []
    loose_tests: list[dict[str, Any]] = []
    known_sub = dict(known_subharmonics or {})
    if comb_test:
        R0 = _ratio_array(P)
        # the fault lines under test never testify for their own explanation
        avoid = [(c - w, c + w) for rows in plan.values() for _h, c, w, _fl in rows]
        n_single = sum(1 for q in _LOOSE_QS for jq in range(1, q) if math.gcd(jq, q) == 1)
        a_single = sideband_pfa / n_single
        a_comb = comb_alpha / len(_LOOSE_QS)
        for q, lc in zip(_LOOSE_QS, _looseness_combs(P, R0, df, freqs.fr, _LOOSE_QS,
                                                     enbw=spectrum.enbw, avoid=avoid),
                         strict=True):
            if lc is None:
                loose_tests.append({"q": q, "testable": False,
                                    "established_elsewhere": known_sub.get(q)})
                if q in known_sub:
                    subsync[q] = {"reason": known_sub[q], "level": float("nan")}
                continue
            # the single lines j fr / q < fr, for the record only: one line (a hump, a
            # fault's far sideband) does not establish looseness, a comb does
            for jq, fj, rj, pj, w_j in zip(lc["orders"], lc["frequencies_hz"],
                                           lc["tooth_ratios"], lc["tooth_pvalues"],
                                           lc["window_bins"], strict=True):
                if jq > q:
                    break
                subsync_lines.append({"q": q, "j": jq, "frequency_hz": fj, "ratio": rj,
                                      "threshold": _window_threshold(a_single, w_j),
                                      "p_value": pj, "line_significant": bool(pj < a_single)})
            comb_here = max(lc["p_value"], lc["fundamental_pvalue"]) < a_comb
            loose_tests.append({**_json_safe(lc), "testable": True, "alpha": a_comb,
                                "present_here": bool(comb_here),
                                "established_elsewhere": known_sub.get(q)})
            if comb_here:
                reason = _looseness_text(lc, "in this band")
            elif q in known_sub:
                reason = known_sub[q]
            else:
                continue
            subsync[q] = {"reason": reason, "level": lc["fundamental_ratio"]}
    # a harmonic on an established comb must stand above the comb's typical tooth by the
    # threshold of pfa over the harmonics tested (the comb is the floor there)
    t_margin = 10 ** (detection_threshold_db(pfa, n_harmonics) / 10)

    def analyse(name: str, P: np.ndarray) -> dict[str, Any]:
        """Comb search, harmonics, sidebands, score and eligibility of one fault line."""
        rows = plan[name]
        f0 = freqs[name]
        _, c1, w1, _ = rows[0]
        cand = np.arange(int(np.ceil((c1 - w1) / df)), int(np.floor((c1 + w1) / df)) + 1) * df
        comb = np.zeros(cand.size)
        for h, _c, _w, fl in rows:
            r = _ratio_at(P, np.rint(h * cand / df).astype(int), fl)
            comb += np.log(np.maximum(r, 1.0))
        f_est = float(cand[int(np.argmax(comb))])
        s_est = f_est / f0
        lines = []
        for h, c, _w, fl in rows:
            tol = (1 + h / 2) * df
            i0 = max(int(np.ceil((h * f_est - tol) / df)), 1)
            i1 = min(int(np.floor((h * f_est + tol) / df)), f.size - 1)
            j = i0 + int(np.argmax(P[i0:i1 + 1]))
            ratio = P[j] / fl
            k = round(f[j] / freqs.fr)
            shaft = k >= 1 and abs(f[j] - k * freqs.fr) <= _shaft_order_tol(f[j], df)
            sub_q, sub_why, above, sub_level = None, None, None, None
            for q, info in subsync.items():
                p_q = round(f[j] * q / freqs.fr)
                if not p_q % q or abs(f[j] - p_q * freqs.fr / q) > _shaft_order_tol(f[j], df):
                    continue
                # a looseness tooth stands no higher than the comb's fundamental (an impact
                # train's SES teeth decay with order) nor than its neighbouring teeth (they
                # vary smoothly) allow: an excess over either is not looseness
                level = info["level"]
                near = subharmonic_tooth_level(_ratio_array(P), df, freqs.fr, q, p_q)
                if math.isfinite(near):
                    level = min(level, near) if math.isfinite(level) else near
                sub_level = level if math.isfinite(level) else None
                if math.isfinite(level) and ratio > t_margin * level:
                    above = q
                    continue
                sub_q, sub_why = q, info["reason"]
                break
            shaft = shaft or sub_q is not None
            lines.append({
                "fault": FAULT_NAMES[name], "line": f"{h}x{name.upper()}", "kind": "harmonic",
                "harmonic": h, "sideband": 0, "expected_hz": c, "frequency_hz": float(f[j]),
                "amplitude": float(np.sqrt(P[j])), "floor": math.sqrt(fl),
                "ratio": float(ratio),
                "prominence_db": _db(ratio),
                "threshold_db": thr_db, "detected": bool(ratio > thr and not shaft),
                "shaft_harmonic": bool(shaft), "shaft_subharmonic": sub_q,
                **({"looseness": sub_why} if sub_q is not None else {}),
                **({"subharmonic_tooth_ratio": sub_level} if sub_level is not None else {}),
                **({"above_subharmonic_comb": above} if above is not None and sub_q is None
                   else {}),
            })
        mod = _MOD[name]
        fm = freqs[mod] * (s_est if mod == "ftf" else 1.0)
        sbs = []
        amp_p = np.sqrt(P)
        for h, _c, _w, _fl in rows:
            for s in (-1, 1):
                cs = h * f_est + s * fm
                tol = 2 * df + slip * fm
                i0 = max(int(np.ceil((cs - tol) / df)), 1)
                i1 = min(int(np.floor((cs + tol) / df)), f.size - 1)
                if i1 < i0 or cs <= 0:
                    continue
                t_sb = 10 ** (detection_threshold_db(sideband_pfa, i1 - i0 + 1) / 10)
                j = i0 + int(np.argmax(P[i0:i1 + 1]))
                hw = max(5 * (i1 - i0 + 1), 40)
                fls = max(local_floor(amp_p, i0, i1, hw), 1e-300) ** 2
                ratio = P[j] / fls
                sbs.append({
                    "fault": FAULT_NAMES[name],
                    "line": f"{h}x{name.upper()}{s:+d}x{mod.upper()}",
                    "kind": "sideband", "harmonic": h, "sideband": s, "expected_hz": cs,
                    "frequency_hz": float(f[j]), "amplitude": float(np.sqrt(P[j])),
                    "floor": math.sqrt(fls), "ratio": float(ratio),
                    "prominence_db": _db(ratio),
                    "threshold_db": 10 * math.log10(t_sb), "detected": bool(ratio > t_sb),
                    "shaft_harmonic": False,
                })
        comb = None
        if comb_test and any(ln["detected"] for ln in lines):
            Rr = _ratio_array(P)
            excl = _exclusions(name, f_est, fm, Rr)
            comb = comb_explanation(Rr, df, f_est, excl, min_fundamental_hz=comb_min,
                                    fmax=fmax, alpha=comb_alpha)
            if comb is None or not comb["explains"] or not math.isfinite(comb["tooth_ratio"]):
                # established in another band: its level near this line is read here, on
                # the teeth away from this fault's family
                for fck, sgk in known_combs:
                    kc = known_comb_level(Rr, df, fck, f_est, excl, fmax=fmax, sigma_hz=sgk)
                    if kc is not None and kc["explains"] and math.isfinite(kc["tooth_ratio"]):
                        kc["local_test"] = comb  # this band's own (inconclusive) test
                        comb = kc
                        break
            if comb is not None and comb["explains"]:
                fc = comb["fitted_fundamental_hz"]
                tol_c = comb["coincidence_tolerance_hz"]
                absorbed_h = set()
                for ln in lines + sbs:  # harmonics first: a sideband follows its carrier
                    fl_ = ln["frequency_hz"]
                    on = abs(fl_ - round(fl_ / fc) * fc) <= tol_c * max(fl_ / f_est, 1.0)
                    if ln["kind"] == "harmonic":
                        r_here = ln["ratio"]  # the line's own detection statistic
                        tooth = local_tooth_ratio(comb, ln["harmonic"] * comb["order"])
                        ln["comb_tooth_ratio"] = tooth if math.isfinite(tooth) else None
                        member = on and math.isfinite(tooth) and r_here <= t_margin * tooth
                        if member:
                            absorbed_h.add(ln["harmonic"])
                    else:
                        member = on and ln["harmonic"] in absorbed_h
                    ln["comb_member"] = bool(member)
                    if member:
                        ln["detected"] = False
            if comb is not None:
                comb["margin_db"] = 10 * math.log10(t_margin)
        for ln in lines + sbs:
            ln.setdefault("comb_member", False)
        det_h = [ln for ln in lines if ln["detected"]]
        score = sum(ln["prominence_db"] / ln["harmonic"] for ln in det_h)
        score += 0.5 * sum(sb["prominence_db"] / sb["harmonic"] for sb in sbs if sb["detected"])
        eligible = any(ln["harmonic"] == 1 for ln in det_h) or len(det_h) >= 2
        wsum = sum(1 / ln["harmonic"] for ln in lines)
        conf = sum(
            min(max((ln["prominence_db"] - thr_db) / 10 + 0.5, 0.0), 1.0) / ln["harmonic"]
            for ln in det_h
        ) / wsum
        if name in ("bpfi", "2bsf") and sbs:
            conf *= 0.7 + 0.3 * sum(sb["detected"] for sb in sbs) / len(sbs)
        # statistic of the eligibility rule: fundamental, or the 2nd-largest harmonic ratio
        free = [ln for ln in lines if not ln["shaft_harmonic"] and not ln["comb_member"]]
        rs = sorted((ln["ratio"] for ln in free), reverse=True)
        stat = max([ln["ratio"] for ln in free if ln["harmonic"] == 1] + rs[1:2] + [0.0])
        return {"name": name, "lines": lines, "sidebands": sbs, "score": float(score) if det_h
                else 0.0, "eligible": eligible, "conf": conf, "f": f_est, "slip": s_est - 1,
                "stat": stat, "fm": fm, "comb": comb}

    def _exclusions(name: str, f_est: float, fm: float, Rr: np.ndarray) -> np.ndarray:
        """Bins of the fault family, which must never testify for a competing comb: shaft
        harmonics, the fault's harmonics with their modulation sidebands up to
        +-_COMB_SIDEBAND_ORDERS[name] and, for a ball fault, the cage lines - each with +-2
        bins plus its jitter-broadened skirt (the contiguous run of bins above the
        single-bin threshold of ``sideband_pfa``, at most the slip window)."""
        K = _COMB_SIDEBAND_ORDERS[name]
        ks = np.arange(1, int(fmax / freqs.fr) + 2) * freqs.fr
        hs = np.arange(1, int(fmax / f_est) + 2) * f_est
        k = np.arange(-K, K + 1)
        sb = (hs[:, None] + k[None, :] * fm).ravel()
        mods = np.arange(1, int(fmax / fm) + 2) * fm if name == "2bsf" else np.zeros(0)
        c = np.r_[ks, sb, mods]
        c = c[(c > 0) & (c < fmax)]
        ci = np.rint(c / df).astype(int)
        nR = Rr.size
        lab, run_lo, run_hi = _skirt_runs(Rr)
        cap = np.ceil(slip * c / df).astype(int) + 2
        # intervals [s, e] to mask: +-2 bins around each line, and every skirt run touching
        # those bins, clipped to the line's slip window
        s_ = [np.maximum(ci - 2, 0)]
        e_ = [np.minimum(ci + 2, nR - 1)]
        for d in range(-2, 3):
            j = ci + d
            ok = (j >= 0) & (j < nR)
            lid = np.where(ok, lab[_clip_index(j, nR - 1)], 0)
            ok &= lid > 0
            s_.append(np.maximum(run_lo[lid[ok]], np.maximum(ci[ok] - cap[ok], 0)))
            e_.append(np.minimum(run_hi[lid[ok]], np.minimum(ci[ok] + cap[ok], nR - 1)))
        s0, e0 = np.concatenate(s_), np.concatenate(e_)
        edges = np.zeros(nR + 1, np.int64)
        np.add.at(edges, s0, 1)
        np.add.at(edges, e0 + 1, -1)
        return np.cumsum(edges[:-1]) > 0

    t_skirt = 10 ** (detection_threshold_db(sideband_pfa, 1) / 10)
    runs_cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _skirt_runs(Rr: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The runs of bins above the single-bin skirt threshold: each bin's run label
        (1, 2, ... in frequency order; 0 outside a run) and each label's first and last bin
        (index 0 unused). The faults of one spectrum share them."""
        key = id(Rr)
        if key not in runs_cache:
            above = Rr > t_skirt
            edge = np.diff(above.astype(np.int8), prepend=0, append=0)
            starts, stops = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)
            lab = np.where(above, np.cumsum(edge[:-1] == 1), 0)
            runs_cache[key] = (lab, np.r_[-1, starts], np.r_[-1, stops - 1])
        return runs_cache[key]

    def mask_family(P: np.ndarray, res: dict[str, Any]) -> np.ndarray:
        """Replace the winner's harmonics and their +-1, +-2 modulation sidebands by the floor,
        so that other faults cannot claim them (explaining away). Each line is masked with
        its skirt (jitter broadens the lines): the bins around it that stay above the floor
        by the single-bin sideband threshold."""
        Q = P.copy()
        amp_p = np.sqrt(P)
        fw, fm = res["f"], res["fm"]
        h = 1
        while h * fw - 2 * fm < fmax:
            for m in range(-2, 3):
                c = h * fw + m * fm
                tol = (2 + h / 2) * df
                i0, i1 = _window_bins(c, tol, df)
                if i1 < i0 or i0 >= Q.size:
                    continue
                i1 = min(i1, Q.size - 1)
                hw = max(5 * (i1 - i0 + 1), 40)
                fl = local_floor(amp_p, i0, i1, hw) ** 2
                lim = int(np.ceil(slip * c / df)) + 2  # never grow beyond the slip window
                a, b = i0, i1
                while a > max(i0 - lim, 1) and P[a - 1] > t_skirt * fl:
                    a -= 1
                while b < min(i1 + lim, Q.size - 1) and P[b + 1] > t_skirt * fl:
                    b += 1
                Q[a:b + 1] = fl
            h += 1
        return Q

    active = [n for n in faults if plan[n]]
    results = {n: analyse(n, P) for n in active}
    scores = {n: results[n]["score"] for n in faults if n in results}
    for n in faults:
        scores.setdefault(n, 0.0)
    evidence = [e for n in active for e in results[n]["lines"] + results[n]["sidebands"]]
    eligible = [n for n in active if results[n]["eligible"]]
    combs = {FAULT_NAMES[n]: _json_safe(results[n]["comb"]) for n in active
             if results[n]["comb"] is not None}
    for fault_name, cb in combs.items():
        absorbed = [e["line"] for e in evidence if e["fault"] == fault_name and e["comb_member"]]
        cb["absorbed_lines"] = absorbed
        if cb["explains"] and absorbed:
            how = (f"{cb['hits_between']}/{cb['tested_between']} between, "
                   f"p = {cb['p_value']:.1e}" if "p_value" in cb else "established in another band")
            warnings.append(
                f"{fault_name} lines are harmonics of a {cb['fitted_fundamental_hz']:.3f} Hz "
                f"comb (order {cb['order']}, {cb['hits_on_comb']}/{cb['tested_on_comb']} teeth; "
                f"{how}): {', '.join(absorbed)} not counted as bearing evidence"
            )
    for e in evidence:
        if e["kind"] == "harmonic" and e.get("shaft_subharmonic") and e["ratio"] > thr:
            warnings.append(
                f"{e['line']} at {e['frequency_hz']:.2f} Hz is a fractional shaft order "
                f"({e['frequency_hz'] / freqs.fr:.2f} fr) and {e['looseness']}: not counted "
                "as bearing evidence"
            )
    if not eligible:
        stat = max([results[n]["stat"] for n in active] + [0.0])
        return FaultIdentification(
            "none", _family_pvalue(stat, max(n_fund, 1)), None, evidence, thr_db, pfa, n_total,
            scores, None, warnings, combs, subsync_lines, loose_tests,
        )
    win = max(eligible, key=lambda n: results[n]["score"])
    wres = results[win]
    conf = wres["conf"]
    # explaining away: do the other faults still stand once the winner's family is removed?
    others = [n for n in active if n != win] if explain_away else []
    Q = mask_family(P, wres) if others else P
    for other in others:
        ores = analyse(other, Q)
        for e in evidence:
            if e["fault"] == FAULT_NAMES[other]:
                e["explained_by_" + FAULT_NAMES[win]] = True
        if ores["eligible"] and ores["score"] > 0:
            for e in evidence:
                if e["fault"] == FAULT_NAMES[other]:
                    e["explained_by_" + FAULT_NAMES[win]] = False
            conf *= 1 - 0.5 * min(ores["score"] / max(wres["score"], 1e-9), 1.0)
            warnings.append(
                f"{LABELS[other]} lines stand above the threshold even after removing the "
                f"{LABELS[win]} family (score {ores['score']:.1f} vs {wres['score']:.1f}): "
                "a combined fault or an ambiguous spectrum"
            )
    if abs(wres["slip"]) > 0.9 * slip:
        warnings.append(
            f"the {LABELS[win]} line sits at the edge of the slip window "
            f"({wres['slip'] * 100:+.1f} %); check the rpm"
        )
    return FaultIdentification(
        FAULT_NAMES[win], float(min(max(conf, 0.0), 1.0)), wres["f"], evidence, thr_db, pfa,
        n_total, scores, float(wres["slip"]), warnings, combs, subsync_lines, loose_tests,
    )


# ------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Diagnosis:
    """Result of :func:`diagnose`.

    Attributes
    ----------
    fault : {"outer", "inner", "ball", "none"}
    confidence : float in [0, 1]
    detected_frequency_hz : float or None
        Measured fault-line fundamental (slip included), Hz.
    band_hz : (float, float)
        Demodulation band used, Hz.
    evidence : list of dict
        Every line examined (see :func:`identify_fault`).
    fault_frequencies : FaultFrequencies
        Kinematic frequencies at the rpm used.
    ses : (ndarray, ndarray)
        Cyclic frequency (Hz) and squared-envelope-spectrum amplitude.
    steps : list of dict
        Processing applied, in order, each with every parameter (defaults included).
    warnings : list of str
    threshold_db : float
        Detection threshold over the local floor, dB.
    kurtogram : object or None
        The :class:`bearingdx.kurtogram.Kurtogram` / ``Infogram`` that chose the band, or, with
        the band search, the fast kurtogram of the processed signal (for display; its choice
        is ``steps[band]["kurtogram_band_hz"]``).
    processed : ndarray or None
        The pre-processed signal (after order tracking / pre-whitening / MED), at ``fs``.
    fs : float
        Sampling rate of ``processed`` in Hz (equivalent rate after order tracking).
    rpm : float
    """

    fault: str
    confidence: float
    detected_frequency_hz: float | None
    band_hz: tuple[float, float]
    evidence: list[dict[str, Any]]
    fault_frequencies: FaultFrequencies
    ses: tuple[np.ndarray, np.ndarray]
    steps: list[dict[str, Any]]
    warnings: list[str]
    threshold_db: float = float("nan")
    kurtogram: Any = None
    processed: np.ndarray | None = None
    fs: float = float("nan")
    rpm: float = float("nan")

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly summary (no arrays)."""
        return {
            "fault": self.fault, "confidence": self.confidence,
            "detected_frequency_hz": self.detected_frequency_hz,
            "band_hz": list(self.band_hz), "threshold_db": self.threshold_db,
            "evidence": self.evidence, "steps": self.steps, "warnings": list(self.warnings),
            "fault_frequencies_hz": self.fault_frequencies.to_dict(),
        }


def _clip_fraction(x: np.ndarray) -> float:
    """Fraction of samples sitting at the record's extreme value (ADC rail)."""
    peak = np.max(np.abs(x))
    if peak == 0:
        return 0.0
    at = np.abs(np.abs(x) - peak) <= 1e-9 * peak
    return float(np.count_nonzero(at)) / x.size


def diagnose(
    signal_or_array: Signal | np.ndarray,
    fs: float | None = None,
    bearing: Bearing | str = "cwru-de-6205",
    rpm: float | None = None,
    *,
    channel: str | int | None = None,
    band: None | tuple[float, float] | Literal["kurtogram", "infogram", "search"] = "search",
    prewhiten: Literal["cpw", "ar", "drs"] | None = "drs",
    med: bool = False,
    med_length: int | None = None,
    slip: float = 0.02,
    n_harmonics: int = 3,
    pfa: float = 1e-3,
    tacho: str | int | np.ndarray | None = None,
    pulses_per_rev: int = 1,
    speed_profile: np.ndarray | None = None,
    min_bandwidth: float | None = None,
    kurtogram_level: int | None = None,
    kurtogram_estimator: Literal["antoni", "noncircular"] = "noncircular",
    comb_test: bool = True,
    comb_alpha: float = 0.01,
    progress: ProgressCallback | None = None,
    cancel: Any = None,
) -> Diagnosis:
    """One-call bearing diagnosis: pre-process, choose a band, SES, identify the fault.

    Chain (Randall & Antoni 2011): linear detrend -> [order tracking when ``tacho`` or
    ``speed_profile`` is given] -> removal of discrete components (``"drs"`` discrete/random
    separation, the default; ``"ar"`` linear-prediction residual; ``"cpw"``; None) -> [MED] ->
    band (by default ``"search"``: the band of the kurtogram tree whose SES carries the
    strongest fault evidence, tested at ``pfa / n_bands``; or the fast kurtogram,
    ``"infogram"``, a user ``(lo, hi)`` in Hz, None for the whole band) -> squared envelope
    spectrum (one-sided-band Hilbert route) -> :func:`identify_fault` (with the competing-comb
    and shaft sub-harmonic tests).

    Parameters
    ----------
    signal_or_array : Signal or ndarray
        The vibration record; a Signal brings its ``fs`` and, in its metadata, the ``rpm``.
    fs : float, optional
        Sampling rate in Hz (required for an array; must match a Signal's when given).
    bearing : Bearing or str
        Bearing or catalog name.
    rpm : float, optional
        Shaft speed in rev/min; from the Signal metadata when None (mean speed when order
        tracking).
    channel : str or int, optional
        Channel of a multi-channel Signal (first when None).
    band : None, (lo, hi), "kurtogram", "infogram" or "search"
        Demodulation band choice. ``"search"`` (default) tests the SES of every band of the
        kurtogram tree at least ``min_bandwidth`` wide for the fault lines, at
        ``pfa / n_bands`` each (Bonferroni, so the family-wise false-alarm probability stays
        ``pfa``), and keeps the band with the strongest evidence (a targeted selection in the
        spirit of Mauricio et al.'s IESFOgram, 2020). Combs found significant in any band
        (at ``comb_alpha / n_orders / n_bands``) are the record's own periodicities and are
        applied to every band; for "none" the confidence is the smallest band p-value times
        ``n_bands``. The kurtogram picks the most impulsive band, which an aperiodic source
        (a second resonance rung by random impacts) or a weak fault (CWRU 197) defeats; it
        was the default before and stays available.
    prewhiten : {"drs", "ar", "cpw", None}
        Removal of discrete components before band selection; DRS (default) removes only the
        discrete components and keeps the resonance shape the kurtogram needs - the
        Smith & Randall (2015) benchmark method M3 (DRS -> kurtogram -> SES).
    med : bool
        Minimum entropy deconvolution after pre-whitening (off by default: MED favours
        impulses and can suppress a spall's entry step).
    med_length : int, optional
        MED filter length in samples (default in :func:`bearingdx.preprocess.med`).
    slip, n_harmonics, pfa :
        See :func:`identify_fault`.
    tacho : channel name/index or ndarray, optional
        Tachometer pulse signal for order tracking (``pulses_per_rev`` pulses per revolution).
    speed_profile : ndarray, optional
        Shaft speed in rev/min at each sample, for order tracking without a tachometer.
    min_bandwidth : float, optional
        Narrowest band the kurtogram/infogram may choose, Hz. Default: wide enough for the
        SES to show ``n_harmonics`` harmonics of the highest fault line plus its modulation
        sidebands, ``(n_harmonics + 1) x max(BPFO, BPFI, 2 BSF) x (1 + slip)``.
    kurtogram_level : int, optional
        Decomposition depth of the kurtogram / infogram; when None, just deep enough for the
        narrowest band allowed by ``min_bandwidth`` (capped at Antoni's default).
    kurtogram_estimator : {"noncircular", "antoni"}
        Band kurtosis used for the choice: the normalised fourth-order cumulant (default; zero
        for Gaussian noise in every band) or Antoni's reference ``E|c|^4/E^2|c|^2 - 2``,
        which is biased upwards in the bands touching 0 and fs/2
        (:func:`bearingdx.kurtogram.fast_kurtogram`).
    comb_test, comb_alpha :
        Competing-comb and shaft sub-harmonic tests of :func:`identify_fault` (on, 0.01).
    progress, cancel :
        Progress callback ``(fraction, message)`` and cancel event.
    """
    from . import preprocess as pp
    from .kurtogram import fast_kurtogram, infogram

    steps: list[dict[str, Any]] = []
    warnings: list[str] = []
    band_fmax: float | None = None
    comb_opts: dict[str, Any] = {"comb_test": comb_test, "comb_alpha": comb_alpha}
    # --- input ------------------------------------------------------------------------------
    meta_rpm = None
    if isinstance(signal_or_array, Signal):
        sig = signal_or_array
        if fs is not None and abs(float(fs) - sig.fs) > 1e-9 * sig.fs:
            raise ParameterError(
                f"fs={fs:g} Hz contradicts the signal's own rate {sig.fs:g} Hz; drop --fs"
            )
        fs = sig.fs
        x = sig.channel(channel)
        meta_rpm = sig.rpm
        if isinstance(tacho, str | int) and not isinstance(tacho, bool):
            tacho = sig.channel(tacho)
        steps.append({"step": "input", "channel": sig.channels[sig.channel_index(channel)],
                      "fs_hz": fs, "n_samples": int(x.size)})
    else:
        if fs is None:
            raise ParameterError("an array needs its sampling rate: pass fs= in Hz")
        x = np.asarray(signal_or_array, dtype=np.float64)
        if x.ndim == 2:
            if channel is not None and not isinstance(channel, int | np.integer):
                raise ParameterError(
                    f"channel {channel!r}: a plain array has no channel names; pass an index "
                    "or a Signal"
                )
            if not 0 <= (channel or 0) < x.shape[1]:
                raise ParameterError(f"channel {channel} does not exist (0..{x.shape[1] - 1})")
            x = x[:, channel or 0]
        elif x.ndim != 1:
            raise ParameterError(f"the signal must be 1-D or (n, channels), got {x.shape}")
        if isinstance(tacho, str | int) and not isinstance(tacho, bool):
            raise ParameterError("a tachometer channel name needs a Signal; pass the pulse array")
        steps.append({"step": "input", "channel": channel, "fs_hz": float(fs),
                      "n_samples": int(x.size)})
    fs = float(fs)
    check_band(None, fs)
    if x.size < 1024:
        raise ParameterError(f"record too short for envelope analysis ({x.size} samples)")
    if not np.all(np.isfinite(x)):
        raise ParameterError("the signal contains NaN or infinite samples; clean or crop it")
    brg = get_bearing(bearing) if isinstance(bearing, str) else bearing
    clip = _clip_fraction(x)
    if clip > 1e-4:
        warnings.append(f"{clip * 100:.2f} % of samples sit at the extreme value (clipping?)")
    report(progress, 0.02, "detrend")
    check_cancel(cancel)
    x = pp.detrend(x)
    steps.append({"step": "detrend", "type": "linear"})

    # --- order tracking ---------------------------------------------------------------------
    if tacho is not None or speed_profile is not None:
        ot = pp.order_track(
            x, fs, tacho=None if tacho is None else np.asarray(tacho, dtype=np.float64),
            pulses_per_rev=pulses_per_rev,
            speed=None if speed_profile is None else np.asarray(speed_profile) / 60.0,
        )
        x = ot.samples
        fs = ot.samples_per_rev * ot.mean_speed_hz
        band_fmax = ot.params["max_valid_order"] * ot.mean_speed_hz
        rpm = ot.mean_speed_hz * 60.0
        steps.append({"step": "order_track", **ot.params,
                      "equivalent_fs_hz": fs, "mean_rpm": rpm})
    if rpm is None:
        rpm = meta_rpm
    if rpm is None:
        raise ParameterError("no shaft speed: pass rpm= (rev/min) or a file that records it")
    rpm = check_rpm(rpm)
    ff = fault_frequencies(brg, rpm)
    steps.append({"step": "kinematics", "bearing": brg.name, "rpm": rpm,
                  **{f"{k}_hz": v for k, v in ff.to_dict().items()}})
    report(progress, 0.15, "pre-whitening")
    check_cancel(cancel)

    # --- pre-whitening ----------------------------------------------------------------------
    if prewhiten == "cpw":
        x = pp.cepstrum_prewhiten(x)
        steps.append({"step": "prewhiten", "method": "cpw",
                      "definition": "real(ifft(X / |X|))"})
    elif prewhiten == "ar":
        x, info = pp.ar_residual(x)
        steps.append({"step": "prewhiten", "method": "ar", **info})
    elif prewhiten == "drs":
        x, info = pp.drs(x, fs)
        steps.append({"step": "prewhiten", "method": "drs", **info})
    elif prewhiten is not None:
        raise ParameterError(f"prewhiten must be 'cpw', 'ar', 'drs' or None, got {prewhiten!r}")
    if med:
        report(progress, 0.3, "MED")
        check_cancel(cancel)
        res = pp.med(x, filter_length=med_length)
        x = res.output
        steps.append({"step": "med", **res.params})

    # --- band -------------------------------------------------------------------------------
    report(progress, 0.45, "band selection")
    check_cancel(cancel)
    f_top = max(ff.bpfo, ff.bpfi, ff.two_bsf)
    if min_bandwidth is None:
        min_bandwidth = (n_harmonics + 1) * f_top * (1 + slip)
    kg = None
    def max_freq_of(b: tuple[float, float]) -> float:
        """Highest cyclic frequency worth keeping: harmonics + sidebands, within the band."""
        return min(b[1] - b[0], (n_harmonics + 2) * f_top * (1 + slip) + 5 * ff.fr)

    if isinstance(band, str):
        if band not in ("kurtogram", "infogram", "search"):
            raise ParameterError(
                f"band must be (lo, hi), 'kurtogram', 'infogram', 'search' or None, got {band!r}"
            )
    def tree_depth() -> int:
        """Kurtogram depth: ``kurtogram_level``, or only as deep as the narrowest admissible
        band needs (the deeper levels do not change the shallower ones): binary rows down to
        width >= min_bandwidth, and the 1/3 rows, computed two levels above their own depth."""
        if kurtogram_level is not None:
            return kurtogram_level
        from .kurtogram import default_nlevel

        kb = math.floor(math.log2(fs / (2 * min_bandwidth)))
        kt = math.floor(math.log2(fs / (3 * min_bandwidth)))
        return min(max(kb, kt + 2, 1), default_nlevel(x.size))

    if band == "search":
        # the fast kurtogram too, for the record (reports show it) and for comparison: the
        # band it would have chosen is listed next to the one the search keeps. It runs in a
        # thread beside the band search, and so do the bands' SES, one tree level after the
        # other: their FFTs release the GIL the search's Python holds
        cands = [b for b in tree_bands(fs, min_bandwidth)
                 if band_fmax is None or b[1] <= band_fmax + 1e-9]
        pfa_band = pfa / len(cands)
        X = sfft.rfft(x)
        levels = [list(g) for _, g in itertools.groupby(cands, key=lambda b: b[1] - b[0])]
        first = []
        pool = ThreadPoolExecutor(max_workers=2)
        try:
            kg_job = pool.submit(fast_kurtogram, x, fs, nlevel=tree_depth(),
                                 estimator=kurtogram_estimator)
            jobs = [pool.submit(envelope_spectra, x, fs, lv, squared=True,
                                max_freq=[max_freq_of(b) for b in lv], spectrum=X)
                    for lv in levels]
            for lv, job in zip(levels, jobs, strict=True):
                for b, es_b in zip(lv, job.result(), strict=True):
                    check_cancel(cancel)
                    report(progress, 0.45 + 0.4 * len(first) / len(cands),
                           f"band {b[0]:.0f}-{b[1]:.0f} Hz")
                    id_b = identify_fault(es_b, ff, slip=slip, n_harmonics=n_harmonics,
                                          pfa=pfa_band, explain_away=False, **comb_opts)
                    first.append((b, es_b, id_b))
            kg = kg_job.result()
        finally:
            # on a cancel the levels still queued are dropped rather than computed
            pool.shutdown(wait=True, cancel_futures=True)
        kg_sel = kg.best_band(min_bandwidth=min_bandwidth, fmax=band_fmax)
        # combs established in any band (Bonferroni over the bands as well) are the record's
        # own periodicities: lines on them are judged against their teeth in every band
        known: dict[float, tuple[float, float]] = {}
        for _, _, id_b in first:
            for cb in id_b.combs.values():
                if cb.get("significant") and "fitted_fundamental_hz" in cb and \
                        cb["p_value"] < cb["alpha_per_order"] / len(cands):
                    fc = cb["fitted_fundamental_hz"]
                    known.setdefault(round(fc, 3), (fc, cb["fundamental_sigma_hz"]))
        known_list = sorted(known.values())
        # shaft sub-harmonic combs (looseness) likewise: present in the record when their comb
        # passes in any band at comb_alpha / n_q / n_bands (a single line never suffices here)
        record_subs: dict[int, tuple[float, str]] = {}
        for b, _, id_b in first:
            for lt in id_b.looseness:
                if lt.get("testable") and max(lt["p_value"], lt["fundamental_pvalue"]) < \
                        lt["alpha"] / len(cands) and (
                        lt["q"] not in record_subs or lt["p_value"] < record_subs[lt["q"]][0]):
                    record_subs[lt["q"]] = (lt["p_value"], _looseness_text(
                        lt, f"in band {b[0]:.0f}-{b[1]:.0f} Hz (p = {lt['p_value']:.1e}, "
                            f"pooled over {len(cands)} bands)"))
        known_sub = {q: why for q, (_, why) in sorted(record_subs.items())}
        def key_of(idb: FaultIdentification) -> tuple[bool, float]:
            return (idb.fault != "none", idb.scores.get(_KEY[idb.fault], 0.0)
                    if idb.fault != "none" else -idb.confidence)

        # The record's combs and sub-harmonics only take evidence away (a line on them must
        # clear a higher bar, eligibility and every score can only fall), so no band's key
        # rises on the second pass: visiting the bands by falling first-pass key, the search
        # stops at the first band that can no longer reach the best (the earliest band wins
        # ties, as in band order).
        recheck = bool(known_list or known_sub) and comb_test
        full_opts: dict[str, Any] = {
            "slip": slip, "n_harmonics": n_harmonics, "pfa": pfa_band, **comb_opts,
            **({"known_combs": known_list, "known_subharmonics": known_sub} if recheck
               else {})}
        best = None
        for n_done, k in enumerate(sorted(range(len(first)), key=lambda i: key_of(first[i][2]),
                                          reverse=True)):
            b, es_b, id_b = first[k]
            if best is not None and key_of(id_b) < best[0]:
                break
            if recheck and id_b.fault != "none":
                check_cancel(cancel)
                report(progress, 0.85 + 0.05 * n_done / len(first), "combs")
                id_b = identify_fault(es_b, ff, **full_opts)
            key = key_of(id_b)
            if best is None or key > best[0] or (key == best[0] and k < best[1]):
                best = (key, k, b, es_b, id_b)
        assert best is not None
        _, _, band_hz, es, ident = best
        if not recheck and ident.fault != "none":  # screened without the explaining away
            ident = identify_fault(es, ff, **full_opts)
        if ident.fault == "none":  # the smallest p-value of n_bands tests, Bonferroni-corrected
            ident = dataclasses.replace(
                ident, confidence=min(1.0, ident.confidence * len(cands)))
        steps.append({"step": "band", "method": "search", "n_bands": len(cands),
                      "min_bandwidth_hz": float(min_bandwidth), "band_hz": list(band_hz),
                      "pfa_per_band": pfa_band,
                      "record_combs_hz": [c[0] for c in known_list],
                      "record_subharmonics": [{"q": q, "reason": why}
                                              for q, why in known_sub.items()],
                      "kurtogram_band_hz": [kg_sel.low, kg_sel.high],
                      "kurtogram_value": kg_sel.value, "kurtogram_nlevel": kg.nlevel,
                      "kurtogram_estimator": kurtogram_estimator,
                      "rule": "1/3-binary tree bands >= min_bandwidth; SES of each tested at "
                              "pfa / n_bands (Bonferroni); strongest fault evidence wins; "
                              "combs significant in any band (alpha / n_orders / n_bands) are "
                              "applied to every band, and so are shaft sub-harmonic combs "
                              "(looseness) significant in any band (comb_alpha / 3 / n_bands)"})
    elif isinstance(band, str):
        nlevel = tree_depth()
        if band == "kurtogram":
            kg = fast_kurtogram(x, fs, nlevel=nlevel, estimator=kurtogram_estimator)
        else:
            kg = infogram(x, fs, nlevel=nlevel)
        sel = kg.best_band(min_bandwidth=min_bandwidth, fmax=band_fmax)
        band_hz = (sel.low, sel.high)
        steps.append({"step": "band", "method": band, "nlevel": kg.nlevel,
                      "min_bandwidth_hz": float(min_bandwidth), "max_frequency_hz": band_fmax,
                      "center_hz": sel.center,
                      "bandwidth_hz": sel.bandwidth, "level": sel.level, "value": sel.value,
                      "measure": kg.measure, "band_hz": list(band_hz),
                      **({"estimator": kurtogram_estimator} if band == "kurtogram" else {})})
    else:
        band_hz = check_band(band, fs)
        steps.append({"step": "band", "method": "user" if band is not None else "full",
                      "band_hz": list(band_hz)})
    if band_hz[1] - band_hz[0] < min_bandwidth:
        warnings.append(
            f"demodulation band {band_hz[1] - band_hz[0]:.0f} Hz wide is narrower than "
            f"{min_bandwidth:.0f} Hz: higher harmonics and sidebands fall outside the SES"
        )

    # --- SES and identification -------------------------------------------------------------
    report(progress, 0.9, "squared envelope spectrum")
    check_cancel(cancel)
    if band != "search":
        es = envelope_spectrum(x, fs, band_hz, squared=True, max_freq=max_freq_of(band_hz))
        ident = identify_fault(es, ff, slip=slip, n_harmonics=n_harmonics, pfa=pfa,
                               **comb_opts)
    steps.append({"step": "ses", **es.params, "resolution_hz": es.resolution})
    steps.append({"step": "identify", "slip": slip, "n_harmonics": n_harmonics, "pfa": pfa,
                  "sideband_pfa": 0.01, "threshold_db": ident.threshold_db,
                  "n_bins_tested": ident.n_bins_tested,
                  "statistic": "SES power / local median floor, chi-square-2 null",
                  "comb_test": comb_test, "comb_alpha": comb_alpha,
                  "comb_min_fundamental_hz": ff.fr / 8,
                  "comb_rule": "a fault line that is the n-th harmonic (n >= 2) of a comb "
                               "significant on its own teeth (Fisher exact test vs the "
                               "between-teeth positions, alpha / n_orders) counts only if it "
                               "exceeds the comb's median tooth by the pfa threshold over "
                               "n_harmonics lines",
                  "looseness_rule": "fractional shaft orders p/q fr (q = 2, 3, 4) are not "
                                    "bearing evidence when q is present - its comb of narrow "
                                    "lines j fr/q (4 orders, j coprime to q) and its "
                                    "fundamental fr/q at comb_alpha / 3 here, or at "
                                    "comb_alpha / 3 / n_bands in another band - unless the "
                                    "line exceeds the comb's fundamental or neighbouring teeth "
                                    "here by the pfa threshold over n_harmonics lines",
                  "combs": ident.combs, "shaft_subharmonics": ident.subharmonics,
                  "looseness_combs": ident.looseness})
    warnings.extend(ident.warnings)
    report(progress, 1.0, "done")
    return Diagnosis(
        ident.fault, ident.confidence, ident.detected_frequency_hz, band_hz, ident.evidence, ff,
        (es.freq, es.amplitude), steps, warnings, ident.threshold_db, kg, x, fs, rpm,
    )
