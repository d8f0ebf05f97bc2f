"""A/C detectors against synthetic double impacts with exactly known event times
(bearingdx.detectors.synthetic: step response at t_A, resonance impulse response at t_C,
synthesised 8x oversampled and anti-alias decimated, so the event times are continuous)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _data import CWRU_DIR, requires_cwru

from bearingdx.bearings import get_bearing
from bearingdx.detectors import DetectionContext, Detections, get_detector
from bearingdx.detectors.base import Parameter, resolve_parameters
from bearingdx.detectors.synthetic import double_impact_signal
from bearingdx.errors import ParameterError
from bearingdx.kinematics import fault_frequencies
from bearingdx.sizing import size_detections

BEARING = get_bearing("paper-6205")


def _ctx(rpm, fs, **kw):
    # exit band around the synthetic resonance (0.3 fs), as the kurtogram would give it
    return DetectionContext.create(BEARING, rpm, band_hz=(0.22 * fs, 0.40 * fs), **kw)


def _tol(dt, fs, rel=0.03):
    """Timing tolerance: ``rel`` of the interval or 0.6 sample, whichever is larger (the
    half-height picks of a step and of an impulse envelope differ by ~0.5 sample)."""
    return max(rel * dt, 0.6 / fs)


def _nearest(true, det):
    idx = np.clip(np.searchsorted(true, det), 1, len(true) - 1)
    left, right = true[idx - 1], true[idx]
    return np.where(np.abs(right - det) < np.abs(left - det), right, left)


def _model_record(length, rpm, fs, depth, snr, seed, slip=0.0, end_speed=None):
    """A 1 s record of our model (outer-race spall ``length`` m, ``depth`` m, 500 N) at
    ``rpm``, ``fs`` Hz and ``snr`` dB; ``end_speed`` (e.g. 0.995) ramps the speed to that
    fraction of ``rpm`` over the record. Returns the simulation (signal and events)."""
    import warnings

    from bearingdx.defects import OuterRaceSpall
    from bearingdx.simulate import OperatingPoint, simulate

    profile = None if end_speed is None else ((0.0, 1.0), (rpm, rpm * end_speed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(BEARING, OperatingPoint(rpm, 500.0, slip=slip, rpm_profile=profile),
                        OuterRaceSpall(length, depth), fs=fs, duration=1.0, seed=seed,
                        snr_db=snr)


def _perturbed_model_record(kind, length, rpm, fs, depth, snr, seed, slip=0.0):
    """:func:`_model_record` with the effect ``kind`` it lacks added
    (:func:`~bearingdx.detectors.synthetic.perturb`). Returns (record, simulation)."""
    from bearingdx.detectors.synthetic import perturb

    sim = _model_record(length, rpm, fs, depth, snr, seed, slip=slip)
    return perturb(sim.signal.channel(0), fs, kind, shaft_hz=rpm / 60.0, seed=seed), sim


CASES = [  # fs, rpm, dt (s), snr dB
    (48000, 1000, 0.5e-3, 20),
    (48000, 1000, 0.5e-3, 0),
    (51200, 600, 2.0e-3, 5),
    (20000, 600, 1.5e-3, 0),
    (25600, 1500, 0.6e-3, 10),
    (48000, 1800, 0.25e-3, 10),
]


@pytest.mark.parametrize("fs,rpm,dt,snr", CASES)
def test_robust_interval_against_known_times(fs, rpm, dt, snr):
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, dt, snr_db=snr, seed=3, jitter=0.005)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    assert det.n_passes >= 0.8 * s.t_exit.size
    assert det.dt_best == pytest.approx(dt, abs=_tol(dt, fs))
    assert det.dt_median == pytest.approx(dt, abs=_tol(dt, fs, 0.05))
    # exit instants: within one sample of the truth (sub-sample picking), tight spread
    err = (det.t_exit - _nearest(s.t_exit, det.t_exit)) * fs
    assert abs(np.median(err)) < 1.0
    assert np.std(err) < (1.5 if snr <= 5 else 0.5)


def test_onset_lead_of_a_band_limited_envelope():
    # an ideal (untapered) band's analytic impulse response has the envelope |sinc(B t)|: its
    # half-height precedes the impulse by x0 / B with sinc(x0) = 1/2, its 0.3-height by the
    # root of sinc(x) = 0.3 - references independent of the band filter's code
    from scipy.optimize import brentq

    from bearingdx.detectors._dsp import analytic_band, onset_lead, rising_crossing

    for thr in (0.5, 0.3):
        x0 = brentq(lambda v, t=thr: np.sinc(v) - t, 1e-6, 1.0)
        for band in ((700.0, 3200.0), (1250.0, 12160.0)):
            b = band[1] - band[0]
            assert onset_lead(band, thr, taper=0.0) == pytest.approx(x0 / b, rel=0.01)
            # the tapered filter the detectors use leads by a little less
            assert 0.9 * x0 / b < onset_lead(band, thr) < x0 / b
    # the other end of the range: a sustained event (a tone switched on at t0) is read at t0
    fs, t0 = 48000.0, 0.25
    t = np.arange(int(0.5 * fs)) / fs
    tone = np.where(t >= t0, np.sin(2 * np.pi * 2000.0 * t), 0.0)
    env = np.abs(analytic_band(tone, fs, 700.0, 3200.0))
    i_top = int(0.3 * fs)
    i_half = rising_crossing(env, 0.5 * env[i_top], int(0.2 * fs), i_top)
    assert i_half / fs == pytest.approx(t0, abs=2.0 / fs)


def test_robust_reports_the_band_limit_ambiguity_of_its_onsets():
    # both onsets are half heights in their bands; the interval's systematic uncertainty is
    # the two leads, each uniform over [-lead, 0], combined; sizing carries it as "onset"
    from bearingdx.detectors._dsp import onset_lead

    fs, rpm, dt = 48000, 1000, 0.5e-3
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, dt, snr_db=10, seed=3, jitter=0.005)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    p = det.parameters
    lead_e, lead_c = onset_lead(p["entry_band"]), onset_lead(p["exit_timing_band"])
    assert det.dt_systematic == pytest.approx(math.hypot(lead_e, lead_c) / math.sqrt(12))
    assert det.to_dict()["dt_systematic_s"] == det.dt_systematic
    size = size_detections(det, bearing=BEARING, fs=fs, rpm=rpm, depth=1.25e-3)
    assert size.components["onset"] > 0


@pytest.mark.parametrize("perturb", [
    {"second_resonance_hz": 6000.0},
    {"drift": 0.005},
    {"drift": -0.005},
    {"shaft_hz": 1000 / 60, "shaft_amp": 1.0},
    {"impulsive_rate": 5.0},
])
def test_robust_with_perturbations(perturb):
    fs, rpm, dt = 48000, 1000, 0.5e-3
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, dt, snr_db=10, seed=4, jitter=0.005,
                             **perturb)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    assert det.dt_best == pytest.approx(dt, abs=_tol(dt, fs))


def test_robust_per_pass_spread_tracks_true_jitter():
    fs, rpm, dt = 48000, 1000, 1.0e-3
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 3.0, ctx.fault_period, dt, snr_db=30, seed=5, dt_jitter=0.02)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    true_sd = np.std(s.dt, ddof=1)
    assert det.dt_std == pytest.approx(true_sd, rel=0.35)
    assert det.dt_median == pytest.approx(np.median(s.dt), rel=0.02)


def test_robust_auto_band():
    fs, rpm, dt = 48000, 1200, 0.6e-3
    ctx = DetectionContext.create(BEARING, rpm)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, dt, snr_db=15, seed=6)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    assert any("kurtosis" in w for w in det.warnings)
    assert det.dt_best == pytest.approx(dt, rel=0.05)


def test_aligned_windows_interpolate_the_envelope_linearly():
    from bearingdx.detectors.robust import aligned_windows

    fs = 1000.0
    rng = np.random.default_rng(2)
    env = rng.random(5000)
    t_ref = np.array([0.004, 1.2345, 2.5, np.nan, 4.9985, 3.00001])
    tau = np.arange(-0.003, 0.002, 1 / (4 * fs))
    win, ok = aligned_windows(env, fs, t_ref, tau)
    # the NaN pass and the one whose window runs off the record's end are left out
    assert list(ok) == [0, 1, 2, 5]
    for row, i in zip(win, ok, strict=True):
        ref = np.interp((t_ref[i] + tau) * fs, np.arange(env.size), env)
        assert np.allclose(row, ref, rtol=0, atol=1e-12)


def test_band_record_rows_are_the_single_band_analytic_signals():
    """The detector transforms the record once and takes all its bands from that spectrum:
    each row must be the single-band analytic signal (same bits), and a tone must come out
    at its amplitude in its band and vanish outside."""
    from bearingdx.detectors._dsp import BandRecord, analytic_band

    fs, n = 20000.0, 30011
    t = np.arange(n) / fs
    x = 0.7 * np.cos(2 * np.pi * 3000.0 * t + 0.3)
    x += 0.01 * np.random.default_rng(4).standard_normal(n)
    bands = [(2000.0, 4000.0), (6000.0, 8000.0), (0.0, fs / 2), (2900.0, 9990.0)]
    rows = BandRecord.of(x, fs).analytic(bands)
    for b, z in zip(bands, rows, strict=True):
        assert np.array_equal(z, analytic_band(x, fs, *b))
    mid = slice(n // 4, 3 * n // 4)
    assert np.median(np.abs(rows[0][mid])) == pytest.approx(0.7, rel=0.02)
    assert np.median(np.abs(rows[1][mid])) < 0.01


def test_template_shifts_by_fft_equal_the_per_lag_products():
    """Beyond 16 lags the cross-correlation is taken by FFT; it must give the shifts and
    qualities of the direct mean-removed products at every lag."""
    from bearingdx.detectors.robust import template_shifts

    rng = np.random.default_rng(6)
    m, nl, step = 400, 40, 0.5
    template = np.exp(-0.5 * ((np.arange(m) - 200) / 12.0) ** 2)
    true = rng.uniform(-30, 30, 25)
    win = np.array([np.interp(np.arange(m) - d, np.arange(m), template) for d in true])
    win += 0.05 * rng.random(win.shape)
    tpl = template[nl:m - nl] - template[nl:m - nl].mean()
    c = np.array([[(w[nl + g:m - nl + g] - w[nl + g:m - nl + g].mean()) @ tpl
                   for g in range(-nl, nl + 1)] for w in win])
    k = np.clip(np.argmax(c, axis=1), 1, 2 * nl - 1)
    r = np.arange(win.shape[0])
    a, b, cc = c[r, k - 1], c[r, k], c[r, k + 1]
    want = (k - nl + 0.5 * (a - cc) / (a - 2 * b + cc)) * step
    shift, quality = template_shifts(win, template, step, nl * step)
    assert np.allclose(shift, want, rtol=0, atol=1e-9)
    assert np.allclose(shift, true * step, atol=0.5 * step)  # and they find the true shifts
    assert np.all(quality > 0.9)


def test_passes_aligned_on_another_burst_are_realigned():
    """Exits read on a later burst of their own pass (the exit band holds the entry's, the
    impact's and a ringing lobe's bursts) are moved onto the burst the other passes show;
    well aligned passes are left to the fine alignment."""
    from bearingdx.detectors.robust import _realign_lobes

    fs, period = 20000.0, 0.01
    t_true = 0.02 + period * np.arange(60)
    t = np.arange(int(0.64 * fs)) / fs
    env = np.zeros_like(t)
    for tc in t_true:  # entry 0.6 ms before the impact, a ringing lobe 1.35 ms after it
        for dt_b, a in ((-0.6e-3, 1.0), (0.0, 0.5), (1.35e-3, 0.8)):
            env += a * np.exp(-0.5 * ((t - tc - dt_b) / 0.12e-3) ** 2)
    env += 0.02 * np.random.default_rng(5).random(t.size)
    late = np.zeros(t_true.size, dtype=bool)
    late[::3] = True
    t_read = t_true + np.where(late, 1.35e-3, 0.0) + 0.4 / fs
    out, n_moved = _realign_lobes(env, fs, t_read, period, 0.4 * period, 0.15 * period,
                                  4000.0)
    assert n_moved == late.sum()
    assert np.all(np.abs(out - t_true - 0.4 / fs) < 1.0 / fs)
    assert np.array_equal(out[~late], t_read[~late])


def test_kurtosis_band_search_matches_full_rate_kurtosis():
    """The band search decimates each band; its kurtosis must equal the one of the full-rate
    band signal (brute force: masked FFT, inverse at the record's own rate)."""
    from bearingdx.detectors._dsp import _split_bands, kurtosis_band

    fs, n = 20000, 30011  # a prime length: no fast-length padding anywhere
    rng = np.random.default_rng(3)
    x = rng.standard_normal(n)
    x[::157] += 12.0 * rng.standard_normal(x[::157].size)  # impulses, to spread the kurtoses
    X = np.fft.fft(x)
    f = np.fft.fftfreq(n, 1 / fs)
    brute = {}
    for lo, hi in _split_bands(fs / 2, 500.0, 3):
        e = np.abs(np.fft.ifft(np.where((f >= lo) & (f <= hi), 2 * X, 0))) ** 2
        brute[(lo, hi)] = np.mean(e**2) / np.mean(e) ** 2 - 2.0
    assert len(set(np.round(list(brute.values()), 3))) > 10  # the bands really differ
    assert kurtosis_band(x, fs, 500.0, 3) == max(brute, key=brute.get)


def test_robust_single_impact_is_not_a_double_impact():
    fs, rpm = 48000, 1000
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, 0.5e-3, snr_db=20, seed=7,
                             entry_amp=0.0)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    # no entry: either no interval at all or one well under three samples
    assert not (det.dt_best >= 3 / fs)


