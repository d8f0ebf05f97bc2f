"""Spall sizing against hand formulas (paper Eq. 32, physics notes section 2) and a
model-calibration round trip on synthetic records whose detector bias is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bearingdx.bearings import get_bearing
from bearingdx.detectors import DetectionContext, get_detector
from bearingdx.detectors.synthetic import double_impact_signal
from bearingdx.errors import ParameterError
from bearingdx.kinematics import fault_frequencies
from bearingdx.sizing import (
    cage_speed,
    calibration_curve,
    default_candidates,
    robust_calibration_curve,
    size_calibrated,
    size_detections,
    size_from_interval,
)

B = get_bearing("paper-6205")
R0 = B.outer_race_radius


def _omega(rpm):
    return 2 * math.pi * fault_frequencies(B, rpm).ftf


def test_eq32_trailing_edge_matches_hand_formula():
    dt, rpm = 1.2e-3, 1000
    s = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, regime="trailing-edge")
    assert s.resolvable and s.regime == "trailing-edge" and s.method == "geometric"
    assert s.length == pytest.approx(2 * R0 * math.sin(_omega(rpm) * dt / 2), rel=1e-12)


def test_bridged_is_twice_the_angle():
    dt, rpm = 0.5e-3, 1500
    s = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, regime="auto", depth=1.25e-3)
    assert s.regime == "bridged"
    assert s.length == pytest.approx(2 * R0 * math.sin(_omega(rpm) * dt), rel=1e-9)
    # no depth: bridged assumed and said so
    s2 = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm)
    assert s2.regime == "bridged" and any("depth unknown" in n for n in s2.notes)


def test_shallow_long_spall_bottoms_out():
    rpm, depth, L = 1000, 0.1e-3, 4.0e-3
    rb = B.ball_diameter / 2
    xb = math.sqrt(rb**2 - (rb - depth) ** 2)
    theta = 2 * math.asin(L / (2 * R0)) * (L - xb) / L  # exit x_b before the trailing edge
    dt = theta / _omega(rpm)
    s = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, depth=depth)
    assert s.regime == "bottoming"
    assert s.length == pytest.approx(L, rel=1e-6)


def test_cage_speed_from_measured_bpfo_includes_slip():
    ff = fault_frequencies(B, 1000)
    w, src = cage_speed(B, 1000, measured_bpfo_hz=0.98 * ff.bpfo)
    assert src == "measured BPFO"
    assert w == pytest.approx(2 * math.pi * 0.98 * ff.bpfo / B.n_balls)
    assert w == pytest.approx(0.98 * _omega(1000))


def test_uncertainty_components():
    dt, rpm, fs = 1.0e-3, 1000, 20000
    w = _omega(rpm)
    s = size_from_interval(dt, bearing=B, fs=fs, rpm=rpm, depth=1.25e-3, dt_stderr=10e-6,
                           speed_uncertainty=0.01)
    dldt = 2 * R0 * w * math.cos(w * dt)  # bridged: L = 2 r0 sin(w dt)
    assert s.components["statistical"] == pytest.approx(dldt * 10e-6, rel=1e-4)
    assert s.components["sampling"] == pytest.approx(dldt / (fs * math.sqrt(6)), rel=1e-4)
    assert s.components["speed"] == pytest.approx(dldt * dt * 0.01, rel=1e-4)
    assert s.uncertainty == pytest.approx(math.sqrt(sum(v * v for v in s.components.values())))
    assert "onset" not in s.components
    # a detector's systematic dt uncertainty (its onset rule) is one more component
    s2 = size_from_interval(dt, bearing=B, fs=fs, rpm=rpm, depth=1.25e-3, dt_stderr=10e-6,
                            speed_uncertainty=0.01, dt_systematic=40e-6)
    assert s2.components["onset"] == pytest.approx(dldt * 40e-6, rel=1e-4)
    assert s2.uncertainty == pytest.approx(math.hypot(s.uncertainty, dldt * 40e-6), rel=1e-4)


def test_below_resolution_reports_the_bound_not_a_number():
    # CWRU-like: 6205 at 1797 rpm, 12 kHz, the largest CWRU fault 0.533 mm bridged
    cw = get_bearing("cwru-de-6205")
    w = 2 * math.pi * fault_frequencies(cw, 1797).ftf
    dt = math.asin(0.533e-3 / (2 * cw.outer_race_radius)) / w  # bridged interval
    s = size_from_interval(dt, bearing=cw, fs=12000, rpm=1797)
    assert not s.resolvable and s.length is None and s.uncertainty is None
    # the bound: three samples, bridged
    assert s.min_resolvable == pytest.approx(2 * cw.outer_race_radius * math.sin(w * 3 / 12000))
    assert s.min_resolvable > 0.533e-3
    d = s.to_dict()
    assert d["length_mm"] is None and d["min_resolvable_mm"] == pytest.approx(
        s.min_resolvable * 1e3)
    s_nan = size_from_interval(math.nan, bearing=cw, fs=12000, rpm=1797)
    assert not s_nan.resolvable and any("no separate entry" in n for n in s_nan.notes)


def test_errors():
    with pytest.raises(ParameterError, match="depth"):
        size_from_interval(1e-3, bearing=B, fs=48000, rpm=1000, regime="bottoming")
    with pytest.raises(ParameterError, match="rpm"):
        size_from_interval(1e-3, bearing=B, fs=48000)


def test_model_calibrated_sizing_removes_a_known_bias():
    """A 'model' whose entry event comes 80 us after the kinematic leading edge (finite
    unloading distance): geometric sizing is biased, calibration through the same detector
    recovers the true size."""
    fs, rpm, depth = 48000, 1200, 1.25e-3
    w = _omega(rpm)
    ctx = DetectionContext.create(B, rpm, band_hz=(0.22 * fs, 0.40 * fs))
    offset = 80e-6

    def model_dt(L):
        return math.asin(L / (2 * R0)) / w - offset  # bridged exit, late entry

    def simulator(L, d, seed):
        s = double_impact_signal(fs, 0.6, ctx.fault_period, model_dt(L), snr_db=20, seed=seed)
        return s.signal, fs

    det = get_detector("robust")
    true_L = 1.5e-3
    meas = double_impact_signal(fs, 2.0, ctx.fault_period, model_dt(true_L), snr_db=5, seed=99,
                                jitter=0.005)
    hits = det.detect(meas.signal, fs, ctx)
    geo = size_from_interval(hits.dt_best, bearing=B, fs=fs, rpm=rpm, depth=depth,
                             dt_stderr=hits.dt_standard_error)
    assert geo.length < 0.95 * true_L  # biased by the late entry
    curve = calibration_curve(lambda x, f: det.detect(x, f, ctx).dt_best, simulator,
                              default_candidates(geo.length, 6), depth, detector="robust")
    assert np.all(np.diff(curve.dt[np.isfinite(curve.dt)]) > 0)
    cal = size_calibrated(geo, curve, fs)
    assert cal.method == "model-calibrated" and cal.regime == "bridged"
    assert cal.length == pytest.approx(true_L, rel=0.03)
    assert 0 < cal.uncertainty < 0.1 * true_L


# --- campaign on synthetic double impacts (independent reference) -------------------------

def _campaign_cases(n=18, seed=0):
    rng = np.random.default_rng(seed)
    kinds = ["none", "resonance", "drift", "shaft", "impulsive", "none"]
    out = []
    for i in range(n):
        out.append(dict(L=rng.uniform(0.6, 4.2) * 1e-3, rpm=rng.uniform(600, 1800),
                        fs=float(rng.choice([20000, 25600, 48000, 51200])),
                        snr=rng.uniform(0, 20), slip=rng.uniform(0, 0.02),
                        depth=float(rng.choice([0.1e-3, 0.28e-3, 1.25e-3])), kind=kinds[i % 6],
                        seed=i))
    return out


def _synthetic_record(c, dt, duration, seed, perturbed=True):
    ff = fault_frequencies(B, c["rpm"])
    period = 1 / (ff.bpfo * (1 - c["slip"]))
    k = c["kind"] if perturbed else "none"
    return double_impact_signal(
        c["fs"], duration, period, dt, snr_db=c["snr"], seed=seed, jitter=0.005,
        drift=0.005 if k == "drift" else 0.0,
        shaft_hz=c["rpm"] / 60 if k == "shaft" else None, shaft_amp=1.0 if k == "shaft" else 0.0,
        second_resonance_hz=0.37 * c["fs"] if k == "resonance" else None,
        impulsive_rate=3.0 if k == "impulsive" else 0.0)


def test_synthetic_campaign_geometric_and_calibrated():
    """0.6-4.2 mm, 600-1800 rpm, 20-51.2 kHz, 0-20 dB, 0-2 % slip, three depths (bridged and
    bottoming), with perturbations the calibration 'model' lacks (another resonance, +0.5 %
    speed drift, shaft harmonics, impulsive noise). The true interval follows the physical
    regime for the depth (bearingdx.spall.interval_angle). Calibration re-simulates the
    *unperturbed* generator at candidate sizes and runs the same detector (fixed bands)."""
    from bearingdx.spall import interval_angle

    rb, r0 = B.ball_diameter / 2, B.outer_race_radius
    geo_err, cal_err = [], []
    for c in _campaign_cases():
        fs = c["fs"]
        ff = fault_frequencies(B, c["rpm"])
        wc = 2 * math.pi * ff.bpfo * (1 - c["slip"]) / B.n_balls

        def true_dt(L, c=c, wc=wc):
            return interval_angle(L, c["depth"], rb, r0) / wc

        rec = _synthetic_record(c, true_dt(c["L"]), 2.0, c["seed"])
        ctx = DetectionContext.create(B, c["rpm"], band_hz=(0.22 * fs, 0.40 * fs))
        det = get_detector("robust")
        hits = det.detect(rec.signal, fs, ctx)
        bpfo = 1 / hits.extra["period_s"]
        geo = size_detections(hits, bearing=B, fs=fs, rpm=c["rpm"], measured_bpfo_hz=bpfo,
                              depth=c["depth"])
        assert geo.resolvable
        limit = 2 * math.sqrt(rb**2 - (rb - c["depth"]) ** 2)  # bridging limit, notes sec. 2
        if abs(c["L"] / limit - 1) > 0.1:  # away from the boundary the regime is the physics'
            assert geo.regime == ("bridged" if c["L"] < limit else "bottoming")
        geo_err.append(abs(geo.length / c["L"] - 1))
        fixed = get_detector("robust", exit_band=hits.parameters["exit_band"],
                             entry_band=hits.parameters["entry_band"],
                             smooth=hits.parameters["smooth"])

        def sim(L, d, seed, c=c, true_dt=true_dt):
            return _synthetic_record(c, true_dt(L), 0.6, seed, perturbed=False).signal, c["fs"]

        def measure(x, f, fixed=fixed, ctx=ctx):
            return fixed.detect(x, f, ctx).dt_best

        curve, info = robust_calibration_curve(
            measure, sim, default_candidates(geo.length, 5, bearing=B), c["depth"], geo.dt,
            seed=100, n_refine=2, replicates=1)
        cal = size_calibrated(geo, curve, fs, depth=c["depth"], ball_radius=rb, bearing=B)
        assert cal.method == "model-calibrated"
        assert cal.regime == ("bridged" if cal.length < limit else "bottoming")
        cal_err.append(abs(cal.length / c["L"] - 1))
    geo_err, cal_err = np.array(geo_err) * 100, np.array(cal_err) * 100
    print(f"geometric: median {np.median(geo_err):.2f} %, max {geo_err.max():.2f} %; "
          f"calibrated: median {np.median(cal_err):.2f} %, max {cal_err.max():.2f} %")
    assert np.median(geo_err) <= 3.0
    assert np.median(cal_err) <= 3.0 and cal_err.max() <= 10.0


# --- campaign on our own dynamic model -----------------------------------------------------

def _model_campaign():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "campaign.py"
    spec = importlib.util.spec_from_file_location("_bdx_campaign", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_model_campaign_meets_the_issue_target():
    """Four cases of benchmarks/campaign.py (two clean, two perturbed): calibrated size
    within the issue's targets (median <= 3 %, max <= 10 %)."""
    camp = _model_campaign()
    cases = camp.cases(6, seed=7, perturbations=True)[:4]
    rows = [camp.run_case(c, duration=0.8) for c in cases]
    for r in rows:
        print({k: r.get(k) for k in ("length_mm", "rpm", "fs", "perturbation", "geo_err_pct",
                                     "cal_err_pct", "error")})
    err = np.array([abs(r["cal_err_pct"]) if r.get("cal_err_pct") is not None else np.inf
                    for r in rows])
    assert np.median(err) <= 3.0 and err.max() <= 10.0


