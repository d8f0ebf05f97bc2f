"""Looseness (shaft sub-harmonic combs j fr / q) must not raise bearing-fault alarms, and a
broad low-frequency hump must not pass for looseness.

References: the chi-square-2 (exponential) null of SES bins (docs/diagnosis.md,
"Thresholds"), the exact null of a bin over the mean of n independent exponential bins,
``Pr(P > t mean) = (1 + t / n)^-n``, and the kinematics (BPFI = 5.415 fr, 2 x BSF = 4.71 fr
for the CWRU 6205, so 5.5 fr and 14/3 fr lie inside their 2 % slip windows).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import median_filter
from test_faults import BRG, FF, FS, RPM, _impulse_comb, _mode, interference

from bearingdx.envelope import EnvelopeSpectrum, envelope_spectrum
from bearingdx.faults import diagnose, identify_fault, looseness_comb
from bearingdx.kinematics import fault_frequencies


def _ratio(P: np.ndarray) -> np.ndarray:
    return P / median_filter(P, size=81, mode="nearest")


def test_kinematics_put_the_traps_inside_the_slip_windows():
    # the premise of these tests, from the kinematics alone
    assert abs(5.5 * FF.fr / FF.bpfi - 1) < 0.02
    assert abs(14 / 3 * FF.fr / FF.two_bsf - 1) < 0.02
    assert abs(16 / 3 * FF.fr / FF.bpfi - 1) < 0.02


def test_tooth_pvalues_are_valid_on_hann_windowed_noise():
    # SES of Gaussian noise (Hann window: adjacent bins correlated): the tooth p-values
    # (the larger of the floor and the narrow-line tests) and the narrow-line p-values alone
    # must not fall below u more often than u. (Measured, seed 5: line-only 0.052 below
    # 0.05 with the ENBW correction; 0.081 if the ring bins were taken as independent.)
    rng = np.random.default_rng(5)
    p_all, p_line = [], []
    for _ in range(40):
        x = rng.standard_normal(int(4 * FS))
        es = envelope_spectrum(x, FS, (1000.0, 4000.0), max_freq=600.0)
        P = es.amplitude**2
        for q in (2, 3, 4):
            lc = looseness_comb(P, _ratio(P), es.resolution, FF.fr, q, enbw=es.enbw)
            assert lc is not None and lc["orders"][0] == 1
            p_all += lc["tooth_pvalues"]
            t = np.asarray(lc["line_ratios"])
            n_ring = 2 * (8 - 3 + 1)  # teeth >= 30 bins apart here: the full ring
            p_line += list(np.minimum(1, np.asarray(lc["window_bins"])
                                      * (1 + t / (n_ring / es.enbw)) ** -(n_ring / es.enbw)))
    p_all, p_line = np.asarray(p_all), np.asarray(p_line)
    n = p_all.size  # 40 x 3 x 4 = 480
    for u in (0.05, 0.2):
        # binomial upper bound, 3 sigma
        assert np.mean(p_all < u) <= u + 3 * math.sqrt(u * (1 - u) / n)
        assert np.mean(p_line < u) <= u + 3 * math.sqrt(u * (1 - u) / n)
    # and the test is not dead: the p-values spread over (0, 1)
    assert np.mean(p_all < 0.5) > 0.2


def test_comb_pvalue_is_valid_on_exponential_ses():
    # the comb p-value under the null (independent exponential bins, no comb): Pr(p < u) <= u
    rng = np.random.default_rng(6)
    f = np.arange(0, 800, 0.25)
    ps = []
    for _ in range(300):
        P = rng.exponential(size=f.size)
        lc = looseness_comb(P, _ratio(P), 0.25, FF.fr, 2, enbw=1.0)
        ps.append(lc["p_value"])
    ps = np.asarray(ps)
    assert np.mean(ps < 0.05) <= 0.05 + 3 * math.sqrt(0.05 * 0.95 / ps.size)
    assert np.mean(ps < 0.0033) <= 0.02


def test_narrow_comb_passes_and_broad_hump_does_not():
    rng = np.random.default_rng(7)
    df = 0.25
    f = np.arange(0, 800, df)
    base = rng.exponential(size=f.size)
    # (a) single-bin lines 40 x the median at 0.5, 1.5, 2.5, 3.5 fr: a comb with fundamental
    P = base.copy()
    for j in (1, 3, 5, 7):
        P[int(round(j * FF.fr / 2 / df))] += 40 * math.log(2)
    lc = looseness_comb(P, _ratio(P), df, FF.fr, 2, enbw=1.0)
    assert lc["p_value"] < 1e-8 and lc["fundamental_pvalue"] < 1e-3
    assert lc["hit_orders"] == [1, 3, 5, 7]
    # (b) the same power spread over a 3 Hz hump at fr / 2 (no other teeth): the floor test
    # alone passes it (what the single-line rule used), the narrow-line test does not
    P = base.copy()
    hump = np.exp(-0.5 * ((f - FF.fr / 2) / 1.0) ** 2)
    P += 40 * math.log(2) * hump
    lc = looseness_comb(P, _ratio(P), df, FF.fr, 2, enbw=1.0)
    w = lc["window_bins"][0]
    p_floor = -math.expm1(w * math.log1p(-(2.0 ** -lc["tooth_ratios"][0])))
    assert p_floor < 1e-6  # the old single-line test at sideband_pfa / 5 would fire
    assert lc["fundamental_pvalue"] > 0.01
    assert lc["p_value"] > 0.01


@pytest.mark.parametrize(("q", "faults", "expected_blind"), [
    (2, ("bpfi",), "inner"),         # 11/2 fr = 5.5 fr inside BPFI's window
    (3, ("2bsf",), "ball"),          # 14/3 fr inside 2 x BSF's window
])
def test_looseness_comb_in_bpfi_or_2bsf_window_is_none(q, faults, expected_blind):
    # impacts once every q revolutions ring a 2.5 kHz mode: the SES of that band is an
    # fr / q comb one of whose teeth sits in the fault's slip window
    rng = np.random.default_rng(40 + q)
    n = int(4 * FS)
    x = rng.standard_normal(n) + 0.7 * _impulse_comb(FF.fr / q, n, 2500.0, rng)
    es = envelope_spectrum(x, FS, (2000.0, 3000.0), max_freq=700.0)
    blind = identify_fault(es, FF, faults=faults, comb_test=False)
    assert blind.fault == expected_blind  # the trap is real
    ident = identify_fault(es, FF, faults=faults)
    assert ident.fault == "none"
    line = next(e for e in ident.evidence if e["line"] == f"1x{faults[0].upper()}")
    assert line["shaft_subharmonic"] == q and not line["detected"]
    orders = "1,3,5" if q == 2 else "1,2,4,5"
    assert f"shaft sub-harmonic comb fr/{q} at orders {orders}" in line["looseness"]
    assert "(looseness)" in line["looseness"]
    assert any(f"fr/{q}" in w and "not counted" in w for w in ident.warnings)
    lt = next(t for t in ident.looseness if t["q"] == q)
    assert lt["present_here"] and lt["p_value"] < lt["alpha"]
    # and the whole chain on the record
    assert diagnose(x, FS, BRG, RPM).fault == "none"


def _weak_comb_ses(rng, line_ratio: float) -> EnvelopeSpectrum:
    """Exponential SES (0.25 Hz bins) with a line at 5.5 fr (BPFI's window) ``line_ratio``
    x the median, and half-order teeth 0.5 .. 6.5 fr 6 x the median (each below the
    single-tooth threshold here: what a band away from the looseness resonance shows)."""
    f = np.arange(0, 800, 0.25)
    P = rng.exponential(size=f.size)
    for j in (1, 3, 5, 7, 9, 13):
        P[int(round(j * FF.fr / 2 / 0.25))] = 6 * math.log(2)
    P[int(round(5.5 * FF.fr / 0.25))] = line_ratio * math.log(2)
    return EnvelopeSpectrum(f, np.sqrt(P), (0.0, 1.0), "squared", "synthetic", 1600.0)


def test_looseness_established_in_another_band_discounts_a_weak_line_only():
    rng = np.random.default_rng(8)
    es = _weak_comb_ses(rng, 40.0)
    alone = identify_fault(es, FF, faults=("bpfi",))
    assert alone.fault == "inner"  # this band alone cannot tell
    lt = next(t for t in alone.looseness if t["q"] == 2)
    assert not lt["present_here"]
    why = "shaft sub-harmonic comb fr/2 at orders 1,3,5,9 present (looseness) in band X"
    pooled = identify_fault(es, FF, faults=("bpfi",), known_subharmonics={2: why})
    assert pooled.fault == "none"
    line = next(e for e in pooled.evidence if e["line"] == "1xBPFI")
    assert line["shaft_subharmonic"] == 2 and line["looseness"] == why
    # a line far above the comb's teeth here (fundamental and neighbours 4.5, 6.5 fr at 6 x
    # the median; margin = the pfa threshold over 3 lines, 10.6 dB) is not a tooth of it
    t_margin = -math.log2(-math.expm1(math.log1p(-1e-3) / 3))
    strong = _weak_comb_ses(np.random.default_rng(8), 6 * t_margin * 3)
    kept = identify_fault(strong, FF, faults=("bpfi",), known_subharmonics={2: why})
    assert kept.fault == "inner"
    line = next(e for e in kept.evidence if e["line"] == "1xBPFI")
    assert line["shaft_subharmonic"] is None and line["above_subharmonic_comb"] == 2


def test_interference_looseness_pooled_over_bands_is_none():
    # the structured-interference record whose 2 x BSF line (14/3 fr) was a false alarm: its
    # fr / 3 sub-harmonic line in the winning band is below every single-line threshold, but
    # the comb is established in the band of its own resonance
    rng = np.random.default_rng(26)
    x = rng.standard_normal(int(4 * FS))
    x = x + interference(x.size, rng)
    d = diagnose(x, FS, BRG, RPM)
    assert d.fault == "none"
    band = next(s for s in d.steps if s["step"] == "band")
    subs = {s["q"]: s["reason"] for s in band["record_subharmonics"]}
    assert 3 in subs and "pooled over" in subs[3]
    import json

    json.dumps(d.to_dict(), allow_nan=False)  # the looseness evidence is JSON-safe


def _hump_record(seed: int, rpm: float, snr_db: float = -5.0) -> np.ndarray:
    """Outer-race impacts at exactly 3.5 fr (= 14 fr / 4, -2.4 % from BPFO: inside its
    window) on a 3 kHz mode, in noise whose power swells and fades randomly at 3-5 Hz - a
    broad low-frequency hump in the SES around fr / 4 (4 Hz at 960 rpm), like the slip /
    non-stationarity hump of our model's records."""
    rng = np.random.default_rng(seed)
    ff = fault_frequencies(BRG, rpm)
    n = int(4 * FS)
    f0 = 3.5 * ff.fr
    times = np.cumsum((1 / f0) * (1 + 0.005 * rng.standard_normal(int(4 * f0) + 2)))
    times = times[times < 4 - 0.01]
    tr = np.zeros(n)
    np.add.at(tr, np.rint(times * FS).astype(int), 1.0)
    x = _mode(tr, 3000.0, 0.04)
    fk = np.fft.rfftfreq(n, 1 / FS)
    spec = np.zeros(fk.size, complex)
    sel = (fk >= 3.0) & (fk <= 5.0)
    spec[sel] = rng.standard_normal(sel.sum()) + 1j * rng.standard_normal(sel.sum())
    m = np.fft.irfft(spec, n)
    noise = rng.standard_normal(n) * np.maximum(0.0, 1 + 0.9 * m / m.std())
    return x + noise * math.sqrt(np.mean(x**2) / 10 ** (snr_db / 10)) / noise.std()


def test_broad_hump_is_not_looseness_and_the_outer_fault_stays():
    rpm = 960.0
    ff = fault_frequencies(BRG, rpm)
    assert abs(3.5 / (ff.bpfo / ff.fr) - 1) < 0.025
    for seed in range(3):
        d = diagnose(_hump_record(seed, rpm), FS, BRG, rpm)
        assert d.fault == "outer", (seed, d.warnings)
        assert d.detected_frequency_hz == pytest.approx(3.5 * ff.fr, abs=0.5)
        ident = next(s for s in d.steps if s["step"] == "identify")
        sub = next(s for s in ident["shaft_subharmonics"] if s["q"] == 4 and s["j"] == 1)
        # the hump passes the floor test (the old single-line rule would have called
        # looseness and removed BPFO = 14 fr / 4) but is not a narrow line
        assert sub["ratio"] > sub["threshold"] and not sub["line_significant"]
        lt = next(t for t in ident["looseness_combs"] if t["q"] == 4)
        assert not lt["present_here"]
        assert not any("looseness" in w for w in d.warnings)