def test_robust_needs_impulses():
    fs = 20000
    ctx = _ctx(1000, fs)
    x = np.random.default_rng(0).standard_normal(fs)
    with pytest.raises(ParameterError, match="exit impulses"):
        get_detector("robust").detect(x, fs, ctx)


def test_paper_detector_reads_one_period_to_the_sample():
    fs, rpm, dt = 48000, 1000, 1.5e-3
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 1.0, ctx.fault_period, dt, snr_db=30, seed=8)
    det = get_detector("paper").detect(s.signal, fs, ctx)
    assert det.n_passes == 1
    assert det.dt[0] * fs == pytest.approx(dt * fs, abs=2.5)
    # whole samples, as read from a plot
    assert (det.t_exit[0] * fs) == pytest.approx(round(det.t_exit[0] * fs))


def test_autocorr_detector():
    fs, rpm, dt = 48000, 1000, 1.0e-3
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 3.0, ctx.fault_period, dt, snr_db=15, seed=9)
    det = get_detector("dt-autocorr").detect(s.signal, fs, ctx)
    assert det.dt_best == pytest.approx(dt, rel=0.05)
    assert det.dt_standard_error < 0.05 * dt


def test_manual_picks_pass_through():
    fs = 10000
    ctx = _ctx(1000, fs)
    x = np.zeros(fs)
    det = get_detector("manual", t_entry=[0.1, 0.2], t_exit=[0.1005, 0.2006]).detect(x, fs, ctx)
    assert isinstance(det, Detections)
    assert det.dt == pytest.approx([0.0005, 0.0006])
    assert det.dt_median == pytest.approx(0.00055)
    with pytest.raises(ParameterError, match="as many"):
        get_detector("manual", t_entry=[0.1], t_exit=[]).detect(x, fs, ctx)
    with pytest.raises(ParameterError, match="after"):
        get_detector("manual", t_entry=[0.2], t_exit=[0.1]).detect(x, fs, ctx)


