"""Fault identification on synthetic signals with known answers (independent of the simulator).

Each signal is an impulse train at a known fault rate (period jittered by 1 % to mimic slip)
exciting a damped 3 kHz resonance, plus Gaussian noise and a strong discrete shaft harmonic.
Inner-race impulses are amplitude-modulated at the shaft rate, ball impulses at the cage rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bearingdx.bearings import get_bearing
from bearingdx.envelope import squared_envelope_spectrum
from bearingdx.errors import ParameterError
from bearingdx.faults import detection_threshold_db, diagnose, identify_fault
from bearingdx.kinematics import fault_frequencies
from bearingdx.signal import Signal

FS = 12_000.0
RPM = 1797.0
BRG = get_bearing("cwru-de-6205")
FF = fault_frequencies(BRG, RPM)


def bearing_signal(
    f_fault: float, *, seconds: float = 4.0, fs: float = FS, f_res: float = 3000.0,
    zeta: float = 0.04, jitter: float = 0.01, mod_freq: float = 0.0, mod_depth: float = 0.0,
    snr_db: float = -5.0, shaft_amp: float = 3.0, seed: int = 0,
) -> np.ndarray:
    """Jittered impulse train at ``f_fault`` through a damped resonance, + noise + shaft line.

    ``snr_db`` is the ratio of the impulse-response power to the noise power; the shaft
    harmonic (3 x fr, amplitude ``shaft_amp`` x the impulse rms) is added on top.
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * fs)
    periods = (1.0 / f_fault) * (1.0 + jitter * rng.standard_normal(int(seconds * f_fault) + 2))
    times = np.cumsum(periods)
    times = times[times < seconds - 0.01]
    amps = 1.0 + mod_depth * np.cos(2 * np.pi * mod_freq * times)
    train = np.zeros(n)
    np.add.at(train, np.rint(times * fs).astype(int), amps)
    t = np.arange(int(0.02 * fs)) / fs
    wd = 2 * np.pi * f_res * math.sqrt(1 - zeta**2)
    h = np.exp(-zeta * 2 * np.pi * f_res * t) * np.sin(wd * t)
    x = np.convolve(train, h)[:n]
    p = np.mean(x**2)
    noise = rng.standard_normal(n) * math.sqrt(p / 10 ** (snr_db / 10))
    tt = np.arange(n) / fs
    shaft = shaft_amp * math.sqrt(p) * math.sqrt(2) * np.sin(2 * np.pi * 3 * FF.fr * tt + 0.3)
    return x + noise + shaft


def test_threshold_formula_matches_exponential_tail():
    # one bin, pfa 0.5: Pr(P > t median) = 2^-t = 0.5 -> t = 1 -> 0 dB
    assert detection_threshold_db(0.5, 1) == pytest.approx(0.0, abs=1e-12)
    # one bin, pfa 2^-10: t = 10 -> 10 dB
    assert detection_threshold_db(2.0**-10, 1) == pytest.approx(10.0, abs=1e-9)
    # n bins: 1 - (1 - 2^-t)^n = pfa
    t = 10 ** (detection_threshold_db(1e-3, 500) / 10)
    assert 1 - (1 - 2.0**-t) ** 500 == pytest.approx(1e-3, rel=1e-6)
    with pytest.raises(ParameterError):
        detection_threshold_db(0.0, 10)


def test_outer_race_found_with_slip_tolerance():
    x = bearing_signal(FF.bpfo * 1.012, seed=1)  # 1.2 % slip
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "outer"
    assert d.confidence > 0.5
    assert d.detected_frequency_hz == pytest.approx(FF.bpfo * 1.012, rel=0.003)
    assert d.band_hz[0] <= 3000 <= d.band_hz[1]
    det = {e["line"] for e in d.evidence if e["detected"] and e["kind"] == "harmonic"}
    assert {"1xBPFO", "2xBPFO"} <= det


