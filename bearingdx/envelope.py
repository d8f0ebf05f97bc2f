"""Envelope analysis: squared envelope spectrum (SES), plain envelope spectrum, MATLAB-compatible
``envspectrum`` and fault-band metrics.

Default route ("Hilbert" route of Randall & Antoni 2011, section 3.3; Randall 2015 "Modern
envelope analysis"): take the FFT of the record, keep the one-sided band ``[lo, hi]`` (an ideal
band-pass that is also the analytic signal), move it to base band and inverse-FFT it on a
shorter grid of at least twice the band width. The result is the complex envelope, decimated
without aliasing; ``|z|^2`` is the squared envelope, whose spectrum is the SES.

Amplitude convention: one-sided amplitude spectrum of the (mean-removed) envelope signal,
window-corrected, so a component ``a cos(2 pi f t)`` of the envelope shows as a line of height
``a``. For ``x = A (1 + m cos(2 pi fm t)) cos(2 pi fc t)`` the plain envelope spectrum has a line
``A m`` at ``fm`` and the squared envelope spectrum has ``2 A^2 m`` at ``fm`` and
``A^2 m^2 / 2`` at ``2 fm``.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.fft as sfft
import scipy.signal as ssig
from numba import njit

from .errors import ParameterError
from .kinematics import FaultBand

__all__ = [
    "EnvelopeSpectrum", "BandMetric", "band_analytic", "envelope_spectrum", "fault_band_metrics",
    "squared_envelope_spectrum", "envspectrum_matlab", "band_metrics", "check_band",
    "amplitude_spectrum", "envelope_spectra",
]


@dataclass(frozen=True, eq=False)
class EnvelopeSpectrum:
    """An envelope spectrum.

    Attributes
    ----------
    freq : ndarray
        Cyclic (modulation) frequencies in Hz, from 0.
    amplitude : ndarray
        One-sided amplitude of the envelope (``kind="plain"``, signal units) or of the squared
        envelope (``kind="squared"``, signal units squared) at ``freq``.
    band : (float, float)
        Demodulation band in Hz.
    kind : {"squared", "plain"}
    method : str
        ``"hilbert-band"`` (default route), ``"matlab-hilbert"`` or ``"matlab-demod"``.
    fs_envelope : float
        Sampling rate of the envelope signal in Hz.
    enbw : float
        Equivalent noise bandwidth of the spectral window in bins (1 rectangular, 1.5 Hann).
    envelope : ndarray or None
        The (squared) envelope time signal at ``fs_envelope`` when requested.
    params : dict
        Every parameter used, defaults included.
    """

    freq: np.ndarray
    amplitude: np.ndarray
    band: tuple[float, float]
    kind: str
    method: str
    fs_envelope: float
    enbw: float = 1.0
    envelope: np.ndarray | None = None
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def resolution(self) -> float:
        """Frequency spacing in Hz."""
        return float(self.freq[1] - self.freq[0]) if self.freq.size > 1 else float("nan")


def _as_1d(x: Any, name: str = "signal") -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        a = np.squeeze(a)
    if a.ndim != 1:
        raise ParameterError(f"{name} must be one channel (1-D array), got shape {np.shape(x)}")
    if a.size < 16:
        raise ParameterError(f"{name} is too short ({a.size} samples); need at least 16")
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} contains NaN or infinite samples; clean or crop it first")
    return a


def check_band(band: Sequence[float] | None, fs: float) -> tuple[float, float]:
    """Validate a demodulation band ``(lo, hi)`` in Hz; None -> the whole band ``(0, fs/2)``."""
    if fs is None or not np.isfinite(fs) or fs <= 0:
        raise ParameterError(f"sampling rate must be a positive number of Hz, got {fs}")
    if band is None:
        return 0.0, fs / 2.0
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise ParameterError(f"band must be (low_hz, high_hz), got {band!r}") from None
    if not (0 <= lo < hi <= fs / 2 + 1e-9):
        raise ParameterError(
            f"band ({lo:g}, {hi:g}) Hz must satisfy 0 <= low < high <= fs/2 = {fs / 2:g} Hz"
        )
    return lo, min(hi, fs / 2.0)


def _band_rows(
    X: np.ndarray, n: int, fs: float, bands: Sequence[tuple[float, float]], oversample: float,
) -> list[tuple[int, int, int]]:
    """``(k_lo, k_hi, m)`` of each band: its first and last bin of the rfft ``X`` of ``n``
    samples and the length of its base-band inverse FFT."""
    df = fs / n
    rows = []
    for lo, hi in bands:
        k_lo = max(int(np.ceil(lo / df - 1e-9)), 1)  # DC never belongs to a band envelope
        k_hi = min(int(np.floor(hi / df + 1e-9)), X.size - 1)
        if k_hi < k_lo:
            raise ParameterError(
                f"band ({lo:g}, {hi:g}) Hz holds no frequency bin at resolution {df:.3g} Hz; "
                "widen it"
            )
        nb = k_hi - k_lo + 1
        rows.append((k_lo, k_hi, sfft.next_fast_len(max(int(np.ceil(oversample * nb)), 2))))
    return rows


def _band_analytic_rows(
    X: np.ndarray, n: int, rows: Sequence[tuple[int, int, int]], workers: int | None,
) -> np.ndarray:
    """Base-band analytic signals of bands sharing one inverse-FFT length, one per row."""
    m = rows[0][2]
    Y = np.zeros((len(rows), m), dtype=np.complex128)
    for r, (k_lo, k_hi, _) in enumerate(rows):
        nb = k_hi - k_lo + 1
        Y[r, :nb] = 2.0 * X[k_lo:k_hi + 1]
        if k_hi == n // 2 and n % 2 == 0:  # the Nyquist bin is real and must not be doubled
            Y[r, nb - 1] *= 0.5
    return sfft.ifft(Y, axis=-1, workers=workers) * (m / n)


def band_analytic(
    x: np.ndarray, fs: float, band: Sequence[float] | None = None, *, oversample: float = 2.0,
    spectrum: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
    """Complex envelope of ``x`` in a band by the one-sided-band FFT route.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Real signal.
    fs : float
        Sampling rate in Hz.
    band : (lo, hi) in Hz, optional
        Ideal band-pass; the whole band when None.
    oversample : float
        Length of the inverse FFT relative to the number of band bins. ``>= 2`` makes the
        squared envelope alias-free (its spectrum spans +-bandwidth).
    spectrum : ndarray, optional
        ``scipy.fft.rfft(x)`` if already computed (saves one FFT).

    Returns
    -------
    z : ndarray of complex
        Analytic band signal shifted to base band (``|z|`` is the envelope), periodic over the
        record; ``z`` has the same physical duration as ``x``.
    fs_z : float
        Its sampling rate in Hz (``fs * len(z) / len(x)``).
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    X = sfft.rfft(x) if spectrum is None else spectrum
    rows = _band_rows(X, n, fs, [check_band(band, fs)], oversample)
    return _band_analytic_rows(X, n, rows, None)[0], fs * rows[0][2] / n