def test_parameters_are_typed_and_bounded():
    spec = (Parameter("a", "float", 1.0, "Hz", minimum=0.0), Parameter("b", "floats", None),
            Parameter("c", "str", "x", choices=("x", "y")), Parameter("d", "bool", False))
    out = resolve_parameters(spec, {"a": "2.5", "b": "1, 2", "d": "yes"})
    assert out == {"a": 2.5, "b": (1.0, 2.0), "c": "x", "d": True}
    with pytest.raises(ParameterError, match=">= 0"):
        resolve_parameters(spec, {"a": -1})
    with pytest.raises(ParameterError, match="one of"):
        resolve_parameters(spec, {"c": "z"})
    with pytest.raises(ParameterError, match="unknown detector parameter"):
        resolve_parameters(spec, {"zz": 1})
    with pytest.raises(ParameterError):
        get_detector("robust", threshold=2.0)


def test_detections_statistics():
    d = Detections("x", [0.0, 1.0, 2.0, math.nan], [0.001, 1.0012, 2.0011, 3.0], [1, 1, 1, 0])
    assert d.n_passes == 3
    assert d.dt_median == pytest.approx(0.0011)
    assert d.dt_std == pytest.approx(np.std([0.001, 0.0012, 0.0011], ddof=1))
    assert d.to_dict()["n_passes"] == 3


def _precursor_signal(fs, rpm, lead, seed=5):
    """Ball passes with *no* entry step: each exit impulse (resonance at 0.30 fs) is preceded
    ``lead`` s earlier by a broadband impulse that rings a higher mode (0.36 fs) harder than
    the exit does - like the burst before the exits of CWRU record 234."""
    ctx = _ctx(rpm, fs)
    kw = dict(snr_db=None, seed=seed, jitter=0.005, entry_amp=0.0, exit_lf_share=0.0)
    main = double_impact_signal(fs, 2.0, ctx.fault_period, lead, **kw)
    pre = double_impact_signal(fs, 2.0, ctx.fault_period, lead, f_exit=0.36 * fs,
                               exit_amp=0.8, **kw)
    n = int(round(lead * fs))
    y = main.signal + np.roll(pre.signal, -n)
    y = y + np.random.default_rng(seed).standard_normal(y.size) * 0.1 * np.std(y)
    return ctx, y


def test_robust_rejects_an_impulse_before_the_exit_as_entry():
    # independent reference: the record holds no de-stressing step at all, so any interval
    # would be invented; the burst is an impulse (stronger than the exit above the exit
    # resonance), which a step followed by an impulse cannot be
    fs, rpm = 48000, 1000
    ctx, y = _precursor_signal(fs, rpm, 1.2e-3)
    det = get_detector("robust").detect(y, fs, ctx)
    assert math.isnan(det.dt_best) and det.n_passes == 0
    assert det.extra["entry_resolved"] is False
    assert det.extra["impulse_ratio"] >= 1.0
    assert "not the de-stressing step" in det.extra["entry_rejected_reason"]
    assert any("impulse" in w for w in det.warnings)


def test_robust_entry_checks_pass_on_real_steps():
    # the same record with a real step entry and ordinary exits: the step is far weaker than
    # the impulse above the resonance and stands out in both halves of the passes
    fs, rpm, dt = 48000, 1000, 0.8e-3
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, dt, snr_db=0, seed=6, jitter=0.005)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    assert det.extra["entry_resolved"] is True
    assert det.extra["impulse_ratio"] < 0.5
    assert min(det.extra["split_half_entry_sigma"]) >= 3.0
    assert det.dt_best == pytest.approx(dt, abs=_tol(dt, fs))


def test_robust_pure_noise_gives_no_entry():
    # exit impulses only, no entry step, white noise: no significant entry may be reported
    fs, rpm = 48000, 1000
    ctx = _ctx(rpm, fs)
    s = double_impact_signal(fs, 2.0, ctx.fault_period, 1.0e-3, snr_db=10, seed=7,
                             jitter=0.005, entry_amp=0.0, exit_lf_share=0.0)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    # at most the exit's own rising edge seen in the wider entry band (< 1 sample), which
    # sizing reports as below resolution: never a length
    assert math.isnan(det.dt_best) or det.dt_best < 1.0 / fs
    size = size_detections(det, bearing=BEARING, fs=fs, rpm=rpm)
    assert size.resolvable is False and size.length is None


@requires_cwru
@pytest.mark.cwru
def test_cwru_234_burst_before_the_exit_is_not_an_entry():
    # 0.53 mm notch at 12 kHz: its bridged interval (~0.14 ms, < 2 samples) cannot be
    # resolved (physics notes section 2); the repeatable burst ~1.2 ms before the exit
    # impulses must not become an invented ~4 mm spall
    from bearingdx.io import read_signal

    sig = read_signal(CWRU_DIR / "234.mat")
    b = get_bearing("cwru-de-6205")
    det = get_detector("robust").detect(sig.channel(0), sig.fs,
                                        DetectionContext.create(b, sig.rpm))
    assert math.isnan(det.dt_best)
    assert det.extra["impulse_ratio"] >= 1.0
    size = size_detections(det, bearing=b, fs=sig.fs, rpm=sig.rpm)
    assert size.resolvable is False and size.length is None
    # the bound is the length of the shortest interval the detector resolves here, its entry
    # band's 1.5/B plus onset lead (longer than three samples); no load, no depth given:
    # the bridged regime's mid-spall exit, L = 2 r_0 sin(omega_c dt)
    lo, hi = det.parameters["entry_band"]
    assert 3 / 12000 < 1.5 / (hi - lo) <= det.dt_resolution <= 2.1 / (hi - lo)
    w = 2 * math.pi * fault_frequencies(b, sig.rpm).ftf
    assert size.min_resolvable == pytest.approx(
        2 * b.outer_race_radius * math.sin(w * det.dt_resolution), rel=0.01)


def _two_mode_record(fs, dt, entry_amp, f_exit):
    """A 2 s, 10 dB, 1000 rpm double-impact record whose entry rings a 4 kHz mode inside the
    (2-6 kHz) exit band and whose exit rings ``f_exit`` (Hz), with its context."""
    ctx = DetectionContext.create(BEARING, 1000, band_hz=(2000.0, 6000.0))
    s = double_impact_signal(fs, 2.0, ctx.fault_period, dt, snr_db=10, seed=1, jitter=0.005,
                             f_entry=4000.0, entry_amp=entry_amp, f_exit=f_exit, exit_amp=1.0,
                             exit_lf_share=0.3)
    return ctx, s


def test_robust_times_the_impact_not_the_unloading_hump():
    # the unloading rings a 4 kHz mode inside the exit band harder than the impact does
    # (as in the model when its 15 kHz resonance is weak or out of band); the impact rings a
    # 15 kHz mode above the exit band. Truth: t_C - t_A = 0.6 ms by construction. Aligning on
    # the exit band's strongest burst alone times the exit at the unloading (0.13 ms here).
    fs, dt = 48000, 0.6e-3
    ctx, s = _two_mode_record(fs, dt, entry_amp=1.0, f_exit=15000.0)
    det = get_detector("robust").detect(s.signal, fs, ctx)
    assert any("exit impact timed in" in w for w in det.warnings)
    assert det.parameters["exit_timing_band"][0] == pytest.approx(6000.0)
    assert det.dt_best == pytest.approx(dt, rel=0.1)


# --- entry/exit timing on our own dynamic model, against its kinematic ground truth ----------

MODEL_CASES = [  # length m, rpm, fs, snr dB, slip, depth m
    (2.0e-3, 1000.0, 48000.0, 10.0, 0.0, 0.28e-3),
    (3.0e-3, 1500.0, 25600.0, 8.0, 0.01, 1.25e-3),
    (2.5e-3, 900.0, 51200.0, 15.0, 0.005, 0.1e-3),
]


