"""The headless pipeline (analyze) and the CLI, on records of our own dynamic model (ground
truth: the simulator's kinematic events) and on the CWRU benchmark records."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from _data import CWRU_DIR, requires_cwru

from bearingdx.analysis import analyze
from bearingdx.bearings import get_bearing
from bearingdx.cli.main import main
from bearingdx.errors import ParameterError
from bearingdx.kinematics import fault_frequencies

B = get_bearing("paper-6205")
RPM, FS, L, DEPTH = 1000.0, 48000.0, 2.0e-3, 1.25e-3


@pytest.fixture(scope="module")
def sim_file(tmp_path_factory):
    from bearingdx.defects import OuterRaceSpall
    from bearingdx.simulate import OperatingPoint, simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(B, OperatingPoint(RPM, 500.0, slip=0.01), OuterRaceSpall(L, DEPTH),
                       fs=FS, duration=1.0, seed=3, snr_db=10)
    path = tmp_path_factory.mktemp("sim") / "outer_2mm.h5"
    sim.save(path, float32=True, include_forces=False)
    return path, sim


def test_analyze_simulated_outer_fault(sim_file):
    path, sim = sim_file
    r = analyze(path, compare=True)
    d = r.to_dict()
    for key in ("file", "fs_hz", "rpm", "bearing", "fault_frequencies_hz", "diagnosis",
                "impacts", "spall", "comparison", "warnings", "options"):
        assert key in d
    assert d["rpm"] == RPM and d["rpm_source"].startswith("file metadata")
    assert d["bearing"] == "paper-6205"  # from the file's metadata
    ff = fault_frequencies(B, RPM)
    assert d["fault_frequencies_hz"]["bpfo"] == pytest.approx(ff.bpfo)
    assert d["diagnosis"]["fault"] == "outer"
    im = d["impacts"]
    assert im["detector"] == "robust" and im["n_passes"] >= 0.8 * len(sim.events)
    for k in ("t_entry_s", "t_exit_s", "dt_median_s", "dt_std_s"):
        assert k in im
    # the fault period measured from the exit impulses includes the simulated 1 % slip
    true_period = float(np.mean(np.diff(sim.events.t_exit)))
    assert 1 / d["options"]["measured_bpfo_hz"] == pytest.approx(true_period, rel=2e-3)
    sp = d["spall"]
    assert sp["resolvable"] and sp["method"] == "geometric"
    # the file records the 500 N load: the ball's contact deflection sets the exit
    # (docs/physics/double-impact.md), and the notes say which load and deflection
    assert d["options"]["load_n"] == 500.0 and d["options"]["load_assumed"] is False
    assert sp["regime"] == "contact-loss"
    assert any("500 N (given)" in n for n in sp["notes"])
    assert any("depth unknown" in n for n in sp["notes"])
    assert sp["uncertainty_mm"] > 0 and sp["min_resolvable_mm"] < sp["length_mm"]
    cmp = d["comparison"]
    assert [row["row"] for row in cmp["table5"]][0] == "Theoretical value (Hz)"
    # the reference is our model at the same speed: its BPFO line sits on the theory
    assert cmp["sim_vs_theory_error_pct"] < 1.0
    assert -1 <= cmp["spectral_correlation"] <= 1
    assert d["options"]["detector"] == "robust" and d["options"]["calibrate"] is False
    json.dumps(d, default=float)


def test_model_calibrated_size(sim_file):
    path, sim = sim_file
    r = analyze(path, calibrate=True, compare=False, spall_depth_mm=DEPTH * 1e3,
                calibration_duration=0.5)
    sp = r.to_dict()["spall"]
    assert sp["method"] == "model-calibrated"
    assert sp["regime"] == "contact-loss"  # 2 mm at 1.25 mm depth: the ball loses contact
    assert sp["length_mm"] == pytest.approx(L * 1e3, rel=0.05)
    assert sp["length_mm"] - 3 * sp["uncertainty_mm"] < L * 1e3 < (
        sp["length_mm"] + 3 * sp["uncertainty_mm"] + 0.05 * L * 1e3)
    assert len(sp["calibration"]["lengths_mm"]) >= 6
    # what it started from is in the output: the geometric size of the same detections
    opts = r.to_dict()["options"]
    geo = opts["geometric_size"]
    assert geo["length_mm"] == pytest.approx(L * 1e3, rel=0.1) and geo["uncertainty_mm"] > 0
    # the simulated records' noise level is reported, a level and not the search bound. Its
    # accuracy is tests/test_snr.py's: this record (10 dB) is one where the match is 5.7 dB
    # off - its geometric size sits on a steep flank of the model's band-excess oscillation
    # with the size (docs/diagnosis.md, "Twelfth round")
    from bearingdx.snr import SNR_SEARCH_DB

    assert SNR_SEARCH_DB[0] < opts["calibration_snr_db"] < SNR_SEARCH_DB[1]


def test_rpm_is_required_without_metadata():
    x = np.random.default_rng(0).standard_normal(12000)
    with pytest.raises(ParameterError, match="--rpm"):
        analyze(x, fs=12000.0)
    with pytest.raises(ParameterError, match="fs"):
        analyze(x)


def test_assumed_load_is_said_and_a_bad_load_refused():
    x = np.random.default_rng(1).standard_normal(24000)
    r = analyze(x, fs=12000.0, rpm=1797.0, compare=False)
    assert r.options["load_assumed"] is True and r.options["load_n"] == 500.0
    assert any("radial load not given: assumed 500 N" in w for w in r.warnings)
    for bad in (0.0, -10.0, math.nan):
        with pytest.raises(ParameterError, match="--load-n"):
            analyze(x, fs=12000.0, rpm=1797.0, load_n=bad)


def test_cli_analyze_json_and_detectors(sim_file, capsys, tmp_path):
    path, _ = sim_file
    assert main(["analyze", str(path), "--json", "--no-compare", "--spall-depth-mm", "1.25"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["spall"]["regime"] == "contact-loss" and d["options"]["spall_depth_mm"] == 1.25
    assert main(["detectors", "--json"]) == 0
    reg = json.loads(capsys.readouterr().out)
    assert {"robust", "paper", "dt-autocorr", "manual"} <= {x["name"] for x in reg["detectors"]}
    # user errors: one line, exit 2
    assert main(["analyze", str(path), "--detector", "nope"]) == 2
    assert "unknown detector" in capsys.readouterr().err
    assert main(["analyze", str(tmp_path / "missing.csv")]) == 2
    assert main(["analyze", str(path), "--calibration-replicates", "0"]) == 2
    assert "--calibration-replicates N" in capsys.readouterr().err


def test_calibration_replicates_and_seed_are_used_and_reported(sim_file):
    path, _ = sim_file
    kw = dict(calibrate=True, compare=False, spall_depth_mm=DEPTH * 1e3,
              calibration_duration=0.5)
    one = analyze(path, calibration_replicates=1, calibration_seed=7, **kw)
    o = one.options
    assert (o["calibration_replicates"], o["calibration_coarse_replicates"],
            o["calibration_seed"]) == (1, 1, 7)
    # one simulated record per length: no replicate scatter to pool
    assert o["calibration_replicate_dt_std_s"] is None
    sp = one.to_dict()["spall"]
    assert sp["method"] == "model-calibrated"
    assert sp["length_mm"] == pytest.approx(L * 1e3, rel=0.05)
    other = analyze(path, calibration_replicates=1, calibration_seed=8, **kw)
    assert other.options["calibration_seed"] == 8
    assert other.options["calibration_points"] != o["calibration_points"]


def test_bad_calibration_settings_are_refused():
    x = np.random.default_rng(2).standard_normal(24000)
    for bad in (0, -1, 51, 2.5, True, "3"):
        with pytest.raises(ParameterError, match="--calibration-replicates"):
            analyze(x, fs=12000.0, rpm=1797.0, calibration_replicates=bad)
    for bad in (-1, 1.5, None):
        with pytest.raises(ParameterError, match="--calibration-seed"):
            analyze(x, fs=12000.0, rpm=1797.0, calibration_seed=bad)


CWRU_EXPECTED = {"97": "none", "105": "inner", "118": None, "130": "outer", "197": None,
                 "234": "outer"}


def test_a_spall_below_the_entry_bands_resolution_gets_that_bound():
    # 0.7 mm at 800 rpm, 25.6 kHz: the true interval (0.47 ms) is far below what the robust
    # detector's entry band resolves (1.5/B + onset lead). The bound reported is the length
    # whose interval the detector could resolve - checked against the simulator's own
    # kinematic interval at that length - not the three-sample limit (~0.2 mm here), which
    # would wrongly suggest that any spall above it can be sized in this record
    from bearingdx.defects import OuterRaceSpall
    from bearingdx.simulate import OperatingPoint, simulate

    op, fs = OperatingPoint(800.0, 500.0, slip=0.01), 25600.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(B, op, OuterRaceSpall(0.7e-3, DEPTH), fs=fs, duration=1.0, seed=1,
                       snr_db=10)
    d = analyze(sim.signal, bearing=B, rpm=800.0, load_n=500.0, calibrate=False,
                compare=False).to_dict()
    sp, dt_res = d["spall"], d["impacts"]["dt_resolution_s"]
    assert sp["resolvable"] is False and sp["length_mm"] is None
    assert dt_res > 2 * sim.events.impulse_interval
    bound = sp["min_resolvable_mm"]
    assert bound > 0.7 and any(n.startswith("resolution bound") for n in sp["notes"])
    assert any(w.startswith(f"spall not sized (bound {bound:.2f} mm)") for w in d["warnings"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        at_bound = simulate(B, op, OuterRaceSpall(bound * 1e-3, DEPTH), fs=fs, duration=0.3,
                            seed=1)
    assert at_bound.events.impulse_interval == pytest.approx(dt_res, rel=0.02)


@requires_cwru
@pytest.mark.cwru
@pytest.mark.parametrize("record", ["97", "105", "118", "130", "197", "234"])
def test_cwru_sizes_are_below_resolution(record):
    r = analyze(CWRU_DIR / f"{record}.mat", compare=False)
    d = r.to_dict()
    if CWRU_EXPECTED[record] == "outer":
        assert d["diagnosis"]["fault"] == "outer"
    sp = d["spall"]
    assert sp["resolvable"] is False and sp["length_mm"] is None
    if record == "234" and d["diagnosis"]["fault"] == "outer":
        # the repeatable burst before the exits is rejected as an entry, and the output
        # says why next to the bound
        assert any(n.startswith("not sized:") and "impulse" in n for n in sp["notes"])
        assert any(w.startswith("spall not sized (bound") for w in d["warnings"])
    if d["diagnosis"]["fault"] == "outer" and d["fs_hz"] == 12000:
        # the bound: the shortest interval the record resolves - three samples, or the
        # robust detector's entry band, 1.5/B plus its onset lead (at most ~0.6/B), when
        # longer - at the record's speed, contact-loss exit for the assumed 500 N (said in
        # the warnings): the ball re-contacts e = sqrt(2 r_b delta - delta^2) before the
        # trailing edge, or at mid-spall when L/2 < e (~0.77 mm)
        from scipy.optimize import brentq

        from bearingdx.spall import recontact_deflection

        assert any("radial load not given: assumed 500 N" in w for w in d["warnings"])
        b = get_bearing("cwru-de-6205")
        w = 2 * math.pi * d["fault_frequencies_hz"]["ftf"]
        r0, rb = b.outer_race_radius, b.ball_diameter / 2
        delta = recontact_deflection(b, 500.0)
        e = math.sqrt(2 * rb * delta - delta**2)
        lo, hi = d["impacts"]["parameters"]["entry_band"]
        dt_res = d["impacts"]["dt_resolution_s"]
        assert 1.5 / (hi - lo) <= dt_res <= 2.1 / (hi - lo)
        bound = brentq(lambda L: 2 * math.asin(L / (2 * r0)) * (L - min(e, L / 2)) / L
                       - w * max(dt_res, 3 / 12000), 1e-6, 8e-3)
        assert sp["min_resolvable_mm"] == pytest.approx(bound * 1e3, rel=0.01)
        assert any(n.startswith("resolution bound") for n in sp["notes"]) == (
            dt_res > 3 / 12000)


def test_monotone_subset_drops_the_fewest_points():
    from bearingdx.sizing import monotone_subset

    L = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    d = np.array([0.1, 0.2, 0.05, 0.4, np.nan, 0.6])  # 3.0 failed low, 5.0 not measured
    assert monotone_subset(L, d).tolist() == [0, 1, 3, 5]
    # order of the inputs does not matter; ties are not a rise
    assert sorted(monotone_subset(L[::-1], d[::-1]).tolist()) == [0, 2, 4, 5]
    # two points competing for one place (either may be the failure) are both kept, so the
    # inversion sees the ambiguity; one that fits no longest chain is still dropped
    d2 = np.array([0.1, 0.3, 0.5, 0.4, 0.7, 0.02])
    assert monotone_subset(L, d2).tolist() == [0, 1, 2, 3, 4]
    # a flat curve carries no information: no point is preferred (none inverts: no rise)
    assert monotone_subset(L, np.full(6, 0.3)).size == 6


def test_robust_calibration_rejects_a_failed_simulated_detection():
    # independent reference: bridged kinematics, dt = (L / 2) / (omega_c r0) (physics notes
    # section 2), exact for this stand-in "simulator"; the detector fails on one candidate
    # (locks on noise: dt far too short), which must neither be inverted nor bend the curve
    from bearingdx.sizing import robust_calibration_curve, size_calibrated, size_from_interval

    v = 2 * math.pi * fault_frequencies(B, RPM).ftf * B.outer_race_radius
    true_L = 1.9e-3
    lengths = np.geomspace(0.3e-3, 6e-3, 6)
    bad = lengths[3]  # 1.81 mm, right next to the solution

    def simulator(length, depth, seed):
        return np.array([length, seed], dtype=float), FS

    def measure(x, fs):
        length, seed = x
        if length == bad:
            return 0.2 * length / (2 * v)
        return length / (2 * v) * (1 + 0.002 * math.sin(seed))  # small run-to-run noise

    dt = true_L / (2 * v)
    curve, info = robust_calibration_curve(measure, simulator, lengths, DEPTH, dt, seed=5)
    assert info["rejected_mm"] == [pytest.approx(bad * 1e3)]
    assert len(info["refined_mm"]) == 3
    assert all(lengths[2] * 1e3 < r < lengths[4] * 1e3 for r in info["refined_mm"])
    ok = np.isfinite(curve.dt)
    assert np.all(np.diff(curve.dt[ok]) > 0)
    assert not np.isfinite(curve.dt[curve.lengths == bad]).any()  # kept, but never inverted
    geo = size_from_interval(dt, bearing=B, fs=FS, rpm=RPM, regime="bridged")
    cal = size_calibrated(geo, curve, FS)
    assert cal.method == "model-calibrated"
    assert cal.length == pytest.approx(true_L, rel=0.01)


def test_robust_calibration_searches_past_the_last_good_point():
    # the measured interval lies beyond the last good candidate and the next candidate's run
    # failed (dt far too short): the refinement must search that gap, not give up
    from bearingdx.sizing import robust_calibration_curve, size_calibrated, size_from_interval

    v = 2 * math.pi * fault_frequencies(B, RPM).ftf * B.outer_race_radius
    lengths = np.geomspace(0.3e-3, 6e-3, 6)

    def simulator(length, depth, seed):
        return np.array([length]), FS

    def measure(x, fs):
        return (0.05 if x[0] == lengths[-1] else 1.0) * x[0] / (2 * v)

    true_L = 4.5e-3
    dt = true_L / (2 * v)
    curve, info = robust_calibration_curve(measure, simulator, lengths, DEPTH, dt, seed=1)
    assert info["rejected_mm"] == [pytest.approx(6.0)]
    assert all(lengths[-2] * 1e3 < r < 6.0 for r in info["refined_mm"])
    geo = size_from_interval(dt, bearing=B, fs=FS, rpm=RPM, regime="bridged")
    cal = size_calibrated(geo, curve, FS)
    assert cal.method == "model-calibrated"
    assert cal.length == pytest.approx(true_L, rel=0.01)


def test_calibration_length_the_detector_mostly_refuses_is_censored():
    # near its resolution the detector refuses most simulated records of a size; the few it
    # measures are the ones read long (here +60 %), so that size is no point of the curve:
    # a record reading that long interval is below what the detector resolves, not 1.8 mm
    from bearingdx.errors import ParameterError
    from bearingdx.sizing import robust_calibration_curve, size_calibrated, size_from_interval

    v = 2 * math.pi * fault_frequencies(B, RPM).ftf * B.outer_race_radius
    lengths = np.geomspace(0.3e-3, 6e-3, 6)  # 0.3, 0.55, 0.99, 1.81, 3.30, 6.0 mm

    def simulator(length, depth, seed):
        return np.array([length, seed], dtype=float), FS

    def detector(refused_of_5: int):
        def measure(x, fs):
            length, seed = x  # the 5 runs of a length have consecutive seeds
            if length < 1.5e-3 or (length < 2.5e-3 and seed % 5 < refused_of_5):
                raise ParameterError("not resolved")
            return (1.6 if length < 2.5e-3 else 1.0) * length / (2 * v)
        return measure

    dt = 1.6 * lengths[3] / (2 * v)
    curve, info = robust_calibration_curve(detector(3), simulator, lengths, DEPTH, dt,
                                           seed=5, n_refine=0)
    assert info["censored_mm"] == [pytest.approx(lengths[3] * 1e3)]
    assert not np.isfinite(curve.dt[curve.lengths == lengths[3]]).any()
    geo = size_from_interval(dt, bearing=B, fs=FS, rpm=RPM, regime="bridged")
    cal = size_calibrated(geo, curve, FS)
    assert not cal.resolvable and cal.min_resolvable == pytest.approx(lengths[4])
    assert any("below what the detector resolves here" in n for n in cal.notes)
    # with 3 of the 5 runs measured the length is a point of the curve
    curve, info = robust_calibration_curve(detector(2), simulator, lengths, DEPTH, dt,
                                           seed=5, n_refine=0)
    assert info["censored_mm"] == []
    assert curve.dt[curve.lengths == lengths[3]] == pytest.approx(dt)


def test_record_to_record_scatter_enters_the_calibrated_uncertainty():
    # the stand-in detector adds a seeded spread of 50 us to the exact bridged interval: the
    # pooled replicate std estimates it, and the calibrated uncertainty carries
    # |dL/d(dt)| s sqrt(1 + 1/n) with dL/d(dt) = 2 v (bridged: dt = (L/2) / v)
    from bearingdx.sizing import (
        replicate_scatter,
        robust_calibration_curve,
        size_calibrated,
        size_from_interval,
    )

    sigma = 50e-6
    runs = [np.random.default_rng(k).normal(1e-3, sigma, 40) for k in range(3)]
    s, dof = replicate_scatter(runs)
    assert dof == 117 and s == pytest.approx(sigma, rel=0.15)
    assert math.isnan(replicate_scatter([np.array([1.0])])[0])

    v = 2 * math.pi * fault_frequencies(B, RPM).ftf * B.outer_race_radius

    def simulator(length, depth, seed):
        return np.array([length, seed], dtype=float), FS

    def measure(x, fs):
        length, seed = x
        return length / 2 / v + np.random.default_rng(int(seed)).normal(0.0, sigma)

    dt = 1.9e-3 / 2 / v
    curve, info = robust_calibration_curve(measure, simulator, np.geomspace(0.3e-3, 6e-3, 6),
                                           None, dt, seed=5, n_refine=3, replicates=8)
    s = info["replicate_dt_std_s"]
    assert info["replicate_dof"] == 3 * 7 and 0.5 * sigma < s < 1.6 * sigma
    geo = size_from_interval(dt, bearing=B, fs=FS, rpm=RPM, regime="bridged", dt_stderr=1e-6)
    cal = size_calibrated(geo, curve, FS, dt_scatter=s, n_replicates=8)
    comp = cal.components["record_to_record"]
    dldt = abs(curve.invert(dt)[1])
    assert 0.5 * 2 * v < dldt < 1.5 * 2 * v       # the noisy curve's local slope
    assert comp == pytest.approx(dldt * s * math.sqrt(1 + 1 / 8), rel=1e-12)
    assert cal.uncertainty >= comp
    without = size_calibrated(geo, curve, FS)
    assert "record_to_record" not in without.components
