"""Band selection: Antoni's fast kurtogram (2007) and the infogram (Antoni 2016).

Fast kurtogram (J. Antoni, "Fast computation of the kurtogram for the detection of transient
faults", MSSP 21 (2007) 108-124): a 1/3-binary tree of quasi-analytic FIR filters. Each level
splits every band in two (filters ``h`` / ``g``, 16th order, cut-off 0.4, decimation by 2) and,
in between, in three (``h1, h2, h3``, 24th order, decimation by 3), giving the levels
0, 1, 1.6, 2, 2.6, ... with band widths ``fs / 2^(level + 1)``. In each band the spectral
kurtosis is the kurtosis of the complex envelope, ``E|c|^4 / E^2|c|^2 - 2`` (Eq. 9 with the
complex-Gaussian reference). The filters, the decimation phases, the transient trimming and
the map layout follow Antoni's reference implementation ``Fast_Kurtogram.m`` ('kurt2').

Two implementations of the same tree:

* ``method="fft"`` (default): the tree is run in the frequency domain - every filter is a
  product with its DFT, every decimation a fold of the spectrum, the (-1)^n shift a roll - so
  a level costs two inverse FFTs of the record (O(N log N) per level). Circular and linear
  convolution differ only in each band's first ``len(h) - 1`` samples, which the reference
  trims anyway, so the values are the reference values for the record truncated to a multiple
  of ``3 x 2^nlevel`` samples (at most 2.3 % of it at the default depth, dropped at the end).
* ``method="lfilter"``: a literal time-domain transcription (``scipy.signal.lfilter``) on the
  full record - slower, used by ``mode="matlab"`` and as the test reference.

Infogram (J. Antoni, "The infogram: entropic evidence of the signature of repetitive
transients", MSSP 74 (2016) 73-94): on the same tree, the spectral negentropy of the squared
envelope ``SE = |c|^2`` in the time domain, ``dI_e = < (SE/<SE>) ln(SE/<SE>) >`` (impulsiveness),
and in the frequency domain, the same functional of the squared envelope spectrum
``|DFT(SE)|^2`` over the non-zero cyclic frequencies (cyclostationarity, robust to isolated
impulses); the average infogram is ``(dI_e + dI_E) / 2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.fft as sfft
import scipy.signal as ssig
from numba import njit

from .errors import ParameterError

__all__ = [
    "BandChoice", "Kurtogram", "fast_kurtogram", "infogram", "antoni_filters",
    "default_nlevel",
]

_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class BandChoice:
    """One band of the 1/3-binary tree: centre, width, edges (Hz), level and map value."""

    center: float
    bandwidth: float
    low: float
    high: float
    level: float
    value: float

    def to_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


@dataclass(frozen=True, eq=False)
class Kurtogram:
    """A fast kurtogram or infogram.

    Attributes
    ----------
    kmap : ndarray, shape (n_rows, 3 * 2**nlevel)
        The map on Antoni's display grid (each band repeated over its columns), clipped at 0
        for the kurtogram.
    levels : ndarray, shape (n_rows,)
        Level of each row: 0, 1, log2(3), 2, 1 + log2(3), ... (band width fs / 2^(level+1)).
    freq : ndarray, shape (3 * 2**nlevel,)
        Centre frequency of each display column, Hz.
    rows : list of ndarray
        Per row, the value of every band in frequency order.
    fs : float
    nlevel : int
    measure : str
        ``"kurtosis"``, ``"negentropy-time"``, ``"negentropy-frequency"`` or
        ``"negentropy-average"``.
    best : BandChoice
        Maximum over the whole map.
    maps : dict
        For the infogram, the three maps by measure name.
    params : dict
        Everything that defined the computation.
    """

    kmap: np.ndarray
    levels: np.ndarray
    freq: np.ndarray
    rows: list[np.ndarray]
    fs: float
    nlevel: int
    measure: str
    best: BandChoice
    maps: dict[str, np.ndarray] = field(default_factory=dict)
    params: dict[str, Any] = field(default_factory=dict)

    def band(self, row: int, index: int) -> BandChoice:
        """The band ``index`` of row ``row``."""
        nb = self.rows[row].size
        w = self.fs / 2 / nb
        lo = index * w
        return BandChoice(lo + w / 2, w, lo, lo + w, float(self.levels[row]),
                          float(self.rows[row][index]))

    def best_band(
        self, *, min_bandwidth: float | None = None, max_bandwidth: float | None = None,
        fmin: float = 0.0, fmax: float | None = None,
    ) -> BandChoice:
        """Band of largest value among bands at least ``min_bandwidth`` and at most
        ``max_bandwidth`` wide (Hz) lying within ``[fmin, fmax]``. Falls back to the widest
        rows when no row is wide enough."""
        fmax = self.fs / 2 if fmax is None else fmax
        best: tuple[float, int, int] | None = None
        for r, vals in enumerate(self.rows):
            w = self.fs / 2 / vals.size
            if min_bandwidth is not None and w < min_bandwidth and r > 0:
                continue
            if max_bandwidth is not None and w > max_bandwidth:
                continue
            lo = np.arange(vals.size) * w
            ok = (lo >= fmin - 1e-9) & (lo + w <= fmax + 1e-9)
            if not ok.any():
                continue
            v = np.where(ok, vals, -np.inf)
            j = int(np.argmax(v))
            if best is None or v[j] > best[0]:
                best = (float(v[j]), r, j)
        if best is None:
            raise ParameterError(
                "no kurtogram band satisfies the bandwidth/frequency limits; relax them"
            )
        return self.band(best[1], best[2])


def default_nlevel(n: int, mode: Literal["antoni", "matlab"] = "antoni") -> int:
    """Default decomposition depth: Antoni's ``floor(log2 N) - 7`` (his recommended maximum)
    or MATLAB ``kurtogram``'s ``max(0, floor(log2 N) - 6)`` (as given in the project notes)."""
    lg = int(math.floor(math.log2(max(n, 2))))
    return max(0, lg - 6) if mode == "matlab" else max(1, lg - 7)