@pytest.mark.parametrize("length,rpm,fs,snr,slip,depth", MODEL_CASES)
def test_robust_entry_exit_times_on_model_records(length, rpm, fs, snr, slip, depth):
    # truth independent of any detector: entry = ball centre at the leading edge
    # (Events.t_entry); exit = re-contact, where the ball reaches the contact-loss exit arc
    # L - sqrt(2 r_b delta - delta^2) (delta = recontact_deflection at the 500 N load), at
    # the pass's own (constant) angular speed between the kinematic entry and exit arcs
    import warnings

    from bearingdx.defects import OuterRaceSpall
    from bearingdx.simulate import OperatingPoint, simulate
    from bearingdx.spall import recontact_deflection

    defect = OuterRaceSpall(length, depth)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(BEARING, OperatingPoint(rpm, 500.0, slip=slip), defect, fs=fs,
                       duration=0.5, seed=2, snr_db=snr)
    ev = sim.events
    arc_rc = defect.exit_arc(BEARING, deflection=recontact_deflection(BEARING, 500.0))
    t_rc = ev.t_entry + (ev.t_exit - ev.t_entry) * arc_rc / defect.exit_arc(BEARING)
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    det = get_detector("robust").detect(sim.signal.channel(0), fs, ctx)
    assert det.extra["entry_resolved"]
    e_c = det.t_exit - _nearest(t_rc, det.t_exit)
    ok = np.isfinite(det.t_entry)
    assert ok.sum() >= 0.5 * len(ev)
    e_a = det.t_entry[ok] - _nearest(ev.t_entry, det.t_entry[ok])
    # a 0.15 ms budget: the onset resolution 1/B of a ~7 kHz wide timing band. Before the
    # exit was timed in wide bands the exit came 0.5-1.2 ms late or 0.15-0.6 ms early here
    assert abs(np.median(e_c)) < 0.15e-3
    assert abs(np.median(e_a)) < 0.15e-3
    dt_true = float(np.median(t_rc - ev.t_entry))
    assert det.dt_best == pytest.approx(dt_true, rel=0.08)


# --- consistency gates of the robust detector --------------------------------------------

def test_halves_gate_follows_the_standard_error_of_the_halves_difference():
    from bearingdx.detectors.robust import halves_gate

    rng = np.random.default_rng(3)
    per_pass = rng.normal(1e-3, 20e-6, 64)  # se of the halves' difference: 2 s / sqrt(n) = 5 us
    se = 2 * np.std(per_pass, ddof=1) / math.sqrt(per_pass.size)
    assert halves_gate(1e-3, (1e-3, 1e-3 + 2 * se), per_pass) == ""   # within 3 se
    # significant, but within 10 % of the interval: not acted on
    assert halves_gate(1e-3, (1e-3, 1.08e-3), per_pass) == ""
    # significant and beyond 10 %: the halves time different events, not measured
    why = halves_gate(1e-3, (1e-3, 1.12e-3), per_pass)
    assert "1.12 ms" in why and "12% of the interval" in why and "not resolved" in why
    assert "not resolved" in halves_gate(1e-3, (1e-3, 1.6e-3), per_pass)
    # beyond 10 % but within 3 se of a noisy record: no evidence of two events
    noisy = rng.normal(1e-3, 0.5e-3, 16)                # se of the difference: 0.25 ms
    assert halves_gate(1e-3, (1e-3, 1.3e-3), noisy) == ""
    # a half without a measurement cannot confirm or contradict
    assert halves_gate(1e-3, (1e-3, math.nan), per_pass) == ""


def test_halves_consensus_overrides_a_full_average_neither_half_shows():
    # the full average and the mean of the odd/even halves are the same estimate from the same
    # passes: with a per-pass scatter s over n passes they differ by ~sqrt(2) s / sqrt(n)
    from bearingdx.detectors.robust import halves_consensus

    rng = np.random.default_rng(5)
    per_pass = rng.normal(2.0e-3, 0.27e-3, 66)
    s = np.std(per_pass, ddof=1)
    se = math.sqrt(2) * s / math.sqrt(per_pass.size)  # ~47 us
    band = (1000.0, 6000.0)  # 1/B = 0.2 ms
    # halves 2.04 and 1.89 ms agree (0.15 ms < 3 x 2 s / sqrt(n) = 0.2 ms); the full average
    # read 2.45 ms, ~10 standard errors and > 10 % away: it locked on another lobe
    m, why = halves_consensus(2.45e-3, (2.04e-3, 1.89e-3), per_pass, band)
    assert m == pytest.approx(1.965e-3) and "locked on another event" in why
    # a full average within 3 standard errors of the halves' mean is the same estimate
    assert halves_consensus(1.965e-3 + 2.5 * se, (2.04e-3, 1.89e-3), per_pass, band)[1] == ""
    # significant but within 10 % of the interval: within the accuracy aimed at, not acted on
    assert halves_consensus(2.12e-3, (2.04e-3, 1.89e-3), per_pass, band)[1] == ""
    # halves that disagree with each other (beyond 3 se and 10 %) are no consensus
    assert halves_consensus(2.45e-3, (2.3e-3, 1.6e-3), per_pass, band)[1] == ""
    # halves the entry band cannot resolve (0.05 ms < 1/B) are no evidence against the full
    # average (they timed the exit's own smear)
    assert halves_consensus(0.7e-3, (0.056e-3, 0.037e-3), per_pass, band)[1] == ""
    # a negative or missing half is not a measurement
    assert halves_consensus(2.45e-3, (2.0e-3, -0.3e-3), per_pass, band)[1] == ""
    assert halves_consensus(2.45e-3, (2.0e-3, math.nan), per_pass, band)[1] == ""


def test_robust_refuses_a_record_whose_halves_time_different_events():
    # every other pass has its entry 0.9 ms earlier (e.g. a lobe of ringing taken for the event
    # on half the passes): odd and even passes give 0.6 and 1.5 ms, 0.9 ms apart, more than
    # half of either interval, so the record's interval is not measured
    fs, rpm = 48000, 1200
    ctx = _ctx(rpm, fs)
    T = ctx.fault_period
    a = double_impact_signal(fs, 1.5, T, 0.6e-3, snr_db=25, seed=1, t0=0.01)
    b = double_impact_signal(fs, 1.5, T, 1.5e-3, snr_db=25, seed=2, t0=0.01)
    t = np.arange(a.signal.size) / fs
    k = np.floor((t - a.t_exit[0] + 0.5 * T) / T).astype(int)  # pass index of each sample
    x = np.where(k % 2 == 0, a.signal, b.signal)
    hits = get_detector("robust").detect(x, fs, ctx)
    h0, h1 = hits.extra["split_half_dt_s"]
    assert sorted([h0, h1]) == [pytest.approx(0.6e-3, abs=0.05e-3),
                                pytest.approx(1.5e-3, abs=0.05e-3)]
    assert math.isnan(hits.dt_best)
    assert "odd and the even passes" in hits.extra["exit_rejected_reason"]
    s = size_detections(hits, bearing=BEARING, fs=fs, rpm=rpm)
    assert not s.resolvable and s.length is None
    # either record alone is measured, and its halves agree
    for rec, dt in ((a, 0.6e-3), (b, 1.5e-3)):
        h = get_detector("robust").detect(rec.signal, fs, ctx)
        assert h.dt_best == pytest.approx(dt, abs=_tol(dt, fs))
        assert not h.extra["exit_rejected_reason"]
        assert abs(h.extra["split_half_dt_s"][0] - h.extra["split_half_dt_s"][1]) < 0.1 * dt