def test_inner_race_with_shaft_sidebands():
    x = bearing_signal(FF.bpfi * 0.99, mod_freq=FF.fr, mod_depth=0.8, seed=2)
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "inner"
    assert d.detected_frequency_hz == pytest.approx(FF.bpfi * 0.99, rel=0.003)
    sb = [e for e in d.evidence if e["fault"] == "inner" and e["kind"] == "sideband"
          and e["harmonic"] == 1]
    assert sb and all(e["detected"] for e in sb)
    assert all(abs(e["frequency_hz"] - (d.detected_frequency_hz + e["sideband"] * FF.fr)) < 0.6
               for e in sb)


def test_ball_fault_with_cage_sidebands():
    x = bearing_signal(FF.two_bsf, mod_freq=FF.ftf, mod_depth=0.8, seed=3)
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "ball"
    assert d.detected_frequency_hz == pytest.approx(FF.two_bsf, rel=0.005)
    sb = [e for e in d.evidence if e["fault"] == "ball" and e["kind"] == "sideband"
          and e["harmonic"] == 1]
    assert any(e["detected"] for e in sb)


@pytest.mark.parametrize("seed", range(6))
def test_pure_noise_gives_none(seed):
    rng = np.random.default_rng(100 + seed)
    x = rng.standard_normal(int(4 * FS))
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "none"
    assert d.detected_frequency_hz is None
    assert 0.0 <= d.confidence <= 1.0


def test_noise_plus_shaft_harmonics_gives_none():
    # discrete shaft harmonics (looseness-like) are not bearing evidence
    rng = np.random.default_rng(7)
    n = int(4 * FS)
    t = np.arange(n) / FS
    harmonics = sum(2.0 / k * np.sin(2 * np.pi * k * FF.fr * t) for k in range(1, 15))
    x = rng.standard_normal(n) + harmonics
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "none"


def test_identify_fault_on_direct_ses():
    x = bearing_signal(FF.bpfo, snr_db=0.0, seed=4)
    es = squared_envelope_spectrum(x, FS, (2000, 4000), max_freq=700)
    ident = identify_fault(es, FF, slip=0.02)
    assert ident.fault == "outer"
    line = next(e for e in ident.evidence if e["line"] == "1xBPFO")
    assert line["prominence_db"] > ident.threshold_db + 10
    assert ident.slip_estimate == pytest.approx(0.0, abs=0.005)


def test_screening_without_explaining_away_keeps_fault_scores_and_detections():
    # outer and inner faults together: only the explaining away (step 5) sees the second
    # family; the band search's screening skips it, so it must change nothing else
    x = (bearing_signal(FF.bpfo, snr_db=0.0, seed=4, shaft_amp=0.0)
         + bearing_signal(FF.bpfi, mod_freq=FF.fr, mod_depth=0.5, snr_db=0.0, seed=8,
                          f_res=3500.0, shaft_amp=0.0))
    es = squared_envelope_spectrum(x, FS, (2000, 4000), max_freq=700)
    full = identify_fault(es, FF, slip=0.02)
    quick = identify_fault(es, FF, slip=0.02, explain_away=False)
    assert any("combined fault" in w for w in full.warnings)
    assert not any("combined fault" in w for w in quick.warnings)
    assert quick.confidence > full.confidence
    assert (quick.fault, quick.scores, quick.detected_frequency_hz) == (
        full.fault, full.scores, full.detected_frequency_hz)
    assert [e["detected"] for e in quick.evidence] == [e["detected"] for e in full.evidence]
    assert not any(k.startswith("explained_by") for e in quick.evidence for k in e)
    # diagnose screens its bands so, and identifies the band it keeps in full
    d = diagnose(x, FS, BRG, RPM)
    assert any("combined fault" in w for w in d.warnings)


def test_weak_fault_below_threshold_is_none():
    # impulses 25 dB below the noise: no line can be distinguished -> none
    x = bearing_signal(FF.bpfo, snr_db=-25.0, shaft_amp=0.0, seed=5)
    d = diagnose(x, FS, BRG, RPM, band=(2000, 4000))
    assert d.fault == "none"


