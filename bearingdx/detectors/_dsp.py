"""Small signal-processing helpers shared by the built-in detectors (scipy.fft, no loops over
samples)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from scipy import fft as sfft
from scipy import signal as ss

from ..envelope import band_analytic
from ..errors import ParameterError


def analytic_band(x: np.ndarray, fs: float, low: float, high: float,
                  taper: float = 0.15) -> np.ndarray:
    """Analytic signal of ``x`` restricted to the band [low, high] Hz (one-sided spectrum,
    zero phase).

    The band edges are raised-cosine tapered over ``taper`` x the band width on each side, so
    the filter's impulse response is compact and an onset is smeared symmetrically (its
    half-height point stays at the true onset) instead of showing ideal-filter Gibbs ripples.
    """
    return BandRecord.of(x, fs).analytic([(low, high)], taper)[0]


@dataclass(frozen=True, eq=False)
class BandRecord:
    """A record with its one-sided spectrum, for the many band-limited analytic signals a
    detector takes of it (:func:`analytic_band`): the record is transformed once."""

    fs: float
    n: int
    spectrum: np.ndarray  # rfft at next_fast_len(n), the non-negative frequencies only

    @classmethod
    def of(cls, x: np.ndarray, fs: float) -> BandRecord:
        n = x.size
        nfft = sfft.next_fast_len(n)
        # only the non-negative frequencies are kept (the Nyquist bin of an even length
        # counts as negative), so the real-input transform holds everything needed
        return cls(float(fs), n, sfft.rfft(x, nfft)[:(nfft + 1) // 2])

    def analytic(self, bands: list[tuple[float, float]], taper: float = 0.15,
                 workers: int = -1) -> np.ndarray:
        """:func:`analytic_band` of the record in each band, one row per band (their inverse
        FFTs share ``workers`` threads)."""
        fs, npos = self.fs, self.spectrum.size
        nfft = sfft.next_fast_len(self.n)
        fp = sfft.rfftfreq(nfft, 1.0 / fs)[:npos]
        y = np.zeros((len(bands), nfft), dtype=np.complex128)
        for r, (lo, hi) in enumerate(bands):
            low = max(0.0, float(lo))
            high = min(float(hi), fs / 2)
            width = max(high - low, 1e-9)
            edge = max(taper * width, 2.0 * fs / nfft)
            gain = np.ones_like(fp)
            lo_ramp = (fp >= low - edge) & (fp < low + edge)
            hi_ramp = (fp > high - edge) & (fp <= high + edge)
            gain[fp < low - edge] = 0.0
            gain[fp > high + edge] = 0.0
            gain[lo_ramp] = 0.5 * (1 + np.sin(0.5 * np.pi * (fp[lo_ramp] - low) / edge))
            gain[hi_ramp] = np.minimum(
                gain[hi_ramp], 0.5 * (1 - np.sin(0.5 * np.pi * (fp[hi_ramp] - high) / edge)))
            w = 2.0 * gain
            w[0] = gain[0]
            y[r, :npos] = self.spectrum * w
        return sfft.ifft(y, axis=-1, workers=workers)[:, :self.n]


def onset_lead(band: tuple[float, float], threshold: float = 0.5, taper: float = 0.15
               ) -> float:
    """How early (s) the ``threshold`` rising crossing of the amplitude envelope in ``band``
    (Hz, :func:`analytic_band` with ``taper``) reads an impulse.

    The band filter is zero-phase: it spreads an event symmetrically about its instant, so
    an impulse's envelope (the filter's own, peaking at the impulse) reaches half its peak
    ~0.59/B before it (B the band width; 0.603/B for an ideal band, sinc(0.603) = 1/2). A
    sustained event (a step of the envelope: ringing that lasts longer than 1/B) is read at
    its instant. A real event lies between the two, so a half-height onset carries a bias in
    [-lead, 0] that the record cannot tell; its standard uncertainty (uniform) is
    lead / sqrt(12). Computed on the filter itself, at 8 x its top frequency.
    """
    lo, hi = float(band[0]), float(band[1])
    width = hi - lo
    if not width > 0:
        raise ParameterError(f"band {band} Hz: the upper edge must exceed the lower")
    fs = 8.0 * (hi + taper * width)
    n = int(64 * fs / width) | 1
    x = np.zeros(n)
    x[n // 2] = 1.0
    amp = np.abs(BandRecord.of(x, fs).analytic([(lo, hi)], taper)[0])
    i = n // 2
    return (i - rising_crossing(amp, threshold * amp[i], 0, i)) / fs


def envelope(x: np.ndarray, fs: float, band: tuple[float, float]) -> np.ndarray:
    """Amplitude envelope |analytic| of ``x`` in ``band`` (Hz)."""
    return np.abs(analytic_band(x, fs, band[0], band[1]))


def robust_floor(x: np.ndarray) -> tuple[float, float]:
    """(median, 1.4826 MAD) of ``x``: a noise floor and scale insensitive to sparse impulses."""
    med = float(np.median(x))
    return med, float(1.4826 * np.median(np.abs(x - med)))


def rising_crossing(y: np.ndarray, level: float, start: int, stop: int) -> float:
    """Fractional index of the last upward crossing of ``level`` at or before ``stop``
    searching back to ``start`` (linear interpolation); NaN if none."""
    start = max(int(start), 0)
    stop = min(int(stop), y.size - 1)
    if stop <= start:
        return math.nan
    seg = y[start:stop + 1]
    below = np.flatnonzero(seg < level)
    if below.size == 0:
        return math.nan
    i = below[-1]
    if i >= seg.size - 1:
        return math.nan
    y0, y1 = seg[i], seg[i + 1]
    frac = (level - y0) / (y1 - y0) if y1 != y0 else 0.0
    return start + i + float(np.clip(frac, 0.0, 1.0))


def parabolic_peak(y: np.ndarray, i: int) -> tuple[float, float]:
    """Sub-sample location and height of the peak at integer index ``i`` by a parabola through
    (i-1, i, i+1)."""
    if i <= 0 or i >= y.size - 1:
        return float(i), float(y[i])
    a, b, c = y[i - 1], y[i], y[i + 1]
    den = a - 2 * b + c
    if den >= 0:
        return float(i), float(b)
    p = 0.5 * (a - c) / den
    return i + p, float(b - 0.25 * (a - c) * p)


def _split_bands(nyq: float, min_freq: float, levels: int) -> Iterator[tuple[float, float]]:
    """Dyadic and 1/3 splits of [0, nyq] for levels 1..``levels``, clipped to start at
    ``min_freq`` (bands wholly below it are skipped), in search order."""
    for level in range(1, levels + 1):
        for parts in (2**level, 3 * 2 ** (level - 1)):
            edges = np.linspace(0.0, nyq, parts + 1)
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                if hi > min_freq:
                    yield max(lo, min_freq), hi


def kurtosis_band(x: np.ndarray, fs: float, min_freq: float, levels: int = 4
                  ) -> tuple[float, float]:
    """A demodulation band by a small spectral-kurtosis search (dyadic and 1/3 splits of
    [min_freq, fs/2], up to ``levels``): the band whose envelope has the largest kurtosis.

    A simple stand-in used when no band is given; :mod:`bearingdx.kurtogram` is the full fast
    kurtogram.
    """
    nyq = fs / 2
    best, best_k = (max(min_freq, 0.25 * fs), 0.45 * fs), -np.inf
    # a long record is searched on its first 2^18 samples: the kurtosis is stable on them
    seg = x[:min(x.size, 1 << 18)]
    spec = sfft.rfft(seg)
    for lo, hi in _split_bands(nyq, min_freq, levels):
        # The decimated band signal gives the full-rate moments exactly: |z|^2 and |z|^4 are
        # trigonometric polynomials of degree < 2 nb, and band_analytic samples them at
        # >= 2 nb points per record, so their sample means are their constant terms.
        z, _ = band_analytic(seg, fs, (lo, hi), spectrum=spec)
        e = z.real**2 + z.imag**2
        m = e.mean()
        if m <= 0:
            continue
        k = float(np.mean(e**2) / m**2 - 2.0)
        if k > best_k:
            best_k, best = k, (float(lo), float(hi))
    return best


def periodic_band(x: np.ndarray, fs: float, min_freq: float, f_fault: float,
                  levels: int = 3, n_harmonics: int = 3, slip: float = 0.03
                  ) -> tuple[float, float]:
    """A demodulation band chosen by how strongly its squared envelope repeats at the fault
    frequency: the band (dyadic and 1/3 splits of [min_freq, fs/2] up to ``levels``) whose
    squared-envelope spectrum has the largest sum, over harmonics 1..n of ``f_fault``
    (+- slip), of the line height over the median floor. Unlike spectral kurtosis it is not
    fooled by isolated, non-repetitive impulses (diagnosis notes)."""
    nyq = fs / 2
    n = min(x.size, 1 << 18)
    seg = x[:n] - np.mean(x[:n])
    nfft = sfft.next_fast_len(n)
    spec = sfft.fft(seg, nfft)
    f = sfft.fftfreq(nfft, 1.0 / fs)
    fe = sfft.rfftfreq(nfft, 1.0 / fs)
    win = [np.flatnonzero(np.abs(fe - k * f_fault) <= slip * k * f_fault + fe[1])
           for k in range(1, n_harmonics + 1)]
    floor_mask = (fe > 0.5 * f_fault) & (fe < (n_harmonics + 0.5) * f_fault)
    best, best_s = (max(min_freq, 0.25 * fs), 0.45 * fs), -np.inf
    for lo, hi in _split_bands(nyq, min_freq, levels):
        e = np.abs(sfft.ifft(np.where((f >= lo) & (f <= hi), 2 * spec, 0), nfft)) ** 2
        es = np.abs(sfft.rfft(e - e.mean()))
        fl = float(np.median(es[floor_mask])) if floor_mask.any() else 0.0
        if fl <= 0:
            continue
        score = sum(float(es[w].max()) / fl for w in win if w.size)
        if score > best_s:
            best_s, best = score, (float(lo), float(hi))
    return best


def find_exit_peaks(env: np.ndarray, fs: float, period: float, min_rel: float = 0.3,
                    n_sigma: float = 5.0) -> np.ndarray:
    """Indices of the ball-pass impulses in an envelope: local maxima at least 0.6 periods
    apart, higher than the noise floor + ``n_sigma`` robust sigmas and ``min_rel`` x the median
    of the stronger half of the candidates."""
    dist = max(1, int(0.6 * period * fs))
    peaks, _ = ss.find_peaks(env, distance=dist)
    if peaks.size == 0:
        return peaks
    med, sig = robust_floor(env)
    h = env[peaks]
    strong = np.sort(h)[h.size // 2:]
    ref = float(np.median(strong)) if strong.size else 0.0
    keep = (h > med + n_sigma * sig) & (h > min_rel * ref)
    return peaks[keep]


def track_exit_peaks(env: np.ndarray, fs: float, period: float, search: float = 0.15
                     ) -> np.ndarray:
    """Indices of one impulse per ball pass by period-guided tracking (no threshold): start
    at the strongest envelope peak, step one period forward and backward, take the largest
    sample within +- ``search`` periods of each prediction and update the period from the
    median of the recent intervals (follows slip and slow speed drift)."""
    n = env.size
    P = period * fs
    w = max(1, int(search * P))
    start = int(np.argmax(env))
    picks = [start]
    for direction in (1, -1):
        pos, p_est, hist = float(start), P, []
        while True:
            pred = pos + direction * p_est
            lo, hi = int(pred) - w, int(pred) + w + 1
            if lo < 0 or hi > n:
                break
            k = lo + int(np.argmax(env[lo:hi]))
            if k == int(pos):
                break
            hist.append(abs(k - pos))
            pos = float(k)
            p_est = float(np.median(hist[-8:])) if len(hist) >= 3 else P
            p_est = min(max(p_est, 0.8 * P), 1.2 * P)  # slip and drift stay within 20 %
            picks.append(k)
    return np.array(sorted(set(picks)), dtype=np.int64)