@functools.lru_cache(maxsize=64)
def _hann(n: int) -> np.ndarray:
    """Periodic Hann window of ``n`` samples, read-only (a band search reuses a few lengths)."""
    w = ssig.get_window("hann", n, fftbins=True)
    w.flags.writeable = False
    return w


def amplitude_spectrum(
    e: np.ndarray, fs: float, *, window: Literal["hann"] | None = "hann",
    workers: int | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """One-sided, window-corrected amplitude spectrum of a real signal after removing its mean.

    ``e`` may hold several signals of one length, one per row (the spectra are then rows too;
    ``workers`` threads share their FFTs). Returns ``(freq_hz, amplitude, enbw_bins)``; a
    component ``a cos(2 pi f t)`` on a bin shows as ``a``.
    """
    e = np.asarray(e, dtype=np.float64)
    n = e.shape[-1]
    e = e - e.mean(axis=-1, keepdims=True)
    if window == "hann":
        w = _hann(n)
    elif window is None:
        w = np.ones(n)
    else:
        raise ParameterError(f"window must be 'hann' or None, got {window!r}")
    s = w.sum()
    amp = np.abs(sfft.rfft(e * w, axis=-1, workers=workers)) / s
    amp[..., 1:] *= 2.0
    if n % 2 == 0:
        amp[..., -1] *= 0.5
    enbw = n * float(np.sum(w * w)) / s**2
    return np.arange(amp.shape[-1]) * fs / n, amp, enbw


def envelope_spectrum(
    x: Any, fs: float, band: Sequence[float] | None = None, *,
    squared: bool = True, max_freq: float | None = None,
    window: Literal["hann"] | None = "hann", keep_envelope: bool = False,
    spectrum: np.ndarray | None = None,
) -> EnvelopeSpectrum:
    """(Squared) envelope spectrum by the one-sided-band Hilbert route.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal.
    fs : float
        Sampling rate in Hz.
    band : (lo, hi) in Hz, optional
        Demodulation band; the whole band ``(0, fs/2)`` when None.
    squared : bool
        Squared envelope (default, Randall 2015) or plain envelope ``|z|``.
    max_freq : float, optional
        Highest cyclic frequency kept, Hz; everything up to the band width when None.
    window : {"hann", None}
        Spectral window on the envelope.
    keep_envelope : bool
        Store the envelope time signal in the result.
    spectrum : ndarray, optional
        ``scipy.fft.rfft(x)`` when already computed (many bands of one record); ``x`` is
        then validated by the caller, once (a band search would re-check every sample for
        every band).

    Returns
    -------
    EnvelopeSpectrum
    """
    return envelope_spectra(x, fs, [band], squared=squared, max_freq=[max_freq], window=window,
                            keep_envelope=keep_envelope, spectrum=spectrum, workers=None)[0]


def envelope_spectra(
    x: Any, fs: float, bands: Sequence[Sequence[float] | None], *,
    squared: bool = True, max_freq: Sequence[float | None] | None = None,
    window: Literal["hann"] | None = "hann", keep_envelope: bool = False,
    spectrum: np.ndarray | None = None, workers: int | None = -1,
) -> list[EnvelopeSpectrum]:
    """:func:`envelope_spectrum` of one record in many bands (a band search).

    The record is transformed once; the bands whose base-band signals have one length share
    their inverse and envelope FFTs (``workers`` threads, all cores by default). Each result
    equals :func:`envelope_spectrum`'s for its band exactly. ``max_freq`` gives one highest
    cyclic frequency per band (Hz; None: the band width).
    """
    x = _as_1d(x) if spectrum is None else np.asarray(x)
    n = x.size
    X = sfft.rfft(x) if spectrum is None else spectrum
    lims = [check_band(b, fs) for b in bands]
    tops = [None] * len(lims) if max_freq is None else list(max_freq)
    if len(tops) != len(lims):
        raise ParameterError(f"{len(tops)} max_freq values for {len(lims)} bands")
    rows = _band_rows(X, n, fs, lims, 2.0)
    by_length: dict[int, list[int]] = {}
    for i, (_, _, m) in enumerate(rows):
        by_length.setdefault(m, []).append(i)
    out: list[EnvelopeSpectrum | None] = [None] * len(lims)
    for m, idx in by_length.items():
        Z = _band_analytic_rows(X, n, [rows[i] for i in idx], workers)
        E = (Z.real**2 + Z.imag**2) if squared else np.abs(Z)
        fs_z = fs * m / n
        f, A, enbw = amplitude_spectrum(E, fs_z, window=window, workers=workers)
        for r, i in enumerate(idx):
            lo, hi = lims[i]
            f_top = hi - lo if tops[i] is None else min(float(tops[i]), fs_z / 2)
            keep = f <= f_top + 1e-12
            out[i] = EnvelopeSpectrum(
                f[keep], A[r][keep], (lo, hi), "squared" if squared else "plain",
                "hilbert-band", fs_z, enbw, E[r].copy() if keep_envelope else None,
                {"band_hz": [lo, hi], "squared": squared, "window": window,
                 "max_freq_hz": float(f[keep][-1]),
                 "route": "one-sided band FFT, alias-free decimation"},
            )
    return out  # type: ignore[return-value]


def squared_envelope_spectrum(
    x: Any, fs: float, band: Sequence[float] | None = None, **kwargs: Any,
) -> EnvelopeSpectrum:
    """Squared envelope spectrum; see :func:`envelope_spectrum` (``squared=True``)."""
    return envelope_spectrum(x, fs, band, squared=True, **kwargs)


def envspectrum_matlab(
    x: Any, fs: float, *, method: Literal["hilbert", "demod"] = "hilbert",
    band: Sequence[float] | None = None, filter_order: int = 50,
) -> EnvelopeSpectrum:
    """Plain envelope spectrum the way MATLAB's ``envspectrum`` defines it.

    * Band default ``[fs/4, 3 fs/8]``, FIR band-pass (``'hilbert'``) or low-pass (``'demod'``)
      of order ``filter_order`` (50), Hamming window design (``fir1``-like, ``scipy firwin``).
    * ``'hilbert'``: band-pass, envelope = ``|hilbert(x_bp)|``.
    * ``'demod'``: multiply by ``exp(-j 2 pi fc t)`` (fc the band centre), low-pass at half the
      band width, envelope = ``2 |.|``.
    * Spectrum: one-sided amplitude of the mean-removed envelope, rectangular window
      (``2 |FFT| / N``), so an AM signal ``A (1 + m cos) cos`` gives the line ``A m``.

    Filtering is zero-phase (``filtfilt``), so the passband gain is the squared FIR response;
    in the passband it is 1 to within the FIR ripple. Numbers agree with MATLAB to the
    precision of the filter design; this is a definition-level compatibility mode.
    """
    x = _as_1d(x)
    if method not in ("hilbert", "demod"):
        raise ParameterError(f"method must be 'hilbert' or 'demod', got {method!r}")
    lo, hi = check_band((fs / 4, 3 * fs / 8) if band is None else band, fs)
    if lo <= 0:
        raise ParameterError("MATLAB-compatible envspectrum needs a band with a positive low edge")
    order = int(filter_order)
    if order < 2 or order % 2:
        raise ParameterError(f"filter_order must be an even integer >= 2, got {filter_order}")
    padlen = min(3 * (order + 1), x.size - 1)
    if method == "hilbert":
        b = ssig.firwin(order + 1, [lo, hi], pass_zero=False, fs=fs)
        xb = ssig.filtfilt(b, [1.0], x - x.mean(), padlen=padlen)
        env = np.abs(ssig.hilbert(xb))
    else:
        fc = 0.5 * (lo + hi)
        t = np.arange(x.size) / fs
        b = ssig.firwin(order + 1, 0.5 * (hi - lo), fs=fs)
        xd = (x - x.mean()) * np.exp(-2j * np.pi * fc * t)
        env = 2.0 * np.abs(ssig.filtfilt(b, [1.0], xd, padlen=padlen))
    f, a, enbw = amplitude_spectrum(env, fs, window=None)
    return EnvelopeSpectrum(
        f, a, (lo, hi), "plain", f"matlab-{method}", fs, enbw, env,
        {"band_hz": [lo, hi], "method": method, "filter_order": order, "window": None,
         "filter": "firwin (Hamming) + filtfilt"},
    )


@dataclass(frozen=True)
class BandMetric:
    """Metrics of one fault band of an envelope spectrum (cf. MATLAB ``faultBandMetrics``).

    ``band_power`` is the mean-square content of the band, ``sum(amp^2 / 2) / enbw`` (units of
    the spectrum squared); ``floor`` is the median amplitude of the surrounding window (the
    band itself excluded); ``prominence_db = 20 log10(peak / floor)``, which equals
    ``10 log10`` of the power ratio used by the statistical tests in :mod:`bearingdx.faults`.
    """

    label: str
    fault: str
    harmonic: int
    sideband: int
    center_hz: float
    low_hz: float
    high_hz: float
    peak_amplitude: float
    peak_frequency_hz: float
    band_power: float
    floor: float
    prominence_db: float

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def local_floor(
    amp: np.ndarray, lo_idx: int, hi_idx: int, half_width_bins: int,
) -> float:
    """Median of ``amp`` over ``half_width_bins`` on either side of ``[lo_idx, hi_idx]``."""
    return _median_beside(np.asarray(amp, dtype=np.float64), int(lo_idx), int(hi_idx),
                          int(half_width_bins))


@njit(cache=True, nogil=True)
def _median_beside(amp: np.ndarray, lo_idx: int, hi_idx: int, half_width_bins: int) -> float:
    """:func:`local_floor` compiled: the fault search calls it thousands of times per record.
    The slices follow numpy's rules (clipped to the array; bin 0 never counts) and the median
    is np.median's (mean of the two middle values for an even count)."""
    a = max(lo_idx - half_width_bins, 1)
    b = min(hi_idx + half_width_bins + 1, amp.size)
    e1 = min(lo_idx, amp.size)
    s2 = hi_idx + 1
    n1 = max(e1 - a, 0)
    n2 = max(b - s2, 0)
    n = n1 + n2
    if n == 0:
        return np.nan
    sel = np.empty(n)
    sel[:n1] = amp[a:a + n1]
    sel[n1:] = amp[s2:s2 + n2]
    k = n // 2
    part = np.partition(sel, k)  # part[:k] <= part[k]: its largest is the (k-1)-th value
    return part[k] if n % 2 else (part[:k].max() + part[k]) / 2


def band_metrics(
    spectrum: EnvelopeSpectrum, bands: Sequence[FaultBand], *,
    floor_half_width_hz: float | None = None,
) -> list[BandMetric]:
    """Peak amplitude and frequency, band power and prominence over the local floor per band.

    Parameters
    ----------
    spectrum : EnvelopeSpectrum
    bands : sequence of FaultBand
        From :func:`bearingdx.kinematics.fault_bands` (Hz domain).
    floor_half_width_hz : float, optional
        Width of the floor window on each side of a band, Hz; ``max(5 x band width, 40 bins)``
        when None.

    Bands outside the spectrum give NaN metrics.
    """
    f, amp = spectrum.freq, spectrum.amplitude
    df = spectrum.resolution
    out = []
    for b in bands:
        i0 = int(np.ceil(b.low / df - 1e-9))
        i1 = int(np.floor(b.high / df + 1e-9))
        if i0 < 1 or i1 >= f.size or i1 < i0:
            nan = float("nan")
            out.append(BandMetric(b.label, b.fault, b.harmonic, b.sideband, b.center, b.low,
                                  b.high, nan, nan, nan, nan, nan))
            continue
        seg = amp[i0:i1 + 1]
        j = int(np.argmax(seg))
        peak = float(seg[j])
        if floor_half_width_hz is None:
            hw = max(5 * (i1 - i0 + 1), 40)
        else:
            hw = max(int(round(floor_half_width_hz / df)), 1)
        flo = local_floor(amp, i0, i1, hw)
        prom = 20 * np.log10(peak / flo) if flo > 0 and peak > 0 else float("nan")
        out.append(BandMetric(
            b.label, b.fault, b.harmonic, b.sideband, b.center, b.low, b.high, peak,
            float(f[i0 + j]), float(np.sum(seg**2) / 2 / spectrum.enbw), flo, float(prom),
        ))
    return out


def fault_band_metrics(
    spectrum: EnvelopeSpectrum, freqs: Any, *,
    faults: tuple[str, ...] = ("ftf", "bpfo", "bpfi", "2bsf"), n_harmonics: int = 3,
    n_sidebands: int = 1, slip: float = 0.02, width: float | None = None,
) -> list[BandMetric]:
    """:func:`band_metrics` over :func:`bearingdx.kinematics.fault_bands` - FTF, BPFO, BPFI
    with shaft-rate sidebands and 2 x BSF with FTF sidebands, ``n_harmonics`` harmonics each,
    bands widened by ``slip`` (MATLAB ``bearingFaultBands`` + ``faultBandMetrics`` style)."""
    from .kinematics import fault_bands

    bands = fault_bands(freqs, faults, n_harmonics=n_harmonics, n_sidebands=n_sidebands,
                        width=width, slip=slip)
    return band_metrics(spectrum, bands)