def test_diagnose_records_every_step_and_default():
    x = bearing_signal(FF.bpfo, seed=6)
    sig = Signal(x, FS, ("g",), ("DE",), metadata={"rpm": RPM})
    d = diagnose(sig, bearing="cwru-de-6205")
    names = [s["step"] for s in d.steps]
    assert names == ["input", "detrend", "kinematics", "prewhiten", "band", "ses", "identify"]
    pw = next(s for s in d.steps if s["step"] == "prewhiten")
    assert pw["method"] == "drs" and pw["nfft"] > 0 and pw["delay_samples"] > 0
    band = next(s for s in d.steps if s["step"] == "band")
    assert band["method"] == "search" and band["min_bandwidth_hz"] > 0
    assert band["pfa_per_band"] == pytest.approx(1e-3 / band["n_bands"])
    # the kurtogram is still computed (reports show it) and its choice recorded
    assert d.kurtogram is not None and len(band["kurtogram_band_hz"]) == 2
    ident = next(s for s in d.steps if s["step"] == "identify")
    assert ident["pfa"] == 1e-3 and ident["slip"] == 0.02
    assert ident["comb_test"] is True and ident["comb_alpha"] == 0.01
    assert ident["comb_min_fundamental_hz"] == pytest.approx(FF.fr / 8)
    assert d.rpm == RPM and d.fault == "outer"
    js = d.to_dict()
    assert js["fault"] == "outer" and "fault_frequencies_hz" in js
    f, a = d.ses
    assert f.shape == a.shape and f[0] == 0.0


def test_diagnose_user_errors():
    x = np.random.default_rng(0).standard_normal(20000)
    with pytest.raises(ParameterError, match="rpm"):
        diagnose(x, FS, BRG)
    with pytest.raises(ParameterError, match="fs"):
        diagnose(x, None, BRG, RPM)
    sig = Signal(x, FS, metadata={"rpm": RPM})
    with pytest.raises(ParameterError, match="contradicts"):
        diagnose(sig, 48000.0, BRG)
    with pytest.raises(ParameterError, match="prewhiten"):
        diagnose(x, FS, BRG, RPM, prewhiten="wiener")
    with pytest.raises(ParameterError, match="band"):
        diagnose(x, FS, BRG, RPM, band="spectrogram")
    with pytest.raises(ParameterError, match="band"):
        diagnose(x, FS, BRG, RPM, band=(5000, 7000))


def test_diagnose_with_speed_profile_order_tracking():
    # outer-race impulses whose rate follows a +-5 % speed ramp: order tracking restores
    # a constant BPFO order, so the SES line is sharp at the mean-speed BPFO
    rng = np.random.default_rng(8)
    seconds, n = 4.0, int(4 * FS)
    t = np.arange(n) / FS
    fr = FF.fr * (0.95 + 0.10 * t / seconds)
    theta = np.cumsum(fr) / FS  # shaft revolutions
    order = FF.bpfo / FF.fr
    k = np.arange(1, int(theta[-1] * order))
    t_imp = np.interp(k / order, theta, t)
    train = np.zeros(n)
    np.add.at(train, np.rint(t_imp * FS).astype(int).clip(0, n - 1), 1.0)
    tau = np.arange(int(0.02 * FS)) / FS
    h = np.exp(-0.04 * 2 * np.pi * 3000 * tau) * np.sin(2 * np.pi * 3000 * tau)
    x = np.convolve(train, h)[:n]
    x = x + rng.standard_normal(n) * x.std() * 1.5
    d = diagnose(x, FS, BRG, speed_profile=fr * 60.0, slip=0.01)
    assert any(s["step"] == "order_track" for s in d.steps)
    assert d.fault == "outer"
    assert d.detected_frequency_hz == pytest.approx(order * d.rpm / 60, rel=0.003)