def test_robust_entry_closer_than_the_entry_band_resolves_is_refused():
    # in a 2 kHz wide entry band the envelope smears an impulse over 1/B = 0.5 ms: an entry
    # 0.2 ms before the exit cannot be told from the exit there (its rise is read ~0.34 ms
    # before it); in the default (wide) entry band the same record is measured
    fs, rpm, dt = 48000, 1200, 0.2e-3
    ctx = _ctx(rpm, fs)
    rec = double_impact_signal(fs, 1.0, ctx.fault_period, dt, snr_db=25, seed=4)
    wide = get_detector("robust").detect(rec.signal, fs, ctx)
    assert wide.dt_best == pytest.approx(dt, abs=_tol(dt, fs))
    assert 1 / (wide.parameters["entry_band"][1] - wide.parameters["entry_band"][0]) < dt
    narrow = get_detector("robust", entry_band=(1000.0, 3000.0)).detect(rec.signal, fs, ctx)
    assert math.isnan(narrow.dt_best)
    # (the entry is timed half a rise into its own rise, and a sharp entry reads 0.59/B
    # early: the band resolves 1.5/B + 0.30 ms = 1.05 ms)
    assert "1.5/B + its onset lead = 1.05 ms" in narrow.extra["entry_rejected_reason"]


def test_first_lobe_of_burst_walks_back_over_separate_lobes_only():
    from bearingdx.detectors.robust import first_lobe_of_burst

    t = np.arange(0.0, 3.0, 0.001)

    def bump(c, h, w=0.05):
        return h * np.exp(-0.5 * ((t - c) / w) ** 2)

    main = int(np.argmin(np.abs(t - 2.0)))
    # a lobe at 1.6 (0.7 of the main, a dip to ~0 between) and one before it at 1.0 (0.6):
    # both are earlier lobes of the same burst when the walk may step 0.7 at a time
    amp = bump(1.0, 0.6) + bump(1.6, 0.7) + bump(2.0, 1.0)
    assert t[first_lobe_of_burst(amp, main, 700)] == pytest.approx(1.0, abs=0.002)
    # each step is limited to the span: 1.0 is out of reach from 1.6 with 0.5
    assert t[first_lobe_of_burst(amp, main, 500)] == pytest.approx(1.6, abs=0.002)
    # a lower lobe (below half of the main) is not part of it; a shoulder without a dip
    # is not a separate lobe
    assert first_lobe_of_burst(bump(1.6, 0.4) + bump(2.0, 1.0), main, 500) == main
    assert first_lobe_of_burst(bump(1.9, 0.8, 0.08) + bump(2.0, 1.0, 0.08), main, 500) == main


def test_robust_takes_the_first_lobe_but_a_second_larger_excitation_is_not_sized():
    # the exit resonance is excited again 0.4 ms after the impact, 1.6 x stronger. On the
    # signal's envelope the first lobe is taken as the impact (not dt + 0.4 ms). But the
    # later lobe is a new excitation, not a mode ringing up (the linear-prediction residual
    # shows it as a second, larger innovation), and two excitations after the entry are the
    # trailing-edge kink and the impact as well as the impact and a rebound: which one is
    # the re-contact the record cannot tell, so it is not sized
    fs, rpm, dt, lag = 48000, 1200, 1.5e-3, 0.4e-3
    ctx = _ctx(rpm, fs)
    T = ctx.fault_period
    a = double_impact_signal(fs, 1.5, T, dt, snr_db=None, seed=1, t0=0.01)
    b = double_impact_signal(fs, 1.5, T, dt, snr_db=None, seed=1, t0=0.01 + lag,
                             entry_amp=0.0, exit_amp=1.6)
    x = a.signal + b.signal
    x = x + np.random.default_rng(5).normal(0.0, 0.05 * np.std(x), x.size)
    hits = get_detector("robust").detect(x, fs, ctx)
    assert any("first lobe" in w for w in hits.warnings)
    assert math.isnan(hits.dt_best)
    assert "linear-prediction residual" in hits.extra["exit_rejected_reason"]
    assert "residual rises later" in hits.extra["exit_rejected_reason"]
    # the same record without the second excitation is sized, and the residual agrees
    one = get_detector("robust").detect(a.signal + np.random.default_rng(5).normal(
        0.0, 0.05 * np.std(a.signal), a.signal.size), fs, ctx)
    assert one.dt_best == pytest.approx(dt, abs=_tol(dt, fs))
    assert not one.extra["exit_rejected_reason"]


def test_exit_timed_on_a_later_lobe_is_retimed_from_an_earlier_band_onset():
    # the exit impulse rings a 4.5 kHz mode (slowly decaying: no deep dip follows its first
    # lobe) and, 0.5 ms later, a larger 22 kHz burst. The widest candidate band (3-24.3 kHz)
    # is the best resolved but its largest lobe is the late burst; the 3-12 kHz band, which
    # the burst does not reach, starts at the impact. An impact starts its response in
    # every band at once, so the earlier onset is taken (the interval 1.5 ms, not ~2.0 ms).
    # The late burst is a second excitation, though (its own innovation in the
    # linear-prediction residual), so which one is the re-contact stays open and the
    # interval is not measured
    from bearingdx.detectors.synthetic import _kernel

    fs, rpm, dt = 51200.0, 1200, 1.5e-3
    ctx = DetectionContext.create(BEARING, rpm)
    rec = double_impact_signal(fs, 1.0, ctx.fault_period, dt, snr_db=25, seed=1,
                               f_exit=4500.0, zeta_exit=0.02)
    x = rec.signal.copy()
    t = np.arange(x.size) / fs
    for tc in rec.t_exit:
        i0 = int(math.ceil((tc + 0.5e-3) * fs))
        m = min(int(0.004 * fs), x.size - i0)
        x[i0:i0 + m] += 3.0 * _kernel(t[i0:i0 + m] - (tc + 0.5e-3), 22000.0, 0.03, "impulse")
    hits = get_detector("robust", exit_band=(3000.0, 6000.0)).detect(x, fs, ctx)
    assert hits.parameters["exit_timing_band"][1] > 22000.0
    assert any("another candidate band" in w for w in hits.warnings)
    h0, h1 = hits.extra["split_half_dt_s"]  # the halves are timed in the same window
    assert h0 == pytest.approx(dt, abs=_tol(dt, fs)) and h1 == pytest.approx(dt, abs=_tol(dt, fs))
    assert math.isnan(hits.dt_best)
    assert "linear-prediction residual" in hits.extra["exit_rejected_reason"]
    # without the late burst nothing moves
    clean = get_detector("robust", exit_band=(3000.0, 6000.0)).detect(rec.signal, fs, ctx)
    assert clean.dt_best == pytest.approx(dt, abs=_tol(dt, fs))
    assert not any("moved" in w for w in clean.warnings)


def test_measured_period_counts_passes_from_gaps_so_slip_is_kept():
    """The ball-pass period measured from exit instants must include the slip. Reference: the
    period the exits were generated with. Numbering every pass from the first one with the
    nominal period is off by one from k ~ 1 / (2 slip) on (25 passes at 2 %), which gave a
    period shorter than the slip-free one (seen on model records: -0.7 % .. -1 %)."""
    from bearingdx.detectors.robust import measured_period

    rng = np.random.default_rng(11)
    nominal = 0.0166
    for slip in (0.0, 0.01, 0.02):
        true = nominal / (1 - slip)
        k = np.arange(90)
        t = 0.003 + k * true + rng.normal(0.0, 0.1e-3, k.size)  # 0.1 ms timing jitter
        kept = np.sort(rng.choice(k.size, 45, replace=False))  # half the passes missed
        t_exit = np.full(k.size, np.nan)
        t_exit[kept] = t[kept]
        got = measured_period(t_exit, nominal)
        assert abs(got / true - 1) < 2e-4, (slip, got, true)
        assert got >= nominal * (1 - 2e-4)
    assert math.isnan(measured_period(np.array([0.1, np.nan, 0.2]), nominal))


