"""simulate(): fault lines, ground-truth events, contact-force timing, noise, slip, errors."""

from __future__ import annotations

import math
import threading
import warnings

import numpy as np
import pytest
from scipy import fft
from scipy.signal import butter, hilbert, sosfiltfilt

from bearingdx.bearings import get_bearing
from bearingdx.defects import Healthy, InnerRaceSpall, OuterRaceSpall
from bearingdx.errors import Cancelled, ParameterError, UnknownNameError
from bearingdx.kinematics import cage_angular_speed, fault_frequencies
from bearingdx.simulate import OperatingPoint, simulate
from bearingdx.spall import interval_angle

B = get_bearing("paper-6205")
F_R = 500.0


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def squared_envelope_spectrum(x, fs, band=(8000.0, 20000.0), pad=16):
    """|FFT of |hilbert(band-passed x)|^2| (mean removed, Hann window, zero-padded)."""
    sos = butter(4, band, "bandpass", fs=fs, output="sos")
    env2 = np.abs(hilbert(sosfiltfilt(sos, x))) ** 2
    env2 = (env2 - env2.mean()) * np.hanning(len(env2))
    n = pad * len(env2)
    return fft.rfftfreq(n, 1 / fs), np.abs(fft.rfft(env2, n))


@pytest.mark.parametrize("rpm", [1000.0, 1250.0, 1500.0, 1750.0])
def test_bpfo_from_the_squared_envelope_spectrum(rpm):
    sim = simulate(B, OperatingPoint(rpm, F_R), OuterRaceSpall(1e-3, 1.25e-3), "tehl-5dof",
                   48000, 0.5)
    theory = fault_frequencies(B, rpm).bpfo          # Z fr / 2 (1 - d/D)
    assert sim.bpfo_hz == pytest.approx(theory)
    f, S = squared_envelope_spectrum(sim.signal.channel("acc_y"), sim.signal.fs)
    m = (f > 0.7 * theory) & (f < 1.3 * theory)
    peak = f[m][np.argmax(S[m])]
    assert abs(peak / theory - 1) < 0.01


def _bpfo_prominence(x, fs, bpfo):
    f, S = squared_envelope_spectrum(x, fs, pad=1)
    line = S[np.abs(f - bpfo) < 0.02 * bpfo].max()
    floor = np.median(S[(f > 20) & (f < 500)])
    return line / floor


def test_healthy_bearing_shows_no_bpfo_line_above_the_noise_floor():
    op = OperatingPoint(1000, F_R)
    faulty = simulate(B, op, OuterRaceSpall(1e-3, 1.25e-3), "tehl-5dof", 48000, 0.5)
    healthy = simulate(B, op, Healthy(), "tehl-5dof", 48000, 0.5)
    # the same sensor on both: white noise whose power in the demodulation band is about
    # 3 dB below that of the faulty signal there
    x_f = faulty.signal.channel("acc_y")
    sos = butter(4, (8000.0, 20000.0), "bandpass", fs=48000, output="sos")
    sigma = np.std(sosfiltfilt(sos, x_f))
    rng = np.random.default_rng(5)
    noisy_f = x_f + rng.normal(0, sigma, x_f.size)
    noisy_h = healthy.signal.channel("acc_y") + rng.normal(0, sigma, x_f.size)
    bpfo = faulty.bpfo_hz
    p_f = _bpfo_prominence(noisy_f, 48000, bpfo)
    p_h = _bpfo_prominence(noisy_h, 48000, bpfo)
    assert p_f > 5.0      # the line is there with a fault
    assert p_h < 3.0      # and absent without
    assert len(healthy.events) == 0