# --- contact-loss regime with a load ---------------------------------------------------------

def _hand_contact_loss_dt(L, delta, rpm):
    rb = B.ball_diameter / 2
    ec = math.sqrt(2 * rb * delta - delta**2)
    return 2 * math.asin(L / (2 * R0)) * (L - ec) / L / _omega(rpm)


def test_auto_with_a_load_uses_contact_loss_and_says_which_load_and_delta():
    from bearingdx.spall import recontact_deflection

    rpm, L = 1200, 2.5e-3
    du = recontact_deflection(B, 500.0)
    dt = _hand_contact_loss_dt(L, du, rpm)
    s = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, depth=1.25e-3, radial_load=500.0)
    assert s.regime == "contact-loss" and s.length == pytest.approx(L, rel=1e-7)
    assert any("500 N" in n and f"{du * 1e6:.3g} um" in n for n in s.notes)
    assert not any("assumption" in n for n in s.notes)
    assert s.to_dict()["exit_model"]["deflection_um"] == pytest.approx(du * 1e6)
    # the same interval read by the notes' bridged geometry is ~2x too long
    old = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, depth=1.25e-3)
    assert old.regime == "bridged" and old.length > 1.7 * L
    # a default load is flagged as an assumption; no depth is fine (and said)
    s2 = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, radial_load=500.0,
                            load_assumed=True)
    assert s2.length == pytest.approx(L, rel=1e-7)
    assert any("assumption" in n for n in s2.notes)
    assert any("depth unknown" in n for n in s2.notes)
    # the ball load of the spall ball gives the same deflection as its radial load
    from bearingdx.spall import spall_ball_load

    s3 = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm,
                            ball_load=spall_ball_load(B, 500.0))
    assert s3.length == pytest.approx(L, rel=1e-6)
    # an explicit deflection
    s4 = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, deflection=du)
    assert s4.length == pytest.approx(L, rel=1e-7) and s4.regime == "contact-loss"
    # the explicit regimes stay selectable with a load
    te = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, radial_load=500.0,
                            regime="trailing-edge")
    assert te.regime == "trailing-edge"
    assert te.length == pytest.approx(2 * R0 * math.sin(_omega(rpm) * dt / 2), rel=1e-12)