def test_two_groups_tells_two_events_from_one_noisy_one():
    from bearingdx.detectors.robust import MIXTURE_D, MIXTURE_MIN_PASSES, two_groups

    rng = np.random.default_rng(11)
    # one Gaussian sample: its best split stays below the threshold (Ashman's D of a split
    # normal: two half-normals, D = sqrt(2) 2 sqrt(2/pi) / sqrt(2 (1 - 2/pi)) ~ 2.66)
    d = [two_groups(rng.normal(2e-3, 0.1e-3, 40))[2] for _ in range(200)]
    assert np.median(d) == pytest.approx(2.66, abs=0.35)
    assert max(d) < MIXTURE_D
    # two tight groups 0.8 ms apart (a lobe), sigma 0.05 ms: split exactly there, with
    # D = sqrt(2) 0.8 / sqrt(2 x 0.05^2) = 16
    a, b = rng.normal(1.7e-3, 0.05e-3, 16), rng.normal(2.5e-3, 0.05e-3, 12)
    lo, hi, dd = two_groups(np.concatenate([b, a]))
    assert lo.size == 16 and hi.size == 12 and lo.max() < hi.min()
    assert dd == pytest.approx(16.0, rel=0.25)
    assert MIXTURE_MIN_PASSES <= 28


def test_entry_lobe_mixture_takes_the_first_lobe_when_the_average_took_a_later_one():
    from bearingdx.detectors.robust import entry_lobe_mixture

    rng = np.random.default_rng(12)
    band = (512.0, 2133.0)  # 1/B = 0.62 ms
    early = rng.normal(2.58e-3, 0.08e-3, 12)  # passes that timed the first lobe
    late = rng.normal(1.71e-3, 0.08e-3, 16)  # one beat (0.87 ms) later
    per_pass = np.concatenate([late, early, [math.nan]])
    m, cut, why = entry_lobe_mixture(per_pass, 1.72e-3, band)
    assert m == pytest.approx(np.median(early)) and "two lobes" in why
    assert late.max() < cut < early.min()
    # the average already on the first lobe: nothing to correct
    assert entry_lobe_mixture(per_pass, 2.6e-3, band)[2] == ""
    # groups closer than the entry band's resolution are not two events
    close = np.concatenate([late, late + 0.5e-3])
    assert entry_lobe_mixture(close, 1.72e-3, band)[2] == ""
    # a few passes on another lobe are noise (< 25 %), and one noisy group is no mixture
    few = np.concatenate([rng.normal(1.71e-3, 0.08e-3, 40), early[:5]])
    assert entry_lobe_mixture(few, 1.72e-3, band)[2] == ""
    assert entry_lobe_mixture(rng.normal(2e-3, 0.3e-3, 60), 1.7e-3, band)[2] == ""
    # too few passes to tell
    assert entry_lobe_mixture(np.concatenate([late[:8], early[:6]]), 1.72e-3, band)[2] == ""


def test_robust_refuses_an_interval_from_a_handful_of_the_passes():
    # a 1 s record holds ~71 passes but only 7 show the double impact (elsewhere noise of the
    # same level): too few to check against each other (odd/even halves of 3-4 passes), so
    # the interval is not measured; the same impacts in every pass are
    from bearingdx.detectors.robust import SPARSE_PASSES

    fs, rpm, dt = 48000, 1200, 1.0e-3
    ctx = _ctx(rpm, fs)
    T = ctx.fault_period
    a = double_impact_signal(fs, 1.0, T, dt, snr_db=10, seed=7, t0=0.01)
    noise = np.random.default_rng(8).standard_normal(a.signal.size) * np.std(a.signal[:200])
    t = np.arange(a.signal.size) / fs
    k = np.floor((t - a.t_exit[0] + 0.5 * T) / T).astype(int)
    x = np.where(np.isin(k, [3, 12, 21, 30, 40, 50, 60]), a.signal, noise)
    hits = get_detector("robust").detect(x, fs, ctx)
    assert hits.t_exit.size < SPARSE_PASSES and math.isnan(hits.dt_best)
    assert "expected exit impulses" in hits.extra["exit_rejected_reason"]
    assert not size_detections(hits, bearing=BEARING, fs=fs, rpm=rpm).resolvable
    full = get_detector("robust").detect(a.signal, fs, ctx)
    assert full.dt_best == pytest.approx(dt, abs=_tol(dt, fs))


def test_an_earlier_lobe_that_is_the_entry_does_not_hide_another_bands_onset():
    # candidates for an earlier exit onset are tried in order against the entry: the first
    # lobe of the burst is refused when it starts within the entry's rise time of the entry
    # (the walk went back over the unloading to the entry's own lobe), and the next
    # candidate (another band's earlier onset of the impact) is then taken. Seen on a
    # 2.35 mm / 678 rpm / 48 kHz model record: the exit was timed one lobe (0.74 ms) late
    from bearingdx.detectors.robust import _ExitTiming, _first_lobe_move

    timing = _ExitTiming(0.7e-3, 0.05e-3, (2000.0, 22800.0), np.zeros((2, 2)), (-0.03, 0.06))
    tau_a, rise = -3.9e-3, 0.57e-3  # entry relative to the exit onset at tau_c
    walk_to_entry = (0.7e-3 - 3.85e-3, None)  # 0.05 ms after the entry: its lobe
    cross = (0.0, (-0.01, 0.01))  # the impact, 0.7 ms before the timed onset
    got, _ = _first_lobe_move([walk_to_entry, cross], timing, 0.7e-3, tau_a, rise)
    assert got is not None
    onset, shift, window, moved, note = got
    assert onset == 0.0 and shift == pytest.approx(-0.7e-3)
    assert window == cross[1] and not moved and "another candidate band" in note
    # alone, the entry's lobe moves nothing; a valid first lobe is taken before the cross
    assert _first_lobe_move([walk_to_entry], timing, 0.7e-3, tau_a, rise)[0] is None
    first = (0.1e-3, None)
    got, _ = _first_lobe_move([first, cross], timing, 0.7e-3, tau_a, rise)
    assert got[0] == 0.1e-3 and got[3] and "another candidate band" not in got[4]


def test_an_earlier_lobe_the_exit_band_does_not_show_is_not_the_impact():
    # an impact starts its response in every band, the exit's resonance band included: a
    # lobe of the timing band where the exit band's power stays below a quarter of its exit
    # burst's (its amplitude below half) is not the impact's onset
    from bearingdx.detectors.robust import exit_band_shows

    tau = np.arange(-3e-3, 1e-3, 1e-5)
    exit_burst = np.exp(-0.5 * (tau / 0.1e-3) ** 2)
    early = np.exp(-0.5 * ((tau + 1e-3) / 0.1e-3) ** 2)
    bw, period = 2000.0, 10e-3
    for level, shown in ((0.02, False), (0.2, False), (0.3, True), (0.8, True)):
        profile = exit_burst + level * early
        assert exit_band_shows(profile, tau, -1e-3, 0.0, bw, period) is shown
    # the exit burst itself is always shown
    assert exit_band_shows(exit_burst, tau, 0.0, 0.0, bw, period)


def test_model_record_whose_first_lobe_walk_leaves_the_exit_band_keeps_its_exit():
    # a model record (4.11 mm, 1594 rpm, 48 kHz, 1.25 mm deep, 5.8 dB, an extra structural
    # resonance): the 2-22.8 kHz timing band shows a lobe 0.95 ms before the re-contact,
    # where the 2-4 kHz exit band's power is 2 % of the exit's. Walking back to it read the
    # interval 1.61 ms for a true 2.49 ms (-33 % in length); the exit band does not show it,
    # so the exit stays at the re-contact
    rpm, fs, depth = 1594.0, 48000.0, 1.25e-3
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    x, sim = _perturbed_model_record("resonance", 4.11e-3, rpm, fs, depth, 5.8, seed=7,
                                     slip=0.015)
    hits = get_detector("robust").detect(x, fs, ctx)
    assert any("not shown by the exit band" in w for w in hits.warnings)
    assert hits.dt_best == pytest.approx(sim.events.impulse_interval, rel=0.05)