def antoni_filters() -> tuple[np.ndarray, ...]:
    """The analytic generating filters h, g (binary) and h1, h2, h3 (ternary) of
    ``Fast_Kurtogram.m``: ``h = fir1(16, 0.4) exp(2 i pi n / 8)``, ``g`` its quadrature
    mirror, ``h1 = fir1(24, 0.4 x 2/3) exp(2 i pi n / 12)``, ``h2 = h1 exp(2 i pi n / 6)``,
    ``h3 = h1 exp(2 i pi n / 3)``."""
    n_fir, fc = 16, 0.4
    h = ssig.firwin(n_fir + 1, fc) * np.exp(2j * np.pi * np.arange(n_fir + 1) * 0.125)
    n = np.arange(2, n_fir + 2)
    g = h[(1 - n) % n_fir] * (-1.0) ** (1 - n)
    n3 = int(1.5 * n_fir)
    h1 = ssig.firwin(n3 + 1, 2 / 3 * fc) * np.exp(2j * np.pi * np.arange(n3 + 1) * 0.25 / 3)
    h2 = h1 * np.exp(2j * np.pi * np.arange(n3 + 1) / 6)
    h3 = h1 * np.exp(2j * np.pi * np.arange(n3 + 1) / 3)
    return h, g, h1, h2, h3