def test_contact_loss_kept_contact_and_resolution_bound():
    from bearingdx.spall import recontact_deflection

    rpm, fs = 1797, 48000
    du = recontact_deflection(B, 500.0)
    # a 0.5 mm spall never drops by 14 um: exit at mid-spall (the kink), said in the notes
    dt = math.asin(0.25e-3 / R0) / _omega(rpm)
    s = size_from_interval(dt, bearing=B, fs=200000, rpm=rpm, radial_load=500.0)
    assert s.length == pytest.approx(0.5e-3, rel=1e-7)
    assert any("keeps contact" in n for n in s.notes)
    # the bound is the contact-loss length of three samples (here: still kept contact,
    # L = 2 r0 sin(omega_c 3/fs)), the same regime as the size
    b = size_from_interval(1e-5, bearing=B, fs=fs, rpm=rpm, radial_load=500.0)
    assert not b.resolvable and b.regime == "contact-loss"
    Lb = 2 * R0 * math.sin(_omega(rpm) * 3 / fs)
    assert 2 * math.sqrt(2 * B.ball_diameter / 2 * du) > Lb     # the kept-contact branch
    assert b.min_resolvable == pytest.approx(Lb, rel=1e-7)
    # at 12 kHz three samples need a spall that loses contact: L - e_c covers them
    b12 = size_from_interval(1e-5, bearing=B, fs=12000, rpm=rpm, radial_load=500.0)
    assert b12.min_resolvable > 2 * math.sqrt(2 * B.ball_diameter / 2 * du)
    assert _hand_contact_loss_dt(b12.min_resolvable, du, rpm) == pytest.approx(3 / 12000,
                                                                               rel=1e-7)