def test_entry_half_height_is_that_of_the_lobe_not_of_its_flank():
    # a weak forerunner (amplitude 1.7 at -2.2 ms) crosses the detection level first; the
    # entry lobe (amplitude 7, Gaussian sigma 0.35 ms, at -1.05 ms) is still rising when the
    # rise window (0.8 ms from the crossing) ends. Its half height lies at
    # -1.05 - 0.35 sqrt(2 ln 2) = -1.462 ms; half the window-end flank would be ~-1.8 ms
    from bearingdx.detectors.robust import entry_onset

    tau = np.arange(-6.4e-3, 1.5e-3, 1e-6)
    amp = (1.7 * np.exp(-0.5 * ((tau + 2.2e-3) / 0.1e-3) ** 2)
           + 7.0 * np.exp(-0.5 * ((tau + 1.05e-3) / 0.35e-3) ** 2)
           + 13.0 * np.exp(-0.5 * ((tau - 0.25e-3) / 0.2e-3) ** 2))
    tau_a, _ = entry_onset(amp**2, tau, 0.5, 0.8e-3, base_stop=-4.6e-3,
                           search_start=-4.6e-3)
    assert tau_a == pytest.approx(-1.05e-3 - 0.35e-3 * math.sqrt(2 * math.log(2)), abs=0.02e-3)


def test_entry_half_height_is_that_of_the_first_lobe_of_its_ringing():
    # an entry that rings in two lobes (5.7 at -4.4 ms, then 7.4 at -3.65 ms, Gaussian
    # sigma 0.15 ms) after a noisy baseline (power -3, 0, 3: the 6-sigma level is amplitude 5.2,
    # crossed near the first lobe's top). The rise window then holds the second, larger lobe;
    # its half height (3.7) is first reached on the first lobe's rise, at
    # -4.4 - 0.15 sqrt(2 ln(5.7 / 3.7)) = -4.539 ms, not after the dip between the lobes
    from bearingdx.detectors.robust import entry_onset

    tau = np.arange(-14e-3, 1e-3, 1e-6)
    amp = (5.7 * np.exp(-0.5 * ((tau + 4.4e-3) / 0.15e-3) ** 2)
           + 7.4 * np.exp(-0.5 * ((tau + 3.65e-3) / 0.15e-3) ** 2))
    noise = 3.0 * (np.arange(tau.size) % 3 - 1.0)  # -3, 0, 3: median 0, MAD 3
    pw = amp**2 + np.where(tau <= -10e-3, noise, 0.0)
    tau_a, _ = entry_onset(pw, tau, 0.5, 0.9e-3, base_stop=-10e-3, search_start=-10e-3)
    assert tau_a == pytest.approx(-4.4e-3 - 0.15e-3 * math.sqrt(2 * math.log(5.7 / 3.7)),
                                  abs=0.01e-3)


def test_model_record_with_a_forerunner_before_the_entry_lobe():
    # a model record (2.26 mm, 1475 rpm, 25.6 kHz, 7 dB, speed falling 0.5 %): in the
    # 0.7-3.2 kHz entry band a weak bump 0.8 ms before the entry lobe crossed the detection
    # level first, and the half height of the lobe's flank at the end of the rise window
    # read the interval 1.71 ms for a true 1.37 ms (+25 %)
    rpm, fs, depth = 1475.0, 25600.0, 0.28e-3
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    sim = _model_record(2.26e-3, rpm, fs, depth, 7.0, seed=3, slip=0.018, end_speed=0.995)
    hits = get_detector("robust").detect(sim.signal.channel(0), fs, ctx)
    assert hits.dt_best == pytest.approx(sim.events.impulse_interval, rel=0.05)


def test_entry_resolution_allows_for_the_onset_lead():
    # a sharp entry reads up to its band's onset lead (~0.59/B) early, so the interval the
    # band must resolve (1.5/B) is the measured one less that lead
    from bearingdx.detectors import onset_lead
    from bearingdx.detectors.robust import ENTRY_RESOLUTION, entry_resolution_gate

    band = (700.0, 2500.0)  # 1/B = 0.556 ms, 1.5/B = 0.833 ms
    lead = onset_lead(band)
    assert lead == pytest.approx(0.59 / 1800.0, rel=0.03)
    edge = ENTRY_RESOLUTION / 1800.0 + lead  # 1.16 ms
    why = entry_resolution_gate(0.95 * edge, band, lead)
    assert "not resolved" in why and "onset lead" in why
    assert entry_resolution_gate(1.02 * edge, band, lead) == ""


def test_model_record_whose_true_interval_the_entry_band_does_not_resolve_is_refused():
    # a model record (1.03 mm, 1442 rpm, 20 kHz, 9.9 dB, shaft harmonics): the true interval
    # 0.50 ms is below what its 0.69-2.5 kHz entry band resolves (1.5/B = 0.83 ms), but the
    # entry read 0.22 ms early and the exit 0.10 ms late gave 0.84 ms, just past 1.5/B, and a
    # size 47 % too large. Less the band's onset lead (0.33 ms) it is not resolved
    rpm, fs, depth = 1442.0, 20000.0, 1.25e-3
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    x, _ = _perturbed_model_record("shaft", 1.03e-3, rpm, fs, depth, 9.9, seed=4, slip=0.001)
    hits = get_detector("robust").detect(x, fs, ctx)
    assert not math.isfinite(hits.dt_best)
    assert any("onset lead" in w for w in hits.warnings)


def test_passes_hit_by_unrelated_bursts_are_left_out_and_do_not_bias_the_interval():
    # three bursts 40 x the record's rms (an unrelated impact, a cable knock) land in three
    # passes: those passes' windows carry far more energy than the others, so they are left
    # out of the synchronous average (and the warning says so); the interval is unchanged
    fs, rpm, dt = 48000, 1200, 0.6e-3
    ctx = _ctx(rpm, fs)
    rec = double_impact_signal(fs, 1.0, ctx.fault_period, dt, snr_db=10, seed=0, jitter=0.005)
    x = np.asarray(rec.signal, dtype=float).copy()
    rng = np.random.default_rng(5)
    for t in rng.uniform(0.1, 0.9, 3):
        i, n = int(t * fs), int(0.002 * fs)
        x[i:i + n] += 40 * np.std(rec.signal) * rng.standard_normal(n)
    clean = get_detector("robust").detect(rec.signal, fs, ctx)
    hit = get_detector("robust").detect(x, fs, ctx)
    assert any("left out of the average" in w for w in hit.warnings)
    assert not any("left out of the average" in w for w in clean.warnings)
    assert hit.dt_best == pytest.approx(dt, abs=_tol(dt, fs))
    assert hit.dt_best == pytest.approx(clean.dt_best, abs=1.0 / fs)


def test_one_knock_in_one_pass_does_not_move_the_exit_to_the_high_band():
    # the exit rings a 4.5 kHz mode inside the exit band; one unrelated 15 kHz knock lands
    # 1 ms after one pass's exit (of ~118). Its power in that pass is enough to make a
    # significant burst in the average above the exit band, which the high-band rule would
    # take for the impact (dt 1.6 ms); but it shows in one half of the passes only
    # (4.8 against 1176 sigma), an impact in both
    fs, dt = 48000, 0.6e-3
    ctx, s = _two_mode_record(fs, dt, entry_amp=0.5, f_exit=4500.0)
    x = np.asarray(s.signal, dtype=float).copy()
    t = np.arange(int(0.003 * fs)) / fs
    knock = np.exp(-0.03 * 2 * np.pi * 15000 * t) * np.sin(2 * np.pi * 15000 * t)
    i0 = int((s.t_exit[40] + 1.0e-3) * fs)
    x[i0:i0 + knock.size] += 30 * np.std(s.signal) * knock
    det = get_detector("robust").detect(x, fs, ctx)
    assert not any("exit impact timed in" in w for w in det.warnings)
    assert not any("left out of the average" in w for w in det.warnings)  # not an outlier
    assert det.dt_best == pytest.approx(dt, abs=_tol(dt, fs))