def test_events_follow_the_kinematics():
    rpm = 1500.0
    d = OuterRaceSpall(2e-3, 1.25e-3)
    sim = simulate(B, OperatingPoint(rpm, F_R), d, "dry-5dof", 48000, 0.3)
    ev = sim.events
    wc = cage_angular_speed(B, rpm)
    r_o = B.outer_race_radius
    # interval from bearingdx.spall (bridged: the ball strikes at mid-spall)
    expect = interval_angle(2e-3, 1.25e-3, B.ball_diameter / 2, r_o) / wc
    np.testing.assert_allclose(ev.intervals, expect, rtol=1e-9)
    assert ev.regime == "bridged"
    # one pass every 1 / BPFO, successive balls
    np.testing.assert_allclose(np.diff(ev.t_entry), 1 / sim.bpfo_hz, rtol=1e-9)
    assert set(np.diff(ev.ball) % B.n_balls) == {B.n_balls - 1}   # balls come in order j-1
    assert len(ev) == pytest.approx(0.3 * sim.bpfo_hz, abs=1)
    rect = simulate(B, OperatingPoint(rpm, F_R), OuterRaceSpall(2e-3, 1.25e-3,
                                                                profile="rectangular"),
                    "dry-5dof", 48000, 0.05)
    span = 2 * math.asin(1e-3 / r_o)
    np.testing.assert_allclose(rect.events.intervals, span / wc, rtol=1e-9)


def test_inner_race_events_repeat_at_bpfi():
    sim = simulate(B, OperatingPoint(1200, F_R), InnerRaceSpall(1e-3, 0.2e-3), "dry-5dof",
                   48000, 0.3)
    bpfi = fault_frequencies(B, 1200).bpfi
    np.testing.assert_allclose(np.diff(sim.events.t_entry), 1 / bpfi, rtol=1e-9)
    # relative speed of ball and inner ring is omega_s - omega_c
    w_rel = 2 * np.pi * 1200 / 60 - cage_angular_speed(B, 1200)
    span = 2 * math.asin(0.5e-3 / (B.inner_race_diameter / 2))
    np.testing.assert_allclose(sim.events.intervals, 0.5 * span / w_rel, rtol=1e-9)


def _first_pass_force(defect, duration=0.012):
    op = OperatingPoint(1000, F_R)
    sim = simulate(B, op, defect, "tehl-5dof", 48000, duration, return_forces=True)
    ref = simulate(B, op, Healthy(), "tehl-5dof", 48000, duration, return_forces=True)
    j = sim.events.ball[0]
    F = sim.forces.values[:, j].astype(float)
    F_h = ref.forces.values[:, j].astype(float)
    return sim, F, F_h


@pytest.mark.parametrize("length", [2e-3, 4.2e-3])
def test_rectangular_contact_loss_lasts_the_kinematic_interval(length):
    sim, F, _ = _first_pass_force(OuterRaceSpall(length, 1.25e-3, profile="rectangular"))
    dt = sim.forces.dt
    t_a, t_c = sim.events.t_entry[0], sim.events.t_exit[0]
    i0 = np.argmax(F == 0.0)                    # the ball loses its load at the leading edge
    i1 = i0 + np.argmax(F[i0:] > 0.0)           # and takes it up again at the trailing edge
    assert abs(i0 * dt - t_a) <= dt and abs(i1 * dt - t_c) <= dt
    assert abs((i1 - i0) * dt - (t_c - t_a)) <= max(0.02 * (t_c - t_a), dt)


def test_geometric_path_exit_at_mid_spall_in_the_contact_force():
    """A 0.4 mm spall is bridged: the force departs from the healthy one at the leading edge
    and is lowest where the ball path has its kink (mid-spall, physics.md section 2)."""
    sim, F, F_h = _first_pass_force(OuterRaceSpall(0.4e-3, 0.1e-3))
    dt = sim.forces.dt
    t_a, t_c = sim.events.t_entry[0], sim.events.t_exit[0]
    i_a = np.argmax(np.abs(F - F_h) > 1e-6 * F_h.max())
    w = slice(i_a, int(t_c / dt) + 2000)
    i_c = i_a + np.argmin(F[w])
    assert F[w].min() > 0                               # contact kept: the kink is visible
    assert abs(i_a * dt - t_a) <= 2 * dt
    assert abs((i_c - i_a) * dt - (t_c - t_a)) <= max(0.02 * (t_c - t_a), dt)