def test_family_wise_false_alarm_rate_on_exponential_ses():
    # synthetic SES with chi-square-2 (exponential) power bins, i.e. the null hypothesis:
    # the fraction of records declared faulty must not exceed pfa (the eligibility rule -
    # fundamental or two harmonics - makes it conservative, but not absurdly so)
    from bearingdx.envelope import EnvelopeSpectrum

    rng = np.random.default_rng(11)
    f = np.arange(0, 800, 0.25)
    pfa, trials = 0.2, 400
    alarms = 0
    for _ in range(trials):
        amp = np.sqrt(rng.exponential(size=f.size))
        es = EnvelopeSpectrum(f, amp, (0.0, 1.0), "squared", "synthetic", 1600.0)
        alarms += identify_fault(es, FF, pfa=pfa).fault != "none"
    rate = alarms / trials
    assert rate <= pfa
    assert rate >= 0.005


def test_diagnose_reports_progress_and_can_be_cancelled():
    import threading

    from bearingdx.errors import Cancelled

    x = bearing_signal(FF.bpfo, seconds=1.0, seed=9)
    seen = []
    diagnose(x, FS, BRG, RPM, progress=lambda f, m: seen.append(f))
    assert seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen) and seen == sorted(seen)
    ev = threading.Event()
    ev.set()
    with pytest.raises(Cancelled):
        diagnose(x, FS, BRG, RPM, cancel=ev)


def test_diagnose_with_tacho_channel_of_a_signal():
    # a Signal with the vibration and a once-per-revolution tachometer channel; the shaft
    # speed drifts by +4 % over the record and the rpm comes from the pulses
    n = int(4 * FS)
    t = np.arange(n) / FS
    fr = FF.fr * (0.98 + 0.04 * t / 4.0)
    theta = np.cumsum(fr) / FS
    order = FF.bpfo / FF.fr
    k = np.arange(1, int(theta[-1] * order))
    t_imp = np.interp(k / order, theta, t)
    train = np.zeros(n)
    np.add.at(train, np.rint(t_imp * FS).astype(int).clip(0, n - 1), 1.0)
    tau = np.arange(int(0.02 * FS)) / FS
    h = np.exp(-0.04 * 2 * np.pi * 3000 * tau) * np.sin(2 * np.pi * 3000 * tau)
    x = np.convolve(train, h)[:n]
    x = x + np.random.default_rng(12).standard_normal(n) * x.std()
    tacho = (np.mod(theta, 1.0) < 0.1).astype(float)
    sig = Signal(np.column_stack([x, tacho]), FS, ("g", "V"), ("acc", "tacho"))
    d = diagnose(sig, channel="acc", bearing=BRG, tacho="tacho", slip=0.01)
    ot = next(s for s in d.steps if s["step"] == "order_track")
    assert ot["source"] == "tachometer"
    assert d.rpm == pytest.approx(60 * fr.mean(), rel=0.01)
    assert d.fault == "outer"
    assert d.detected_frequency_hz == pytest.approx(order * d.rpm / 60, rel=0.003)


@pytest.mark.parametrize(("f0", "mod", "expected"), [
    (FF.bpfo, FF.fr, "outer"), (FF.bpfi, FF.fr, "inner"), (FF.two_bsf, FF.ftf, "ball"),
])
def test_strong_single_faults_raise_no_ambiguity(f0, mod, expected):
    # a strong fault fills the SES with harmonics and modulation sidebands; explaining away
    # must keep the other fault types from claiming them
    x = bearing_signal(f0, mod_freq=mod, mod_depth=0.9, snr_db=10.0, seed=3, seconds=10.0)
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == expected
    assert d.confidence > 0.9
    assert not any("combined fault" in w for w in d.warnings)


# --- competing periodicities and structured interference ----------------------------------
# Healthy machines put more than Gaussian noise into an SES: shaft harmonics, gear-mesh
# modulation from another shaft, shaft sub-harmonics (looseness), resonances rung by random
# impacts. None of them may pass for a bearing fault; a fault must still be found through them.