def test_contact_loss_errors():
    with pytest.raises(ParameterError, match="radial load"):
        size_from_interval(1e-3, bearing=B, fs=48000, rpm=1000, regime="contact-loss")
    with pytest.raises(ParameterError, match="radial load"):
        size_from_interval(1e-3, bearing=B, fs=48000, rpm=1000, radial_load=-5.0)


def test_size_detections_passes_the_load_and_calibration_keeps_the_regime():
    from types import SimpleNamespace

    det = SimpleNamespace(dt_best=2e-3, dt_standard_error=1e-5, dt_std=5e-5)
    s = size_detections(det, bearing=B, fs=48000, rpm=1000, radial_load=500.0)
    assert s.regime == "contact-loss" and s.exit_model["radial_load_n"] == 500.0
    from bearingdx.sizing import CalibrationCurve

    curve = CalibrationCurve(np.array([1e-3, 2e-3, 3e-3]), np.array([1e-3, 1.9e-3, 2.8e-3]),
                             "x")
    cal = size_calibrated(s, curve, 48000, depth=1.25e-3, ball_radius=B.ball_diameter / 2)
    assert cal.method == "model-calibrated" and cal.regime == "contact-loss"
    assert cal.length == pytest.approx(2.111e-3, rel=1e-3)


def test_contact_loss_uncertainty_components_bracket_the_re_contact_gap():
    """Half the length difference between the unloaded (shaft settled) and loaded (shaft
    not moved) ring approach; an assumed load adds its x/2 range."""
    from bearingdx.spall import ball_deflection, recontact_deflection, spall_ball_load

    rpm, L = 1000, 3e-3
    du = recontact_deflection(B, 500.0)
    dl = ball_deflection(B, spall_ball_load(B, 500.0))
    dt = _hand_contact_loss_dt(L, du, rpm)
    s = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, radial_load=500.0)
    rb = B.ball_diameter / 2
    # for L >> e_c, dL = d(e_c) up to the chord mapping (< 1e-3 here)
    half = 0.5 * (math.sqrt(2 * rb * du - du**2) - math.sqrt(2 * rb * dl - dl**2))
    assert s.components["contact_deflection"] == pytest.approx(half, rel=2e-3)
    assert "assumed_load" not in s.components
    sa = size_from_interval(dt, bearing=B, fs=48000, rpm=rpm, radial_load=500.0,
                            load_assumed=True)
    e = [math.sqrt(2 * rb * v) for v in (recontact_deflection(B, 250.0),
                                         recontact_deflection(B, 1000.0))]
    assert sa.components["assumed_load"] == pytest.approx(0.5 * (e[1] - e[0]), rel=2e-2)
    assert sa.uncertainty > s.uncertainty


# --- calibration-curve checks (independent reference: bridged kinematics, L = 2 r0 sin(wc dt),
# physics notes section 2, for which dL/d(dt) = 2 r0 wc cos(wc dt) ~ 2 v, v = r0 wc) ----------

_RPM_C, _FS_C = 1200.0, 48000.0


def _bridged_dt(L):
    return math.asin(L / (2 * R0)) / _omega(_RPM_C)


def _geo_for(L, **kw):
    return size_from_interval(_bridged_dt(L), bearing=B, fs=_FS_C, rpm=_RPM_C,
                              regime="bridged", dt_stderr=kw.pop("dt_stderr", 1e-6), **kw)