# --- numba kernels of the frequency-domain tree --------------------------------------------
@njit(cache=True, nogil=True)
def _split_spectra(spec, HF, GF, T1, T2, T3, do_three):  # pragma: no cover - numba
    """One pass over the band spectra (rows of ``spec``, length n).

    Returns ``children`` (2 nb, n/2): row 2b the DFT of a_b = (h * x_b)[1::2], row 2b+1 the
    DFT of d_b (-1)^(m+1) with d_b = (g * x_b)[1::2] - i.e. -roll(D, n/4), so the rows are the
    next level's band spectra in frequency order - and, when ``do_three``, ``thirds``
    (3 nb, n/3), the DFTs of (h_j * x_b)[2::3], j = 1..3, also in frequency order. ``HF`` etc.
    are the filter DFTs at length n with the decimation-phase advance. The (-1)^(m+1) shift
    is exact only for even n/2; for odd n/2 (deepest level only) ``flip`` is True and D is
    returned unshifted.
    """
    nb, n = spec.shape
    n2 = n // 2
    n3 = n // 3
    flip = n2 % 2 == 1
    q = n2 // 2
    children = np.zeros((2 * nb, n2), dtype=np.complex128)
    nt = 3 * nb if do_three else 0
    thirds = np.zeros((nt, n3), dtype=np.complex128)
    sh = 0 if flip else q  # D'[k + q] = -D[k]
    sg = 0.5 if flip else -0.5
    for b in range(nb):
        a_row = children[2 * b]
        d_row = children[2 * b + 1]
        x_row = spec[b]
        for r in range(2):
            base = r * n2
            for k in range(n2):
                a_row[k] += x_row[base + k] * HF[base + k]
            for k in range(n2 - sh):
                d_row[k + sh] += x_row[base + k] * GF[base + k]
            for k in range(n2 - sh, n2):
                d_row[k + sh - n2] += x_row[base + k] * GF[base + k]
        for k in range(n2):
            a_row[k] *= 0.5
            d_row[k] *= sg
        if do_three:
            t1 = thirds[3 * b]
            t2 = thirds[3 * b + 1]
            t3 = thirds[3 * b + 2]
            for r in range(3):
                base = r * n3
                for k in range(n3):
                    v = x_row[base + k]
                    t1[k] += v * T1[base + k]
                    t2[k] += v * T2[base + k]
                    t3[k] += v * T3[base + k]
            for k in range(n3):
                t1[k] /= 3.0
                t2[k] /= 3.0
                t3[k] /= 3.0
    return children, thirds, flip


@njit(cache=True, nogil=True)
def _kurt_rows(c, start, noncircular):  # pragma: no cover - numba
    """Kurtosis of the complex envelope of every row of c[:, start:]: Antoni's kurt2
    ``E|c|^4 / E^2|c|^2 - 2``, minus ``|E c^2|^2 / E^2|c|^2`` when ``noncircular``."""
    nb, n = c.shape
    m = n - start
    out = np.zeros(nb)
    eps = 2.220446049250313e-16
    for b in range(nb):
        mr = 0.0
        mi = 0.0
        for i in range(start, n):
            mr += c[b, i].real
            mi += c[b, i].imag
        mr /= m
        mi /= m
        s2 = 0.0
        s4 = 0.0
        qr = 0.0
        qi = 0.0
        for i in range(start, n):
            xr = c[b, i].real - mr
            xi = c[b, i].imag - mi
            p = xr * xr + xi * xi
            s2 += p
            s4 += p * p
            qr += xr * xr - xi * xi
            qi += 2.0 * xr * xi
        e = s2 / m
        if e < eps:
            out[b] = 0.0
        else:
            k = (s4 / m) / (e * e) - 2.0
            if noncircular:
                k -= ((qr / m) ** 2 + (qi / m) ** 2) / (e * e)
            out[b] = k
    return out