def _mode(x: np.ndarray, f: float, zeta: float, fs: float = FS) -> np.ndarray:
    """A lightly damped structural mode (two-pole resonator) driven by ``x``."""
    import scipy.signal as ss

    w = 2 * math.pi * f / fs
    r = math.exp(-zeta * w)
    return ss.lfilter([1 - r], [1, -2 * r * math.cos(w), r * r], x)


def _impulse_comb(rate: float, n: int, f_res: float, rng, jitter_s: float = 2e-4) -> np.ndarray:
    """Unit impacts at ``rate`` (timing jitter ``jitter_s``) ringing a mode at ``f_res``."""
    t = np.arange(0.01, n / FS, 1 / rate)
    t = t + rng.normal(0, jitter_s, t.size)
    tr = np.zeros(n)
    np.add.at(tr, np.clip(np.rint(t * FS).astype(int), 0, n - 1), 1.0)
    y = _mode(tr, f_res, 0.03)
    return y / np.std(y)


def interference(n: int, rng, fr: float = FF.fr) -> np.ndarray:
    """Shaft harmonics 1..12 (rms 3), gear mesh on another shaft (z teeth, AM by its rate and
    by fr; rms 1.5), an impulsive shaft sub-harmonic comb fr / q, q = 2..6, through a
    2.2-2.8 kHz mode (rms 0.8), and a 4.5-5.5 kHz mode rung by Poisson impacts, 20 / s
    (rms 0.8)."""
    t = np.arange(n) / FS
    sh = sum(np.sin(2 * np.pi * k * fr * t + rng.uniform(0, 2 * np.pi)) / k for k in range(1, 13))
    out = 3.0 * sh / np.std(sh)
    f_g, z = fr * rng.uniform(0.55, 1.9), int(rng.integers(19, 41))
    am = 1 + 0.5 * np.cos(2 * np.pi * f_g * t + rng.uniform(0, 6.3)) + 0.3 * np.cos(
        2 * np.pi * fr * t)
    mesh = am * (np.sin(2 * np.pi * z * f_g * t) + 0.5 * np.sin(4 * np.pi * z * f_g * t + 1))
    out += 1.5 * mesh / np.std(mesh)
    out += 0.8 * _impulse_comb(fr / int(rng.integers(2, 7)), n, rng.uniform(2200, 2800), rng)
    tr = np.zeros(n)
    k = rng.poisson(20 * n / FS)
    tr[rng.integers(0, n, k)] = rng.exponential(1.0, k)
    r2 = _mode(tr, rng.uniform(4500, 5500), 0.02)
    return out + 0.8 * r2 / np.std(r2)


def fault_through_interference(kind: str, seed: int, snr_db: float = -10.0,
                               seconds: float = 4.0) -> np.ndarray:
    """Jittered fault impulses (slip within +-1.5 %) on a 3.0-3.6 kHz mode - inner race
    load-zone weighted at fr, ball at FTF - plus white noise at ``snr_db`` and
    :func:`interference` scaled to the noise."""
    rng = np.random.default_rng(10_000 + seed)
    f0 = {"outer": FF.bpfo, "inner": FF.bpfi, "ball": FF.two_bsf}[kind]
    f0 *= 1 + rng.uniform(-0.015, 0.015)
    n = int(seconds * FS)
    times = np.cumsum((1 / f0) * (1 + 0.01 * rng.standard_normal(int(seconds * f0) + 2)))
    times = times[times < seconds - 0.01]
    if kind == "inner":
        amps = np.maximum(0, np.cos(2 * np.pi * FF.fr * times)) ** 1.5
    elif kind == "ball":
        amps = 0.3 + np.maximum(0, np.cos(2 * np.pi * FF.ftf * times))
    else:
        amps = np.ones(times.size)
    tr = np.zeros(n)
    np.add.at(tr, np.rint(times * FS).astype(int), amps)
    x = _mode(tr, rng.uniform(3000, 3600), 0.04)
    noise = rng.standard_normal(n) * math.sqrt(np.mean(x**2) / 10 ** (snr_db / 10))
    return x + noise + interference(n, rng) * np.std(noise)


