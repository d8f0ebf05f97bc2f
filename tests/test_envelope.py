"""Envelope spectra against closed-form results for AM signals and the noise statistics."""

from __future__ import annotations

import numpy as np
import pytest

from bearingdx.envelope import (
    band_analytic,
    band_metrics,
    envelope_spectra,
    envelope_spectrum,
    envspectrum_matlab,
    local_floor,
    squared_envelope_spectrum,
)
from bearingdx.errors import ParameterError
from bearingdx.kinematics import FaultBand

FS = 10_000.0
N = 20_000  # 2 s -> 0.5 Hz bins


def am(A=2.0, m=0.5, fm=37.0, fc=3000.0, n=N, fs=FS):
    t = np.arange(n) / fs
    return A * (1 + m * np.cos(2 * np.pi * fm * t)) * np.cos(2 * np.pi * fc * t)


def line(es, f):
    return es.amplitude[int(round(f / es.resolution))]


def test_plain_envelope_line_equals_modulation_amplitude():
    # envelope A (1 + m cos) -> line A m at fm
    es = envelope_spectrum(am(), FS, (2500, 3500), squared=False)
    assert line(es, 37.0) == pytest.approx(2.0 * 0.5, rel=1e-6)
    assert es.kind == "plain"


def test_squared_envelope_lines_closed_form():
    # |z|^2 = A^2 (1 + 2 m cos + m^2 cos^2) -> 2 A^2 m at fm, A^2 m^2 / 2 at 2 fm
    A, m = 2.0, 0.5
    es = squared_envelope_spectrum(am(A, m), FS, (2500, 3500))
    assert line(es, 37.0) == pytest.approx(2 * A * A * m, rel=1e-6)
    assert line(es, 74.0) == pytest.approx(A * A * m * m / 2, rel=1e-6)
    assert es.kind == "squared" and es.params["window"] == "hann"


def test_squared_envelope_is_alias_free_near_band_width():
    # two tones 980 Hz apart in a 1000 Hz band: |z|^2 has a line at 980 Hz of 2 A1 A2 and
    # nothing at its alias
    t = np.arange(N) / FS
    x = 1.0 * np.cos(2 * np.pi * 1010 * t) + 0.5 * np.cos(2 * np.pi * 1990 * t)
    es = squared_envelope_spectrum(x, FS, (1000, 2000))
    assert line(es, 980.0) == pytest.approx(2 * 1.0 * 0.5, rel=1e-6)
    others = np.delete(es.amplitude, np.r_[0:3, int(980 / es.resolution) + np.arange(-2, 3)])
    assert others.max() < 1e-9


def test_band_analytic_rate_and_duration():
    z, fs_z = band_analytic(am(), FS, (2500, 3500))
    assert len(z) / fs_z == pytest.approx(N / FS)
    assert fs_z >= 2 * 1000  # at least twice the band width
    assert np.abs(z).mean() == pytest.approx(2.0, rel=1e-3)  # mean envelope = A


def test_ses_of_gaussian_noise_is_chi_square_2():
    # the basis of the detection threshold: P / local median(P) exceeds t with probability
    # 2^-t. (The SES of band-limited noise has a triangular mean, B - alpha, hence a local
    # median over 10 Hz, as the detector uses.)
    from scipy.ndimage import median_filter

    rng = np.random.default_rng(0)
    x = rng.standard_normal(400_000)
    es = squared_envelope_spectrum(x, FS, (1000, 3000), window=None)
    p = es.amplitude**2
    r = (p / median_filter(p, size=401))[800:20_000]  # 20-500 Hz
    n = r.size
    for t in (2.0, 4.0, 6.0):
        expected = 2.0**-t
        observed = np.mean(r > t)
        assert abs(observed - expected) < 5 * np.sqrt(expected * (1 - expected) / n)


def test_matlab_envspectrum_defaults_and_am_line():
    x = am(A=1.5, m=0.4, fm=25.0, fc=0.3 * FS)  # carrier inside [fs/4, 3 fs/8]
    for method in ("hilbert", "demod"):
        es = envspectrum_matlab(x, FS, method=method)
        assert es.band == (FS / 4, 3 * FS / 8)
        assert es.params["filter_order"] == 50
        # line amplitude A m (FIR passband gain within 1 %)
        assert line(es, 25.0) == pytest.approx(1.5 * 0.4, rel=0.01)
        assert es.kind == "plain" and es.method == f"matlab-{method}"