def test_slip_jitters_the_passes_and_is_seeded():
    op = OperatingPoint(1000, F_R, slip=0.015)
    d = OuterRaceSpall(2e-3, 1.25e-3)
    a = simulate(B, op, d, "2dof", 12000, 0.4, seed=3)
    b = simulate(B, op, d, "2dof", 12000, 0.4, seed=3)
    c = simulate(B, op, d, "2dof", 12000, 0.4, seed=4)
    np.testing.assert_array_equal(a.events.t_entry, b.events.t_entry)
    np.testing.assert_array_equal(a.signal.samples, b.signal.samples)
    assert not np.allclose(a.events.t_entry, c.events.t_entry)
    period = np.diff(a.events.t_entry) * a.bpfo_hz
    assert 1.0 < np.mean(period) < 1.03                 # mean slip 1.5 % slows the cage
    assert np.std(period) > 0.002


def test_speed_ramp_shortens_the_pass_period():
    op = OperatingPoint(1000, F_R, rpm_profile=((0.0, 0.5), (1000.0, 1500.0)))
    sim = simulate(B, op, OuterRaceSpall(2e-3, 1.25e-3), "2dof", 12000, 0.5)
    period = np.diff(sim.events.t_entry)
    t_mid = 0.5 * (sim.events.t_entry[1:] + sim.events.t_entry[:-1])
    rpm_mid = 1000 + 1000 * t_mid
    np.testing.assert_allclose(period, 1 / fault_frequencies(B, 1).bpfo / rpm_mid, rtol=0.02)


def test_sensor_noise_has_the_requested_snr():
    clean = simulate(B, OperatingPoint(1000, F_R), OuterRaceSpall(2e-3, 1.25e-3), "4dof",
                     48000, 0.2)
    noisy = simulate(B, OperatingPoint(1000, F_R), OuterRaceSpall(2e-3, 1.25e-3), "4dof",
                     48000, 0.2, snr_db=10.0)
    x, y = clean.signal.channel("acc_y"), noisy.signal.channel("acc_y")
    snr = 10 * np.log10(np.var(x) / np.var(y - x))
    assert snr == pytest.approx(10.0, abs=0.3)
    np.testing.assert_array_equal(clean.signal.channel("disp_ys"),
                                  noisy.signal.channel("disp_ys"))   # noise on accel only


def test_warns_when_fs_cannot_resolve_the_spall():
    sim = simulate(B, OperatingPoint(1000, F_R), OuterRaceSpall(0.6e-3, 1.25e-3), "2dof",
                   1200, 0.2)
    assert any("cannot resolve the spall" in w for w in sim.warnings)
    ok = simulate(B, OperatingPoint(1000, F_R), OuterRaceSpall(0.6e-3, 1.25e-3), "2dof",
                  48000, 0.05)
    assert not any("resolve" in w for w in ok.warnings)


def test_record_and_metadata_show_every_default():
    sim = simulate(B, OperatingPoint(1000, F_R), None, "tehl-5dof", 12000, 0.02)
    md = sim.signal.metadata
    assert md["rpm"] == 1000 and md["model"] == "tehl-5dof"
    rec = sim.to_dict()
    for key in ("wall_s", "n_steps", "internal_step_s", "bpfo_hz", "events", "params",
                "contact_law", "decimation", "seed", "film", "load_path", "operating_point"):
        assert key in rec
    assert rec["film"] == "formula" and rec["contact_law"]["film_offset_m"] > 0
    assert sim.internal_step_s <= 1e-6 and sim.n_steps > 0.02 / 1e-6


def test_user_errors():
    op = OperatingPoint(1000, F_R)
    with pytest.raises(UnknownNameError, match="dry-5dof"):
        simulate(B, op, None, "dry5dof")
    with pytest.raises(ParameterError, match="below"):
        simulate(B, op, OuterRaceSpall(20e-3, 1e-3), "2dof")
    with pytest.raises(ParameterError):
        OperatingPoint(-5, F_R)
    with pytest.raises(ParameterError):
        OperatingPoint(1000, 0.0)
    with pytest.raises(ParameterError):
        OperatingPoint(1000, F_R, slip=0.5)
    with pytest.raises(ParameterError):
        simulate(B, op, None, "2dof", duration=-1)
    with pytest.raises(ParameterError):
        simulate(B, op, None, "2dof", units="mm/s")