def test_non_monotone_curve_inverts_on_the_physical_piece():
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[1] = _bridged_dt(5.5e-3)  # the 2 mm run locked on a later event: dt far too long
    curve = CalibrationCurve(Lg, d, "x")
    assert [p[0].size for p in curve.chains()] == [2, 4]  # split at the fall, never bridged
    L_true = 3.2e-3
    sols = curve.chain_solutions(_bridged_dt(L_true))
    assert len(sols) == 2
    # the spurious piece (1 -> 2 mm) spans the measured dt with the secant 1 mm / (dt(5.5) -
    # dt(1)): about 0.44 v, flatter than bridging (2 v) or any exit at the trailing edge (v)
    v = R0 * _omega(_RPM_C)
    assert sols[0][2] == pytest.approx(1e-3 / (_bridged_dt(5.5e-3) - _bridged_dt(1e-3)))
    assert sols[0][2] < 0.5 * v
    # without the bearing there is no kinematic reference: both solutions, their half range
    # as the ambiguity
    # (the physical piece has 4 points: its solution is read on the robust local line, whose
    # chord of the slightly curved bridged dt(L) is within 1e-3 of the truth - a 3 um bias -
    # where PCHIP through exact points was within 1e-4)
    assert sols[1][0] == pytest.approx(L_true, rel=1e-3)
    L_mid, _, amb = curve.invert(_bridged_dt(L_true))
    assert amb == pytest.approx(0.5 * (L_true - sols[0][0]), rel=1e-3)
    assert L_mid == pytest.approx(0.5 * (L_true + sols[0][0]), rel=1e-3)
    # with it, only the piece whose slope is physical counts: the true size, no ambiguity
    cal = size_calibrated(_geo_for(L_true), curve, _FS_C, bearing=B)
    assert cal.method == "model-calibrated" and cal.resolvable
    assert cal.length == pytest.approx(L_true, rel=2e-3)  # PCHIP on a near-linear piece
    assert "calibration_ambiguity" not in cal.components
    assert any("dropped" in n for n in cal.notes)


def test_flat_calibration_curve_gives_not_resolvable():
    # a detector floor: below 1.5 mm every simulated size gives ~0.12 ms (slope 0.005 ms/mm,
    # dL/d(dt) = 200 m/s, far flatter than the 2 v of bridging); above, the kinematics
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([0.3, 0.6, 1.0, 1.5, 2.5, 4.0]) * 1e-3
    floor = 0.12e-3 + 0.005 * Lg
    d = np.where(Lg < 1.4e-3, floor, [_bridged_dt(v) for v in Lg])
    curve = CalibrationCurve(Lg, d, "x")
    dt = float(0.12e-3 + 0.005 * 0.8e-3)
    geo = size_from_interval(dt, bearing=B, fs=_FS_C, rpm=_RPM_C, regime="bridged",
                             dt_stderr=1e-6)
    cal = size_calibrated(geo, curve, _FS_C, bearing=B)
    assert not cal.resolvable and cal.length is None and cal.method == "model-calibrated"
    assert any(n.startswith("not sized:") and "flat" in n for n in cal.notes)
    # without the bearing the same curve still refuses: the implied uncertainty
    # |dL/d(dt)| sigma_dt is far above 25 % of the size
    cal2 = size_calibrated(geo, curve, _FS_C, dt_scatter=10e-6, n_replicates=3)
    assert not cal2.resolvable and any("does not" in n for n in cal2.notes)