@pytest.mark.parametrize(("k1", "n1", "k2", "n2"), [
    (3, 10, 0, 20), (13, 90, 2, 150), (0, 5, 1, 5), (5, 5, 0, 5), (2, 31, 1, 51), (40, 59, 0, 78),
])
def test_fisher_greater_matches_scipy(k1, n1, k2, n2):
    from scipy.stats import fisher_exact

    from bearingdx.faults import fisher_greater

    ref = fisher_exact([[k1, n1 - k1], [k2, n2 - k2]], alternative="greater")[1]
    assert fisher_greater(k1, n1, k2, n2) == pytest.approx(ref, rel=1e-9, abs=1e-300)


def test_line_on_a_foreign_comb_is_explained_away():
    # an impulsive comb at a rate unrelated to the shaft (15.4 Hz = 0.514 fr) whose 7th
    # harmonic sits 0.4 % above BPFO: the SES has a strong "BPFO" with harmonics, but it is
    # one tooth of a comb that also has teeth at 1..6 x 15.4 Hz, where no fault has lines
    rng = np.random.default_rng(21)
    n = int(4 * FS)
    fc = FF.bpfo * 1.004 / 7
    x = rng.standard_normal(n) + 0.7 * _impulse_comb(fc, n, 2500.0, rng)
    blind = diagnose(x, FS, BRG, RPM, comb_test=False)
    assert blind.fault == "outer"  # the trap is real
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "none"
    search = next(s for s in d.steps if s["step"] == "band")
    assert any(abs(c / fc - 1) < 2e-3 for c in search["record_combs_hz"])
    # the evidence, in the band of the comb's resonance
    d = diagnose(x, FS, BRG, RPM, band=(2000.0, 3000.0))
    assert d.fault == "none"
    comb = next(s for s in d.steps if s["step"] == "identify")["combs"]["outer"]
    assert comb["order"] == 7 and comb["significant"] and comb["explains"]
    assert comb["fitted_fundamental_hz"] == pytest.approx(fc, rel=2e-3)
    assert comb["p_value"] < comb["alpha_per_order"]
    assert "1xBPFO" in comb["absorbed_lines"]
    assert any("comb" in w for w in d.warnings)
    import json

    json.dumps(d.to_dict(), allow_nan=False)  # the comb evidence is JSON-safe


def test_fault_line_standing_above_a_comb_is_kept():
    # a real outer-race fault on top of a weaker comb that shares the BPFO line
    rng = np.random.default_rng(22)
    n = int(4 * FS)
    x = bearing_signal(FF.bpfo * 1.004, snr_db=-5.0, shaft_amp=0.0, seed=23)
    comb = _impulse_comb(FF.bpfo * 1.004 / 7, n, 2500.0, rng)
    d = diagnose(x + 0.15 * np.std(x) * comb, FS, BRG, RPM)
    assert d.fault == "outer"
    assert d.detected_frequency_hz == pytest.approx(FF.bpfo * 1.004, rel=0.003)
    det = {e["line"] for e in d.evidence if e["detected"]}
    assert {"1xBPFO", "2xBPFO"} <= det


def test_half_order_looseness_is_not_an_outer_race_fault():
    # impacts once every two revolutions (looseness): lines at k fr / 2; 7 fr / 2 = 3.5 fr lies
    # inside BPFO's slip window (BPFO = 3.585 fr, -2.4 %, + 2 bins at 4 s)
    rng = np.random.default_rng(24)
    n = int(4 * FS)
    x = rng.standard_normal(n) + 0.7 * _impulse_comb(FF.fr / 2, n, 2500.0, rng)
    assert diagnose(x, FS, BRG, RPM, comb_test=False).fault == "outer"  # the trap is real
    assert diagnose(x, FS, BRG, RPM).fault == "none"
    d = diagnose(x, FS, BRG, RPM, band=(2000.0, 3000.0))  # the looseness impacts' mode
    assert d.fault == "none"
    line = next(e for e in d.evidence if e["line"] == "1xBPFO")
    assert line["shaft_subharmonic"] == 2 and not line["detected"]
    assert line["frequency_hz"] == pytest.approx(3.5 * FF.fr, abs=0.5)