def test_progress_and_cancel():
    seen = []
    simulate(B, OperatingPoint(1000, F_R), None, "2dof", 12000, 0.2,
             progress=lambda f, m: seen.append(f))
    assert seen[0] == 0.0 and seen[-1] == 1.0 and seen == sorted(seen)
    ev = threading.Event()
    ev.set()
    with pytest.raises(Cancelled):
        simulate(B, OperatingPoint(1000, F_R), None, "2dof", 12000, 0.2, cancel=ev)


def test_save_opens_with_the_io_readers(tmp_path):
    from bearingdx.io import read_signal
    from bearingdx.io.hdf5 import read_extra

    sim = simulate(B, OperatingPoint(1000, F_R), OuterRaceSpall(2e-3, 1.25e-3), "4dof", 48000,
                   0.05)
    path = sim.save(tmp_path / "s.h5")
    sig = read_signal(path)
    assert sig.channels == sim.signal.channels and sig.fs == 48000 and sig.rpm == 1000
    np.testing.assert_array_equal(sig.channel("acc_y"), sim.signal.channel("acc_y"))
    ex = read_extra(path)
    np.testing.assert_array_equal(ex["t_entry_s"], sim.events.t_entry)
    np.testing.assert_array_equal(ex["t_exit_s"], sim.events.t_exit)


@pytest.mark.parametrize("length", [2e-3, 4.2e-3])
def test_geometric_spall_that_loses_contact_regains_it_at_t_recontact(length):
    """Massless balls: a deep geometric spall unloads the ball; the force returns where the
    path rises back to the quasi-static approach (Events.t_recontact), which the model's
    exit impulse follows - not the physical mid-spall strike (physics.md section 2)."""
    sim, F, _ = _first_pass_force(OuterRaceSpall(length, 1.25e-3))
    dt = sim.forces.dt
    ev = sim.events
    assert np.isfinite(ev.t_recontact[0]) and ev.t_recontact[0] > ev.t_exit[0]
    i_a = int(ev.t_entry[0] / dt)
    i0 = i_a + np.argmax(F[i_a:] == 0.0)
    i1 = i0 + np.argmax(F[i0:] > 0.0)
    span = ev.t_recontact[0] - ev.t_entry[0]
    assert abs(i1 * dt - ev.t_recontact[0]) < 0.02 * span
    # the approach with the ball unloaded exceeds the loaded Hertz approach (Q_max ~ 256 N)
    assert 9e-6 < ev.approach < 2e-5


def test_contact_argument_accepts_a_representation_or_a_law():
    from bearingdx.contact import contact_representation
    from bearingdx.dynamics import ContactLaw, dry_contact_law

    op = OperatingPoint(1000, F_R)
    d = OuterRaceSpall(2e-3, 1.25e-3)
    default = simulate(B, op, d, "tehl-5dof", 12000, 0.05)
    rep = contact_representation(B, 1000, F_R, film="formula")
    given = simulate(B, op, d, "tehl-5dof", 12000, 0.05, contact=rep)
    np.testing.assert_array_equal(default.signal.samples, given.signal.samples)
    # a dry law given to tehl-5dof reproduces dry-5dof exactly
    dry = simulate(B, op, d, "dry-5dof", 12000, 0.05)
    law = simulate(B, op, d, "tehl-5dof", 12000, 0.05, contact=dry_contact_law(B))
    np.testing.assert_array_equal(dry.signal.samples, law.signal.samples)
    # a stiffer, clearance-free law: smaller static approach
    stiff = simulate(B, op, None, "dry-5dof", 12000, 0.02,
                     contact=ContactLaw(4 * dry_contact_law(B).K_contact))
    soft = simulate(B, op, None, "dry-5dof", 12000, 0.02)
    rel = lambda s: s.final_state[1] - s.final_state[3]  # noqa: E731
    assert rel(stiff) < 0.5 * rel(soft)