def test_band_metrics_peak_power_prominence():
    rng = np.random.default_rng(1)
    t = np.arange(N) / FS
    f0, a0 = 107.5, 0.8
    carrier = np.cos(2 * np.pi * 3000 * t)
    x = (1 + a0 * np.cos(2 * np.pi * f0 * t)) * carrier + 0.05 * rng.standard_normal(N)
    es = envelope_spectrum(x, FS, (2500, 3500), squared=False)
    band = FaultBand("1xBPFO", "bpfo", 1, 0, f0, f0 - 3, f0 + 3)
    (bm,) = band_metrics(es, [band])
    assert bm.peak_frequency_hz == pytest.approx(f0, abs=es.resolution)
    assert bm.peak_amplitude == pytest.approx(a0, rel=0.02)
    # Hann-windowed line: sum of bin powers / ENBW = a^2 / 2
    assert bm.band_power == pytest.approx(a0**2 / 2, rel=0.03)
    assert bm.prominence_db > 30
    far = FaultBand("far", "bpfo", 1, 0, 1e6, 1e6 - 1, 1e6 + 1)
    assert np.isnan(band_metrics(es, [far])[0].peak_amplitude)


def test_envelope_errors():
    with pytest.raises(ParameterError, match="band"):
        envelope_spectrum(am(), FS, (4000, 6000))
    with pytest.raises(ParameterError, match="band"):
        envelope_spectrum(am(), FS, (3000, 2000))
    with pytest.raises(ParameterError, match="NaN"):
        envelope_spectrum(np.full(100, np.nan), FS)
    with pytest.raises(ParameterError, match="method"):
        envspectrum_matlab(am(), FS, method="fft")


def test_fault_band_metrics_ball_with_cage_sidebands():
    # squared envelope with lines at 2xBSF and 2xBSF +- FTF (cage modulation): the bands of
    # kinematics.fault_bands pick them up, and the FTF band itself stays at the floor
    from bearingdx.bearings import get_bearing
    from bearingdx.envelope import fault_band_metrics
    from bearingdx.kinematics import fault_frequencies

    ff = fault_frequencies(get_bearing("cwru-de-6205"), 1797)
    rng = np.random.default_rng(2)
    t = np.arange(N) / FS
    env = (1 + 0.5 * np.cos(2 * np.pi * ff.two_bsf * t)
           * (1 + 0.6 * np.cos(2 * np.pi * ff.ftf * t)))
    x = env * np.cos(2 * np.pi * 3000 * t) + 0.02 * rng.standard_normal(N)
    es = envelope_spectrum(x, FS, (2500, 3500), squared=False)
    ms = {m.label: m for m in fault_band_metrics(es, ff, n_harmonics=1, n_sidebands=1)}
    assert {"1x2BSF", "1x2BSF-1xFTF", "1x2BSF+1xFTF", "1xFTF", "1xBPFO", "1xBPFI"} <= set(ms)

    def hann_gain(f):  # scalloping of a line between bins: sinc(d) / (1 - d^2), d in bins
        d = abs(f / es.resolution - round(f / es.resolution))
        return np.sinc(d) / (1 - d * d)

    assert ms["1x2BSF"].peak_amplitude == pytest.approx(0.5 * hann_gain(ff.two_bsf), rel=0.01)
    # AM of the 2xBSF line by depth 0.6: sidebands 0.5 x 0.6 / 2 = 0.15
    fl = ff.two_bsf - ff.ftf
    assert ms["1x2BSF-1xFTF"].peak_amplitude == pytest.approx(0.15 * hann_gain(fl), rel=0.02)
    assert ms["1x2BSF+1xFTF"].prominence_db > 20
    assert ms["1xFTF"].prominence_db < 12
    assert ms["1xBPFO"].prominence_db < 12


def test_envelope_spectra_equal_envelope_spectrum_band_by_band():
    # the batched band search must be the single-band route, exactly (same bits)
    fs = 20000.0
    x = am(fs=fs, n=40000) + 0.1 * np.random.default_rng(3).normal(size=40000)
    bands = [(2000.0, 4000.0), (2500.0, 4500.0), (1000.0, 5000.0), (0.0, fs / 2), (3000.0, 3100.0)]
    tops = [300.0, None, 150.0, 500.0, None]
    many = envelope_spectra(x, fs, bands, max_freq=tops, keep_envelope=True)
    for b, top, es in zip(bands, tops, many, strict=True):
        one = envelope_spectrum(x, fs, b, max_freq=top, keep_envelope=True)
        assert np.array_equal(es.freq, one.freq) and np.array_equal(es.amplitude, one.amplitude)
        assert np.array_equal(es.envelope, one.envelope)
        assert es.params == one.params and es.fs_envelope == one.fs_envelope
    with pytest.raises(ParameterError, match="max_freq"):
        envelope_spectra(x, fs, bands, max_freq=[1.0])


def test_local_floor_is_the_median_beside_the_window():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        n = int(rng.integers(1, 200))
        amp = rng.exponential(size=n)
        lo = int(rng.integers(0, n + 3))
        hi = lo + int(rng.integers(0, 10))
        hw = int(rng.integers(0, 60))
        a, b = max(lo - hw, 1), min(hi + hw + 1, n)
        sel = np.concatenate((amp[a:lo], amp[hi + 1:b]))
        want = float(np.median(sel)) if sel.size else np.nan
        assert local_floor(amp, lo, hi, hw) == pytest.approx(want, rel=0, abs=0, nan_ok=True)