def test_steep_jump_in_the_curve_is_not_sized():
    # between 2 and 2.5 mm the simulated detections switch events (dt jumps by 2 ms): no
    # ball path gives dL/d(dt) = 0.5 mm / 2 ms = 0.25 m/s << v / 2. A record between them may
    # span either event, so neither the calibration nor the geometric size stands
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([1.0, 1.5, 2.0, 2.5, 3.0]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[3:] += 2e-3
    curve = CalibrationCurve(Lg, d, "x")
    geo = _geo_for(2.2e-3)
    dt = _bridged_dt(2.2e-3) + 0.5e-3  # lies on the jump only
    geo = size_from_interval(dt, bearing=B, fs=_FS_C, rpm=_RPM_C, regime="bridged",
                             dt_stderr=1e-6)
    cal = size_calibrated(geo, curve, _FS_C, bearing=B)
    assert not cal.resolvable and cal.length is None and cal.method == "model-calibrated"
    assert any(n.startswith("not sized:") and "steeper than the kinematics" in n
               for n in cal.notes)


def test_interval_longer_than_the_model_gives_is_not_sized():
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([1.0, 2.0, 4.0, 6.0]) * 1e-3
    curve = CalibrationCurve(Lg, np.array([_bridged_dt(v) for v in Lg]), "x")
    geo = _geo_for(9e-3)
    cal = size_calibrated(geo, curve, _FS_C, dt_scatter=20e-6, n_replicates=3, bearing=B)
    assert not cal.resolvable and cal.length is None
    assert any("does not explain" in n for n in cal.notes)
    # just past the top point, within 3 x the replicate scatter: the geometric size is kept
    geo2 = size_from_interval(_bridged_dt(6e-3) + 30e-6, bearing=B, fs=_FS_C, rpm=_RPM_C,
                              regime="bridged", dt_stderr=1e-6)
    cal2 = size_calibrated(geo2, curve, _FS_C, dt_scatter=20e-6, n_replicates=3, bearing=B)
    assert cal2.method == "geometric" and cal2.resolvable


def test_size_between_simulated_sizes_the_detector_did_not_measure_is_not_sized():
    # the simulated records of this record's conditions at 1.0 and 1.8 mm were all refused
    # (or failed): the detector does not measure spalls of that size here, so a geometric
    # 1.3 mm from the record is not confirmed by the model. Campaign records in that
    # situation were > 10 % off in 6 of 13 cases (geometric kept before)
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([0.5, 1.0, 1.8, 3.3, 6.0]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[:3] = np.nan
    geo = _geo_for(1.3e-3)
    cal = size_calibrated(geo, CalibrationCurve(Lg, d, "x"), _FS_C, bearing=B)
    assert not cal.resolvable and cal.length is None
    assert any("measured none of the simulated records next to" in n for n in cal.notes)
    # one measured neighbour (1.8 mm) and none smaller: the record's interval is shorter than
    # the detector reads on any size it measures here, so the spall is below what it
    # resolves at these conditions, and 1.8 mm is the bound
    d[2] = _bridged_dt(1.8e-3)
    cal = size_calibrated(geo, CalibrationCurve(Lg, d, "x"), _FS_C, bearing=B)
    assert not cal.resolvable and cal.length is None
    assert cal.min_resolvable == pytest.approx(1.8e-3)
    assert any("below what the detector resolves here" in n for n in cal.notes)
    # every simulated size measured and the record shorter than the smallest: the curve does
    # not reach down that far, and the geometric size is kept
    d = np.array([_bridged_dt(v) for v in Lg])
    small = _geo_for(0.4e-3)
    assert small.resolvable
    cal = size_calibrated(small, CalibrationCurve(Lg, d, "x"), _FS_C, bearing=B)
    assert cal.resolvable and cal.method == "geometric" and cal.length == small.length


def test_calibrated_size_between_sizes_the_detector_did_not_measure_is_not_sized():
    # the piece from 1.0 to 3.0 mm spans the measured dt, but at 1.5 and 2.0 mm the
    # detector measured (almost) none of the simulated records: a record it measured there
    # is one of the few that pass, so the calibrated 1.8 mm is not confirmed (s222 #2 of the
    # model campaign: +14.9 % so)
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([0.5, 1.0, 1.5, 2.0, 3.0, 6.0]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[2:4] = np.nan
    geo = _geo_for(1.8e-3)
    cal = size_calibrated(geo, CalibrationCurve(Lg, d, "x"), _FS_C, bearing=B)
    assert not cal.resolvable and cal.length is None and cal.method == "model-calibrated"
    assert any(n.startswith("not sized:") and "next to the calibrated" in n for n in cal.notes)
    # one of the two neighbours measured: sized, on the same piece
    d[3] = _bridged_dt(2.0e-3)
    cal = size_calibrated(geo, CalibrationCurve(Lg, d, "x"), _FS_C, bearing=B)
    assert cal.resolvable and cal.method == "model-calibrated"
    assert cal.length == pytest.approx(1.8e-3, rel=0.02)


def test_calibration_floor_points_near_the_measured_dt_make_it_ambiguous():
    # a rising piece gives a clean local solution at 1.2 mm, but the simulated 0.3 and 0.6 mm
    # runs (a detector floor, non-monotone) gave the measured dt too, within its 2 sigma:
    # sizes from 0.3 to 1.2 mm explain the record equally well
    from bearingdx.sizing import CalibrationCurve

    dt = _bridged_dt(1.2e-3)
    Lg = np.array([0.3, 0.6, 1.0, 1.5, 3.0]) * 1e-3
    d = np.array([dt + 5e-6, dt - 5e-6] + [_bridged_dt(v) for v in Lg[2:]])
    curve = CalibrationCurve(Lg, d, "x")
    geo = size_from_interval(dt, bearing=B, fs=_FS_C, rpm=_RPM_C, regime="bridged",
                             dt_stderr=5e-6)
    cal = size_calibrated(geo, curve, _FS_C, bearing=B)
    assert not cal.resolvable
    assert any("all give intervals within 2 sigma" in n for n in cal.notes)
    # the same piece without the floor points sizes it
    ok = CalibrationCurve(Lg[2:], d[2:], "x")
    cal2 = size_calibrated(geo, ok, _FS_C, bearing=B)
    assert cal2.resolvable and cal2.length == pytest.approx(1.2e-3, rel=5e-3)


def test_robust_calibration_refines_again_when_the_first_bracket_misses():
    # the detector refuses every simulated record shorter than 2.2 mm (its own checks), so the
    # first refinement (between the failed 1.81 mm and the good 3.3 mm candidates) gives
    # points all above the measured interval; a second round between the failed 2.18 mm and
    # the good 2.55 mm runs brackets it. Reference: bridged kinematics, exact here.
    from bearingdx.sizing import robust_calibration_curve

    lengths = np.geomspace(0.3e-3, 6e-3, 6)

    def simulator(length, depth, seed):
        return np.array([length]), _FS_C

    def measure(x, fs):
        if x[0] < 2.2e-3:
            raise ParameterError("refused")
        return _bridged_dt(x[0])

    true_L = 2.5e-3
    dt = _bridged_dt(true_L)
    curve, info = robust_calibration_curve(measure, simulator, lengths, None, dt, seed=3,
                                           replicates=1)
    r = info["refined_mm"]
    assert len(r) == 6
    assert r[:3] == pytest.approx(np.linspace(1.81, 3.30, 5)[1:-1], rel=2e-3)
    assert all(2.18 < v < 2.55 for v in r[3:])
    cal = size_calibrated(_geo_for(true_L), curve, _FS_C, bearing=B)
    assert cal.method == "model-calibrated"
    assert cal.length == pytest.approx(true_L, rel=1e-3)


def test_a_solution_across_unmeasured_sizes_is_simulated_next_to_it():
    # the detector does not measure the simulated records at 1.81 and 3.30 mm (the coarse
    # candidates there fail), so the first curve reads 2.6 mm between 2.25 and 3.50 mm,
    # across the failed 3.30 mm; the sizes at and +-5 % from the solution are simulated and
    # the size is read on them. Reference: bridged kinematics, exact here.
    from bearingdx.sizing import VERIFY_STEPS, robust_calibration_curve

    lengths = np.geomspace(0.3e-3, 6e-3, 6)

    def simulator(length, depth, seed):
        return np.array([length]), _FS_C

    def gap_detector(lo, hi):
        def measure(x, fs):
            if any(abs(x[0] - c) < 0.05e-3 for c in (1.81e-3, 3.30e-3)) or lo < x[0] < hi:
                raise ParameterError("refused")
            return _bridged_dt(x[0])
        return measure

    true_L = 2.6e-3
    dt = _bridged_dt(true_L)
    curve, info = robust_calibration_curve(gap_detector(0, 0), simulator, lengths, None, dt,
                                           seed=3, replicates=1)
    assert info["verified_mm"] == pytest.approx([true_L * 1e3 * (1 + f) for f in VERIFY_STEPS],
                                                rel=2e-3)
    cal = size_calibrated(_geo_for(true_L), curve, _FS_C, bearing=B, measured_bracket=True)
    assert cal.resolvable and cal.length == pytest.approx(true_L, rel=1e-3)
    # a detector that measures none of the sizes next to the solution either (2.3-3.4 mm):
    # the record's interval is not confirmed by the model there - not sized (seed 290 #6 of
    # the model campaign, 0.85 mm read as 1.20 mm across three failed sizes: +41 % so)
    curve, info = robust_calibration_curve(gap_detector(2.3e-3, 3.4e-3), simulator, lengths,
                                           None, dt, seed=3, replicates=1)
    assert len(info["verified_mm"]) == 3
    cal = size_calibrated(_geo_for(true_L), curve, _FS_C, bearing=B, measured_bracket=True)
    assert not cal.resolvable and cal.length is None
    assert any(n.startswith("not sized:") and ("did not measure" in n or "measured none" in n)
               for n in cal.notes)
    # the solution moved past the sizes simulated next to it, onto a piece across the failed
    # 1.81 mm: without the requirement it is interpolated there, with it refused
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([0.994, 1.14, 1.20, 1.26, 1.81, 3.50]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[4] = np.nan
    moved = CalibrationCurve(Lg, d, "x")
    assert size_calibrated(_geo_for(1.4e-3), moved, _FS_C, bearing=B).resolvable
    cal = size_calibrated(_geo_for(1.4e-3), moved, _FS_C, bearing=B, measured_bracket=True)
    assert not cal.resolvable and any("even with the sizes next to the solution" in n
                                      for n in cal.notes)


def test_calibration_inverts_a_robust_local_line_not_the_noisy_points():
    # bridged kinematics (the independent reference) sampled at 1.8-3.4 mm; the 3.0 mm
    # simulated detection read 0.05 ms short (a lobe switch, not noise): still a rising curve
    # whose secants stay in the kinematic band, but PCHIP through the points follows the bad
    # one (+1.5 .. +3.3 % at 2.7-2.8 mm); the Theil-Sen line through the four points next to
    # the solution (2.2-3.4 mm) ignores it
    from scipy.interpolate import PchipInterpolator

    from bearingdx.sizing import CalibrationCurve, local_line

    Lg = np.array([1.8, 2.2, 2.6, 3.0, 3.4]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[3] -= 0.05e-3
    curve = CalibrationCurve(Lg, d, "x")
    for L_true in (2.7e-3, 2.8e-3):
        dt = _bridged_dt(L_true)
        pchip = float(PchipInterpolator(d, Lg)(dt))
        assert abs(pchip / L_true - 1) > 0.01
        cal = size_calibrated(_geo_for(L_true), curve, _FS_C, bearing=B)
        assert cal.method == "model-calibrated" and cal.resolvable
        assert cal.length == pytest.approx(L_true, rel=1e-3)
        assert any("Theil-Sen" in n for n in cal.notes)
    # the line's slope is the bridged one, dL/d(dt) = 2 v cos(wc dt) ~ 2 v
    a, b, res = local_line(Lg, d, 3)
    v = R0 * _omega(_RPM_C)
    assert 1.0 / b == pytest.approx(2 * v, rel=0.02)
    assert res < 0.01e-3                                     # the median residual ignores it
    # three points (bracket 3.0-3.4 mm: one neighbour only): no line - a bad end point would
    # decide the median of three slopes - and the inversion interpolates
    assert local_line(Lg, d, 4) is None
    assert local_line(Lg[:2], d[:2], 1) is None
    # a neighbour spaced more than 1.5 x the bracket is not local: no line either
    wide = np.array([0.5, 2.2, 2.6, 3.0, 3.4]) * 1e-3
    assert local_line(wide, np.array([_bridged_dt(v) for v in wide]), 2) is None


def test_competing_calibration_points_are_decided_by_the_robust_line():
    # bridged kinematics at 1.8-3.4 mm, the 2.2 mm simulated run locked on a later event (its
    # dt is that of 2.9 mm): two monotone pieces span the dt of 2.7 mm (1.8-2.2 and
    # 2.6-3.4), both with secants in the kinematic band, so the midpoint of their solutions
    # with half their range as uncertainty was reported (~2.4 mm +- 0.3). The line through
    # the four points there follows the three that agree: the 2.7 mm piece is kept
    from bearingdx.sizing import CalibrationCurve

    Lg = np.array([1.8, 2.2, 2.6, 3.0, 3.4]) * 1e-3
    d = np.array([_bridged_dt(v) for v in Lg])
    d[1] = _bridged_dt(2.9e-3)
    curve = CalibrationCurve(Lg, d, "x")
    L_true = 2.7e-3
    sols = curve.chain_solutions(_bridged_dt(L_true))
    assert len(sols) == 2 and sols[0][0] < 2.3e-3
    v = R0 * _omega(_RPM_C)
    assert all(0.5 * v <= sv[2] <= 4.0 * v for sv in sols)  # the slope gate keeps both
    cal = size_calibrated(_geo_for(L_true), curve, _FS_C, bearing=B)
    assert cal.resolvable and cal.length == pytest.approx(L_true, rel=2e-3)
    assert "calibration_ambiguity" not in cal.components
    assert any("robust line" in n for n in cal.notes)
    # without a fourth point near the solution (3.0 mm missing: 3.4 mm is spaced twice the
    # bracket) there is no line: both solutions are reported, half their range the ambiguity
    sel = [0, 1, 2, 4]
    short = CalibrationCurve(Lg[sel], d[sel], "x")
    cal2 = size_calibrated(_geo_for(L_true), short, _FS_C, bearing=B)
    assert "calibration_ambiguity" in cal2.components


def test_calibration_drops_simulated_runs_off_their_own_kinematics():
    # the detector reads every simulated record shorter than 1.1 mm at a floor near the
    # measured interval (it locked on a later lobe: 60-110 % long against their own
    # kinematic interval), correct elsewhere (bridged kinematics, exact). Without the records'
    # kinematic intervals the floor brackets the measured dt and the inversion lands on it;
    # with them those runs are failed detections and the size is the true one
    from bearingdx.sizing import KINEMATIC_TOLERANCE, robust_calibration_curve

    true_L = 1.4e-3
    dt = _bridged_dt(true_L)

    def measure(x, fs):
        L = x[0]
        return _bridged_dt(L) if L >= 1.1e-3 else 0.97 * dt + 0.2 * (L - 0.9e-3) / R0 / _omega(
            _RPM_C)

    lengths = np.geomspace(0.3e-3, 6e-3, 6)
    runs = {}
    for with_truth in (False, True):
        def simulator(length, depth, seed, with_truth=with_truth):
            x = np.array([length])
            return (x, _FS_C, _bridged_dt(length)) if with_truth else (x, _FS_C)

        curve, info = robust_calibration_curve(measure, simulator, lengths, None, dt, seed=3,
                                               replicates=1)
        runs[with_truth] = (size_calibrated(_geo_for(true_L), curve, _FS_C, bearing=B), info)
    blind, info_b = runs[False]
    assert info_b["off_kinematics_mm"] == []
    assert not (blind.resolvable and blind.length == pytest.approx(true_L, rel=0.05))
    cal, info = runs[True]
    off = np.array(info["off_kinematics_mm"]) * 1e-3
    assert off.size and np.all(off < 1.1e-3)
    assert all(abs(measure(np.array([v]), _FS_C) / _bridged_dt(v) - 1) > KINEMATIC_TOLERANCE
               for v in off)
    assert cal.method == "model-calibrated" and cal.length == pytest.approx(true_L, rel=0.01)


def test_parallel_calibration_runs_give_the_serial_curve_and_cancel():
    """Runs in threads keep their seeds: the curve is the serial one (failed and
    off-kinematics runs alike); progress comes from the calling thread; a cancel stops the
    runs not yet started."""
    import threading

    from bearingdx.errors import Cancelled

    def simulator(L, d, seed):
        if seed % 5 == 3:
            raise ParameterError("no double impact")
        kin = 1.2 * L
        off = 0.5 if seed % 7 == 2 else 0.01 * math.sin(seed)  # one run off its kinematics
        return np.full(8, kin * (1 + off)), 1.0, kin

    def measure(x, fs):
        return float(x[0])

    lengths = [v * 1e-3 for v in (0.5, 1.0, 1.5, 2.0) for _ in range(4)]
    serial = calibration_curve(measure, simulator, lengths, None, seed=11)
    seen = []
    par = calibration_curve(measure, simulator, lengths, None, seed=11, workers=3,
                            progress=lambda f, m: seen.append(threading.get_ident()))
    np.testing.assert_array_equal(par.lengths, serial.lengths)
    np.testing.assert_array_equal(par.dt, serial.dt)
    np.testing.assert_array_equal(par.off_kinematics, serial.off_kinematics)
    assert np.isnan(serial.dt).sum() >= 2 and serial.off_kinematics.any()
    assert set(seen) == {threading.get_ident()}

    cancel = threading.Event()
    calls = []

    def slow(L, d, seed):
        calls.append(seed)
        cancel.set()
        threading.Event().wait(0.05)
        return np.full(8, L), 1.0

    with pytest.raises(Cancelled):
        calibration_curve(measure, slow, lengths, None, workers=2, cancel=cancel)
    assert len(calls) < len(lengths)