def test_inner_race_spall_shows_bpfi_with_shaft_rate_sidebands():
    sim = simulate(B, OperatingPoint(1500, F_R), InnerRaceSpall(1e-3, 0.2e-3), "tehl-5dof",
                   48000, 0.5)
    ff = fault_frequencies(B, 1500)
    f, S = squared_envelope_spectrum(sim.signal.channel("acc_y"), 48000)
    m = (f > 0.7 * ff.bpfi) & (f < 1.3 * ff.bpfi)
    assert abs(f[m][np.argmax(S[m])] / ff.bpfi - 1) < 0.01
    floor = np.median(S[(f > 20) & (f < 500)])
    for line in (ff.bpfi - ff.fr, ff.bpfi + ff.fr, ff.fr):   # load-zone modulation
        assert S[np.abs(f - line) < 1.0].max() > 5 * floor


def test_geometric_bottoming_exit_where_the_ball_leaves_the_bottom():
    """A shallow (5 um) 1.5 mm spall is 'bottoming' (x_b = 0.2 mm) and keeps contact: the
    force's kink - the largest jump of its rise rate - sits x_b before the trailing edge."""
    d = OuterRaceSpall(1.5e-3, 5e-6)
    assert d.regime(B) == "bottoming"
    sim, F, F_h = _first_pass_force(d)
    dt = sim.forces.dt
    ev = sim.events
    assert np.isnan(ev.t_loss[0])                        # contact kept
    i_a = np.argmax(np.abs(F - F_h) > 1e-6 * F_h.max())
    trailing = 2 * math.asin(0.75e-3 / B.outer_race_radius) / cage_angular_speed(B, 1000)
    w0, w1 = int(i_a + 0.5 * trailing / dt), int(i_a + 1.1 * trailing / dt)
    i_c = w0 + 1 + int(np.argmax(np.diff(F, 2)[w0:w1]))
    t_a, t_c = ev.t_entry[0], ev.t_exit[0]
    assert abs(i_a * dt - t_a) <= 2 * dt
    assert abs((i_c - i_a) * dt - (t_c - t_a)) <= max(0.02 * (t_c - t_a), dt)


def test_speed_drift_modulates_the_pass_period():
    from bearingdx.simulate import rpm_drift

    prof = rpm_drift(1200, 0.05, period=0.25, seed=1)
    sim = simulate(B, OperatingPoint(1200, F_R, rpm_profile=prof),
                   OuterRaceSpall(2e-3, 1.25e-3), "2dof", 12000, 0.5)
    t = sim.events.t_entry
    period = np.diff(t)
    expect = 1 / (fault_frequencies(B, 1).bpfo * prof(0.5 * (t[1:] + t[:-1])))
    np.testing.assert_allclose(period, expect, rtol=0.005)
    assert period.max() / period.min() > 1.08          # +-5 % speed: ~10 % period swing


def test_impulse_intervals_end_at_recontact_where_contact_is_lost():
    from bearingdx.simulate import Events

    ev = Events(np.array([0.0, 0.01, 0.02]), np.array([1e-3, 0.011, 0.021]),
                np.array([0, 1, 2]), "contact-loss", np.array([0.3e-3, np.nan, 0.0203]),
                np.array([1.4e-3, np.nan, 0.0214]))
    # re-contact where the path lost contact, else the exit kink
    assert ev.impulse_intervals == pytest.approx([1.4e-3, 1e-3, 1.4e-3])
    assert ev.impulse_interval == pytest.approx(1.4e-3)
    kept = Events(np.array([0.0]), np.array([1e-3]), np.array([0]))
    assert kept.impulse_intervals == pytest.approx([1e-3])
    assert np.isnan(Events(np.array([]), np.array([]), np.array([])).impulse_interval)