def test_exit_lobe_conflict_needs_a_band_a_lobe_away_beyond_its_uncertainty():
    from bearingdx.detectors.robust import exit_lobe_conflict

    beat, tau_c, unc = 0.7e-3, 0.0, 0.044e-3
    agree = [(-0.05e-3, 0.13e-3), (0.01e-3, 0.066e-3)]
    assert exit_lobe_conflict(tau_c, unc, agree, beat) == ""
    # a band 0.5 ms (0.7 beat, ~4 sigma) earlier times another lobe: not measured
    why = exit_lobe_conflict(tau_c, unc, agree + [(-0.5e-3, 0.13e-3)], beat)
    assert "ambiguous" in why and "0.7 beats" in why
    # later counts alike (a bottoming impact before the exit can be the earlier lobe)
    assert exit_lobe_conflict(tau_c, unc, [(0.5e-3, 0.1e-3)], beat)
    # beyond 3 sigma but within half a beat: a bias of the same lobe, not another lobe
    assert exit_lobe_conflict(tau_c, unc, [(-0.3e-3, 0.05e-3)], beat) == ""
    # a lobe away but within 3 sigma of a poorly resolved band: no evidence
    assert exit_lobe_conflict(tau_c, unc, [(-0.6e-3, 0.65e-3)], beat) == ""
    # without beats the lobes are no ambiguity (the cross-band rule re-times the exit)
    assert exit_lobe_conflict(tau_c, unc, [(-0.5e-3, 0.05e-3)], 0.0) == ""


def test_halves_consensus_a_beat_away_from_the_full_average_is_refused():
    # the consensus of two halves outweighs the full average only when the two are not a
    # lobe of the exit's ringing apart: both halves can time the later lobe
    from bearingdx.detectors.robust import _halves_decision

    rng = np.random.default_rng(5)
    per_pass = rng.normal(2.0e-3, 0.27e-3, 66)
    band = (1000.0, 6000.0)
    halves = (2.04e-3, 1.89e-3)  # the odd and even passes' intervals
    lead = 0.12e-3  # the entry band's onset lead
    dt, _, why, consensus, _ = _halves_decision(2.45e-3, halves, per_pass, band, lead, "", 0.0)
    assert consensus and dt == pytest.approx(1.965e-3) and why == ""
    # 0.485 ms is 0.76 of a 0.64 ms beat: a lobe ambiguity
    dt, _, why, consensus, _ = _halves_decision(2.45e-3, halves, per_pass, band, lead, "", 0.64e-3)
    assert math.isnan(dt) and not consensus and "beats of the exit's ringing" in why
    # a beat long enough that 0.485 ms is within half of it: the consensus stands
    dt, _, why, consensus, _ = _halves_decision(2.45e-3, halves, per_pass, band, lead, "", 1.2e-3)
    assert consensus and why == ""
    # a consensus the entry band does not resolve once a sharp entry's onset lead (here
    # 1.8 ms, so 1.5/B + lead = 2.1 ms) is allowed for is no interval: refused
    dt, _, why, consensus, _ = _halves_decision(2.45e-3, halves, per_pass, band, 1.8e-3, "", 0.0)
    assert math.isnan(dt) and not consensus and "onset lead" in why


def test_model_record_whose_bands_time_different_exit_lobes_is_not_sized():
    # a model record (1.86 mm, 631 rpm, 51.2 kHz, 8.4 dB, 1.25 mm deep, speed drifting by
    # -0.5 %): its exit response beats every ~0.7 ms; the widest timing bands put the exit
    # onset on the lobe 0.5 ms after re-contact, 512-8192 Hz on the re-contact itself. Before
    # the conflict was a refusal the interval read 3.33 ms against the true 2.55 ms (+30 %)
    rpm, fs, depth = 631.0, 51200.0, 1.25e-3
    sim = _model_record(1.86e-3, rpm, fs, depth, 8.4, seed=9, slip=0.02, end_speed=0.995)
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    hits = get_detector("robust").detect(sim.signal.channel(0), fs, ctx)
    assert "the exit onset is ambiguous" in hits.extra["exit_rejected_reason"]
    assert math.isnan(hits.dt_best)
    assert not size_detections(hits, bearing=BEARING, fs=fs, rpm=rpm).resolvable


def test_model_record_whose_impact_the_entry_ringing_masks_is_not_sized():
    # a model record (1.99 mm, 1588 rpm, 25.6 kHz, 1.25 mm deep, speed drifting by -0.5 %):
    # the entry leaves the 1.2 kHz shaft mode ringing and, at this interval, its phase
    # cancels the start of the re-contact's response, so at 4.2 dB the signal's envelope
    # rises one lobe (~0.44 ms) late and the interval read +54 % (1.68 ms against the true
    # 1.09 ms); its linear-prediction residual, where the free ringing is predicted away,
    # rises at the re-contact. At 15 dB the first lobe stands clear: both agree, it is sized
    rpm, fs, depth = 1588.0, 25600.0, 1.25e-3
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    for snr in (4.2, 15.0):
        sim = _model_record(1.99e-3, rpm, fs, depth, snr, seed=3, slip=0.013, end_speed=0.995)
        hits = get_detector("robust").detect(sim.signal.channel(0), fs, ctx)
        if snr < 10:
            assert math.isnan(hits.dt_best)
            assert "residual rises earlier" in hits.extra["exit_rejected_reason"]
        else:
            assert not hits.extra["exit_rejected_reason"]
            assert hits.dt_best == pytest.approx(sim.events.impulse_interval, rel=0.06)


def test_model_record_whose_passes_peak_on_different_bursts_is_not_sized_wrongly():
    # a model record (1.32 mm, 1672 rpm, 20 kHz, 0.1 mm deep, 11 dB): in the 0.8-2.5 kHz exit
    # band the entry's burst, the impact's and a ringing lobe 1.35 ms later stand about as
    # high, and 22 of 76 passes took the ringing lobe for their exit. Their entries then
    # averaged into copies 1.3-1.9 ms before the true one, and the first rise read 2.23 ms
    # for a true 0.61 ms interval (+154 % in length). Realigned onto the burst the other
    # passes show, the profile has one entry; what is left is refused, not sized.
    rpm, fs, depth = 1672.0, 20000.0, 0.1e-3
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    sim = _model_record(1.32e-3, rpm, fs, depth, 11.0, seed=10)
    hits = get_detector("robust").detect(sim.signal.channel(0), fs, ctx)
    assert any("realigned onto the exit burst" in w for w in hits.warnings)
    true_dt = sim.events.impulse_interval
    assert math.isnan(hits.dt_best) or hits.dt_best == pytest.approx(true_dt, rel=0.1)


def test_few_per_pass_intervals_leave_the_interval_unmeasured():
    from bearingdx.detectors.robust import SPARSE_PASSES, _sparse_reason

    assert _sparse_reason(SPARSE_PASSES, 86, intervals=True) == ""
    assert "only 6 of ~86 expected passes" in _sparse_reason(6, 86, intervals=True)
    # a short record: half its passes suffice
    assert _sparse_reason(5, 10, intervals=True) == ""


def test_model_record_with_a_handful_of_per_pass_intervals_is_not_sized():
    # a model record at 1.7 dB (2.04 mm, 1461 rpm, 51.2 kHz, 0.1 mm deep): 10 of ~87 passes
    # give an exit pick, 6 of them an entry too; the halves read 1.94 and 1.42 ms. Before the
    # per-pass interval count was checked the interval read 1.83 ms against the true 1.23 ms
    rpm, fs, depth = 1461.0, 51200.0, 0.1e-3
    sim = _model_record(2.04e-3, rpm, fs, depth, 1.7, seed=0, slip=0.019)
    ctx = DetectionContext.create(BEARING, rpm, spall_depth=depth)
    hits = get_detector("robust").detect(sim.signal.channel(0), fs, ctx)
    assert "per-pass intervals" in hits.extra["exit_rejected_reason"]
    assert math.isnan(hits.dt_best)