# --- measures on a batch of band signals (rows of a 2-D complex array) -----------------------
def _kurt(c: np.ndarray, real: bool = False, noncircular: bool = False) -> np.ndarray:
    c = c - c.mean(axis=-1, keepdims=True)
    p = c.real**2 + c.imag**2 if np.iscomplexobj(c) else c * c
    e = p.mean(axis=-1)
    k4 = (p * p).mean(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = k4 / (e * e) - (3.0 if real else 2.0)
        if noncircular and not real:
            k = k - np.abs((c * c).mean(axis=-1)) ** 2 / (e * e)
    return np.where(e < _EPS, 0.0, k)


def _negentropy(p: np.ndarray) -> np.ndarray:
    m = p.mean(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = p / m
        v = np.where(u > 0, u * np.log(np.where(u > 0, u, 1.0)), 0.0)
    return np.where(m[..., 0] > 0, v.mean(axis=-1), 0.0)


def _measures(c: np.ndarray, which: tuple[str, ...], real: bool = False) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    if "kurtosis" in which:
        out["kurtosis"] = _kurt(c, real)
    if "kurtosis-nc" in which:
        out["kurtosis-nc"] = _kurt(c, real, noncircular=True)
    if "negentropy-time" in which or "negentropy-frequency" in which:
        cc = c - c.mean(axis=-1, keepdims=True)
        se = cc.real**2 + cc.imag**2
        if "negentropy-time" in which:
            out["negentropy-time"] = _negentropy(se)
        if "negentropy-frequency" in which:
            s = sfft.rfft(se - se.mean(axis=-1, keepdims=True), axis=-1, workers=-1)[..., 1:]
            out["negentropy-frequency"] = _negentropy(s.real**2 + s.imag**2)
    return out


def _interleave(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty((a.shape[0] * 2, a.shape[1]), dtype=np.result_type(a, b))
    out[0::2] = a
    out[1::2] = b
    return out


def _padded_dfts(filters: tuple[np.ndarray, ...], n: int) -> np.ndarray:
    """DFTs of length ``n`` of the zero-padded ``filters`` (one per row, transformed by all
    cores at once; ``scipy.fft.fft(f, n)`` of each, to the bit)."""
    taps = np.zeros((len(filters), n), dtype=np.result_type(*filters))
    for r, f in enumerate(filters):
        taps[r, :f.size] = f
    return sfft.fft(taps, axis=-1, workers=-1)


def _tree_rows(
    x: np.ndarray, nlevel: int, which: tuple[str, ...], method: str,
    cancel: Any = None,
) -> tuple[list[float], list[dict[str, np.ndarray]]]:
    """Run the 1/3-binary tree; returns the row levels and, per row, the measures of its
    bands in frequency order (Antoni's row order 0, 1, 1.6, 2, 2.6, ..., nlevel)."""
    from .progress import check_cancel

    h, g, h1, h2, h3 = antoni_filters()
    lh, lg = h.size - 1, g.size - 1  # transients trimmed: len(h)-1, len(g)-1 (TBFB: len(h)-1)
    levels: list[float] = [0.0]
    # level 0: the record itself (real): analytic signal for the negentropies
    res0 = _measures(x[None, :], tuple(w for w in which if w.startswith("kurtosis")),
                     real=True)
    if any(w.startswith("negentropy") for w in which):
        res0.update(_measures(ssig.hilbert(x)[None, :],
                              tuple(w for w in which if w.startswith("negentropy"))))
    rows: list[dict[str, np.ndarray]] = [res0]
    if nlevel == 0:
        return levels, rows
    l3 = math.log2(3) - 1
    if method == "lfilter":
        stack = x[None, :].astype(np.complex128)
        for k in range(1, nlevel + 1):
            check_cancel(cancel)
            a = ssig.lfilter(h, 1.0, stack, axis=-1)[:, 1::2]
            d = ssig.lfilter(g, 1.0, stack, axis=-1)[:, 1::2]
            d = d * (-1.0) ** np.arange(1, d.shape[1] + 1)
            ma, md = _measures(a[:, lh:], which), _measures(d[:, lg:], which)
            levels.append(float(k))
            rows.append({w: _interleave(ma[w][:, None], md[w][:, None])[:, 0] for w in which})
            if k <= nlevel - 1:
                ts = [ssig.lfilter(hj, 1.0, stack, axis=-1)[:, 2::3][:, lh:] for hj in (h1, h2, h3)]
                mt = [_measures(t, which) for t in ts]
                levels.append(k - 1 + 1 + l3)
                rows.append({w: np.stack([m[w] for m in mt], axis=1).ravel() for w in which})
            stack = _interleave(a, d)
        return levels, rows
    # frequency-domain tree on a record truncated to a multiple of 3 * 2^nlevel. The filter
    # DFTs (with the decimation-phase advance) are computed once at the full length N: at a
    # level of length n = N / 2^j the DFT bin k is the full-length bin 2^j k (a stride).
    n_full = x.size
    spec = sfft.fft(x.astype(np.complex128))[None, :]
    kk = np.arange(n_full)
    ph1 = np.exp(2j * np.pi * kk / n_full)  # advance one sample: keep conv[1::2]
    ph2 = ph1 * ph1  # advance two samples: keep conv[2::3]
    dfts = _padded_dfts((h, g, h1, h2, h3), n_full)
    HF, GF = dfts[0] * ph1, dfts[1] * ph1
    TF = [d * ph2 for d in dfts[2:]]
    del dfts
    only_kurt = len(which) == 1 and which[0].startswith("kurtosis")

    def measures(c: np.ndarray, start: int) -> dict[str, np.ndarray]:
        if only_kurt:
            return {which[0]: _kurt_rows(c, start, which[0] == "kurtosis-nc")}
        return _measures(c[:, start:], which)

    for k in range(1, nlevel + 1):
        check_cancel(cancel)
        nb, n = spec.shape
        stride = n_full // n
        fl = [np.ascontiguousarray(F[::stride]) for F in (HF, GF, *TF)]
        children, thirds, flip = _split_spectra(spec, *fl, k <= nlevel - 1)
        c = sfft.ifft(children, axis=-1, workers=-1)
        if flip:
            c[1::2, 0::2] *= -1.0  # (-1)^(m+1) in the time domain
        mc = measures(c[0::2], lh), measures(c[1::2], lg)  # a: trim len(h)-1, d: len(g)-1
        del c
        levels.append(float(k))
        rows.append({w: _interleave(mc[0][w][:, None], mc[1][w][:, None])[:, 0] for w in which})
        if k <= nlevel - 1:
            mt = measures(sfft.ifft(thirds, axis=-1, overwrite_x=True, workers=-1), lh)
            levels.append(k + l3)
            rows.append(mt)
        spec = children
    return levels, rows


def _prepare(x: Any, fs: float, nlevel: int | None, mode: str, method: str | None):
    x = np.asarray(x, dtype=np.float64).ravel()
    if not np.isfinite(fs) or fs <= 0:
        raise ParameterError(f"sampling rate must be a positive number of Hz, got {fs}")
    if not np.all(np.isfinite(x)):
        raise ParameterError("the signal contains NaN or infinite samples")
    if mode not in ("antoni", "matlab"):
        raise ParameterError(f"mode must be 'antoni' or 'matlab', got {mode!r}")
    n = x.size
    if n < 256:
        raise ParameterError(f"a kurtogram needs at least 256 samples, got {n}")
    nl = default_nlevel(n, mode) if nlevel is None else int(nlevel)
    lmax = int(math.floor(math.log2(n))) - 5
    if not 0 <= nl <= lmax:
        raise ParameterError(
            f"nlevel must be in 0..{lmax} for {n} samples (deepest bands need >= 32 samples), "
            f"got {nl}"
        )
    method = method or ("lfilter" if mode == "matlab" else "fft")
    if method not in ("fft", "lfilter"):
        raise ParameterError(f"method must be 'fft' or 'lfilter', got {method!r}")
    x = x - x.mean()
    n_used = n
    if method == "fft" and nl > 0:
        q = 3 * 2**nl
        n_used = (n // q) * q
        x = x[:n_used]
    return x, nl, method, n_used


def _build(
    rows_m: list[np.ndarray], levels: list[float], fs: float, nl: int, measure: str,
    clip: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, BandChoice]:
    ncol = 3 * 2**nl
    if clip:
        rows_m = [np.maximum(r, 0.0) for r in rows_m]
    kmap = np.vstack([np.repeat(r, ncol // r.size) for r in rows_m])
    freq = fs * (np.arange(ncol) / (3 * 2 ** (nl + 1)) + 1 / (3 * 2 ** (2 + nl)))
    i, j = np.unravel_index(int(np.argmax(kmap)), kmap.shape)
    nb = rows_m[i].size
    b = j // (ncol // nb)
    w = fs / 2 / nb
    best = BandChoice(b * w + w / 2, w, b * w, (b + 1) * w, float(levels[i]), float(kmap[i, j]))
    return kmap, np.asarray(levels), freq, best


def fast_kurtogram(
    x: Any, fs: float, nlevel: int | None = None, *,
    mode: Literal["antoni", "matlab"] = "antoni", method: Literal["fft", "lfilter"] | None = None,
    estimator: Literal["antoni", "noncircular"] = "antoni", cancel: Any = None,
) -> Kurtogram:
    """Antoni's fast kurtogram.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal (mean removed internally).
    fs : float
        Sampling rate in Hz.
    nlevel : int, optional
        Depth of the tree; ``floor(log2 N) - 7`` (Antoni) or, in ``mode="matlab"``,
        ``max(0, floor(log2 N) - 6)`` when None.
    mode : {"antoni", "matlab"}
        ``"matlab"`` uses MATLAB ``kurtogram``'s default level and the full-length time-domain
        filter bank (``method="lfilter"``).
    method : {"fft", "lfilter"}, optional
        Implementation; see the module docstring. ``"fft"`` by default in ``mode="antoni"``.
    estimator : {"antoni", "noncircular"}
        ``"antoni"``: ``E|c|^4 / E^2|c|^2 - 2`` (the reference, zero for *circular* Gaussian
        noise). ``"noncircular"``: the normalised fourth-order cumulant
        ``(E|c|^4 - 2 E^2|c|^2 - |E c^2|^2) / E^2|c|^2``, zero for any Gaussian band signal.
        They differ in the bands touching 0 and fs/2, where the quasi-analytic filters pass
        some negative frequencies of a real signal: there the reference is biased upwards
        (up to ~1 for white noise), the cumulant is not.

    Returns
    -------
    Kurtogram
        ``kmap`` clipped at 0 as in Antoni's code; ``best`` the maximum (centre, bandwidth).
    """
    if estimator not in ("antoni", "noncircular"):
        raise ParameterError(f"estimator must be 'antoni' or 'noncircular', got {estimator!r}")
    x, nl, method, n_used = _prepare(x, fs, nlevel, mode, method)
    key = "kurtosis" if estimator == "antoni" else "kurtosis-nc"
    levels, rows = _tree_rows(x, nl, (key,), method, cancel)
    rk = [r[key] for r in rows]
    kmap, lv, freq, best = _build(rk, levels, fs, nl, "kurtosis", clip=True)
    return Kurtogram(kmap, lv, freq, [np.maximum(r, 0.0) for r in rk], float(fs), nl,
                     "kurtosis", best, {},
                     {"nlevel": nl, "mode": mode, "method": method, "n_used": n_used,
                      "estimator": estimator,
                      "measure": "kurtosis of the complex envelope (kurt2)" if estimator ==
                      "antoni" else "normalised 4th-order cumulant (non-circular)"})


def infogram(
    x: Any, fs: float, nlevel: int | None = None, *,
    measure: Literal["average", "time", "frequency"] = "average",
    method: Literal["fft", "lfilter"] = "fft", cancel: Any = None,
) -> Kurtogram:
    """Antoni's infogram on the fast-kurtogram tree.

    ``measure`` selects the map used for ``kmap`` / ``best``: the average of the time- and
    frequency-domain spectral negentropies (default, the paper's recommended summary), or one
    of them. All three are in ``maps``.
    """
    if measure not in ("average", "time", "frequency"):
        raise ParameterError(f"measure must be 'average', 'time' or 'frequency', got {measure!r}")
    x, nl, method, n_used = _prepare(x, fs, nlevel, "antoni", method)
    levels, rows = _tree_rows(x, nl, ("negentropy-time", "negentropy-frequency"), method, cancel)
    rt = [r["negentropy-time"] for r in rows]
    rf = [r["negentropy-frequency"] for r in rows]
    ra = [(a + b) / 2 for a, b in zip(rt, rf, strict=True)]
    sel = {"average": ra, "time": rt, "frequency": rf}[measure]
    maps = {}
    for name, rr in (("time", rt), ("frequency", rf), ("average", ra)):
        maps[name] = _build(rr, levels, fs, nl, name, clip=False)[0]
    kmap, lv, freq, best = _build(sel, levels, fs, nl, measure, clip=False)
    return Kurtogram(kmap, lv, freq, sel, float(fs), nl, f"negentropy-{measure}", best, maps,
                     {"nlevel": nl, "method": method, "n_used": n_used, "measure": measure})