def test_false_alarm_rate_under_structured_interference():
    # 20 healthy records with strong shaft harmonics, a gear mesh on another shaft, an
    # impulsive shaft sub-harmonic comb and an extra resonance rung by random impacts.
    # Measured with this code: 0 of 20 alarms (0 of 30 over seeds 0-29, 0 of 70 over seeds
    # 30-99; before the looseness comb test, 2 of 30: seeds 3 and 26); without the comb and
    # sub-harmonic tests 20 of 20 are called faulty.
    alarms, blind = 0, 0
    for seed in range(20):
        rng = np.random.default_rng(seed)
        x = rng.standard_normal(int(4 * FS))
        x = x + interference(x.size, rng)
        alarms += diagnose(x, FS, BRG, RPM).fault != "none"
        blind += diagnose(x, FS, BRG, RPM, comb_test=False).fault != "none"
    assert blind >= 15  # a real stress test
    assert alarms == 0


def test_faults_found_through_structured_interference():
    # the same interference on top of outer, inner and ball faults at -10 dB SNR: most are
    # found (measured: 12 of these 15; 40 of 45 over seeds 0-14), and a fault is never given
    # the wrong type
    calls = {k: [diagnose(fault_through_interference(k, s), FS, BRG, RPM).fault
                 for s in range(5)] for k in ("outer", "inner", "ball")}
    for kind, got in calls.items():
        assert all(g in (kind, "none") for g in got), (kind, got)
    assert sum(g == k for k, got in calls.items() for g in got) >= 11, calls


def test_band_search_finds_a_fault_the_kurtogram_misses():
    # a second resonance (5 kHz) rung by random, non-periodic impacts is the most impulsive
    # band, so the kurtogram demodulates there and sees no fault; the band search scores the
    # bands by fault evidence and finds the outer-race fault on its 3 kHz resonance
    rng = np.random.default_rng(25)
    x = bearing_signal(FF.bpfo * 0.99, snr_db=-10.0, shaft_amp=0.0, seed=26)
    tr = np.zeros(x.size)
    k = rng.poisson(20 * 4)
    tr[rng.integers(0, x.size, k)] = rng.exponential(1.0, k)
    r2 = _mode(tr, 5000.0, 0.02)
    x = x + 1.0 * np.std(x) * r2 / np.std(r2)
    kg = diagnose(x, FS, BRG, RPM, band="kurtogram")
    assert kg.band_hz[0] <= 5000 <= kg.band_hz[1] and kg.fault == "none"
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "outer"
    assert d.band_hz[0] <= 3000 <= d.band_hz[1]
    assert d.detected_frequency_hz == pytest.approx(FF.bpfo * 0.99, rel=0.003)


def test_comb_test_false_explanation_rate_on_exponential_ses():
    # the null of the comb test: an SES of chi-square-2 noise plus a true BPFO family (three
    # harmonics 20, 17, 15 dB above the median) and no comb. The Fisher test runs at
    # comb_alpha = 0.01 family-wise over the orders; a significant comb here is a type-I
    # error and could steal the fault. Measured: 0 of 300 (seed 31).
    from bearingdx.envelope import EnvelopeSpectrum

    rng = np.random.default_rng(31)
    f = np.arange(0, 800, 0.25)
    n, found, significant = 150, 0, 0
    for _ in range(n):
        P = rng.exponential(size=f.size)
        fb = FF.bpfo * (1 + rng.uniform(-0.015, 0.015))
        for h in (1, 2, 3):
            P[int(round(h * fb / 0.25))] += 100.0 * math.log(2) / h
        es = EnvelopeSpectrum(f, np.sqrt(P), (0.0, 1.0), "squared", "synthetic", 1600.0)
        ident = identify_fault(es, FF)
        found += ident.fault == "outer"
        significant += bool(ident.combs.get("outer", {}).get("significant"))
    assert found == n
    assert significant <= 0.03 * n
