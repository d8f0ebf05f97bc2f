"""End-to-end GUI flows (offscreen): open -> detect -> drag C -> size changes; session
round trip; corrupt file; simulate with progress and cancel; TEHL fields."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from _gui_helpers import FS, RPM, click, double_impact_record, drag, write_record
from PySide6 import QtCore, QtGui

from bearingdx.gui import backend

has_io = backend.feature("io")[0]
has_detectors = backend.feature("detectors")[0]
has_sizing = backend.feature("sizing")[0]
has_simulate = backend.feature("simulate")[0]
has_tehl = backend.feature("tehl")[0]
has_kurtogram = backend.feature("kurtogram")[0]

needs_io = pytest.mark.skipif(not has_io, reason="bearingdx.io not available")
needs_detect = pytest.mark.skipif(not (has_io and has_detectors and has_sizing),
                                  reason="bearingdx.detectors / sizing not available")


def _contact_loss_length_mm(dt: float, omega_c: float, race_radius: float, ball_radius: float,
                            delta: float) -> float:
    """docs/physics/double-impact.md: the ball re-contacts e = sqrt(2 r_b delta - delta^2)
    before the trailing edge, so omega_c dt = 2 asin(L / (2 r_o)) (L - e) / L (L/2 > e)."""
    from scipy.optimize import brentq

    e = math.sqrt(2 * ball_radius * delta - delta**2)
    theta = omega_c * dt
    return brentq(lambda L: 2 * math.asin(L / (2 * race_radius)) * (L - e) / L - theta,
                  2 * e, 2 * race_radius * 0.99) * 1e3


@needs_detect
def test_a_detector_that_resolves_no_entry_shows_its_bound(window, qtbot, tmp_path, errors):
    # a 0.1 ms double impact: the robust detector finds the exits but no entry its entry band
    # resolves, so there are no picks; the result is "not sized" with the length of the
    # shortest interval the detector resolves (longer than three samples), not nothing
    path, _ = write_record(tmp_path, duration=0.4, dt=1e-4)
    assert window.open_file(path)
    assert window.picking_panel.select_detector("robust")
    window.detect()
    assert window.session.picks == [] and not errors
    dt_res = window.session.detector_dt_resolution_s
    assert dt_res > 3 / FS
    r = window.sizing
    assert r is not None and r["resolvable"] is False and r["length_mm"] is None
    sampled = backend.size_from_estimate(math.nan, None, None, [], window.session.parameters,
                                         FS, RPM)["min_resolvable_mm"]
    assert r["min_resolvable_mm"] > sampled
    assert f"{r['min_resolvable_mm']:.2f} mm" in window.results_panel.size.text()


@needs_detect
def test_open_detect_drag_exit_marker_changes_size(window, qtbot, tmp_path, errors):
    path, rec = write_record(tmp_path, duration=0.4)
    window.show()
    qtbot.waitExposed(window)
    assert window.open_file(path)
    assert not errors
    assert window.params_panel.rpm.value() == pytest.approx(RPM)   # prefilled from the file
    assert window.picking_panel.select_detector("robust")
    window.detect()
    picks = window.session.picks
    # every true pass found, each exit within 0.1 ms of the truth
    assert len(picks) == pytest.approx(rec.t_exit.size, abs=1)
    exits = np.array([c for _, c in picks])
    nearest = np.min(np.abs(exits[:, None] - rec.t_exit[None, :]), axis=1)
    assert np.median(nearest) < 1e-4
    assert window.picking_panel.table.rowCount() == len(picks)
    before = dict(window.sizing)
    assert before["resolvable"] and before["length_mm"] > 0
    # untouched picks: sized from the detector's own estimate, as analyze() would
    assert before["interval_source"] == "detector estimate"
    assert before["dt_s"] == pytest.approx(window.session.detector_dt_s)
    # with the detector's onset ambiguity in its uncertainty, shown in the budget
    assert before["uncertainty_components_mm"]["onset"] > 0
    assert "onset" in window.results_panel.details.text()
    bpfo = 1 / window.session.pass_period_s if window.session.pass_period_s else None
    per_pass = backend.size_from_picks(picks, window.session.parameters, FS, RPM,
                                       x=window.x, measured_bpfo_hz=bpfo)

    # drag the C marker of the pass with the shortest interval 0.3 ms to the right
    dts = window.session.intervals()
    i = int(np.argmin(dts))
    a, c = picks[i]
    window.time_view.zoom_to(a - 1e-3, c + 1.5e-3)
    qtbot.wait(20)
    drag(qtbot, window.time_view.detail, c, c + 3e-4)
    a2, c2 = window.session.picks[i]
    assert a2 == a                                    # A untouched
    px = (2.8e-3 + 1.5e-3) / window.time_view.detail.plotItem.vb.width()
    assert c2 - c == pytest.approx(3e-4, abs=3 * px)  # moved by the drag, to a few pixels
    after = window.sizing
    # edited picks: sized from the median of the per-pass intervals, which the drag raised
    assert after["interval_source"] == "median of the per-pass picks"
    assert after["length_mm"] != before["length_mm"]
    assert after["length_mm"] > per_pass["length_mm"]  # longer interval -> longer spall
    new_dt = float(np.median(window.session.intervals()))
    assert after["dt_s"] == pytest.approx(new_dt)
    assert after["regime"] == "contact-loss"          # the load sets the ball's deflection
    from bearingdx.spall import recontact_deflection

    p = window.session.parameters
    b = p.resolved_bearing()
    # the size is the median interval mapped by the contact-loss geometry
    assert after["length_mm"] == pytest.approx(_contact_loss_length_mm(
        after["dt_s"], after["omega_cage_rad_s"], b.outer_race_radius, b.ball_diameter / 2,
        recontact_deflection(b, p.load_n)), rel=1e-6)
    assert f"{after['length_mm']:.3f}" in window.live_result.text()
    assert window.picking_panel.table.item(i, 2).text() == f"{c2:.6f}"

    # undo restores the exact previous pick and size; redo re-applies the drag
    window.undo_stack.undo()
    assert window.session.picks[i] == (a, c)
    assert window.sizing["length_mm"] == pytest.approx(before["length_mm"])
    window.undo_stack.redo()
    assert window.session.picks[i] == (a2, c2)
    assert not errors


@needs_detect
def test_add_by_click_delete_and_snap(window, qtbot, tmp_path, errors):
    sig, rec = double_impact_record(duration=0.2)
    window.show()
    qtbot.waitExposed(window)
    window.set_signal(sig, None)
    a_true, c_true = float(rec.t_entry[1]), float(rec.t_exit[1])
    window.time_view.zoom_to(a_true - 2e-3, c_true + 2e-3)
    qtbot.wait(20)
    window.picking_panel.add_mode.setChecked(True)
    # click 0.1 ms after the true entry: a pass starts there with a default interval
    click(qtbot, window.time_view.detail, a_true + 1e-4, 0.0)
    assert len(window.session.picks) == 1
    a, c = window.session.picks[0]
    px = 6e-3 / window.time_view.detail.plotItem.vb.width()
    assert a == pytest.approx(a_true + 1e-4, abs=2 * px)
    assert c > a
    # snap: C to the largest |x| near it, which is the exit impulse's first peak
    window.set_picks([(a, c_true + 5e-5)])
    window._select_pass(0)
    window.snap_selected()
    a_s, c_s = window.session.picks[0]
    x = window.x
    lo, hi = int((c_true - 2e-4) * FS), int((c_true + 4e-4) * FS)
    assert c_s == pytest.approx((lo + np.argmax(np.abs(x[lo:hi] - np.median(x[lo:hi])))) / FS,
                                abs=1 / FS)
    assert abs(c_s - c_true) < 3e-4
    window.delete_selected()
    assert window.session.picks == []
    window.undo_stack.undo()
    assert len(window.session.picks) == 1
    assert not errors


@needs_detect
def test_session_save_and_reopen_restores_picks_and_result(window, qtbot, tmp_path, settings,
                                                           errors):
    from bearingdx.gui.mainwindow import MainWindow

    path, _ = write_record(tmp_path, duration=0.3)
    assert window.open_file(path)
    window.params_panel.load.edit.setText("750")
    window.params_panel.load.commit()
    window.params_panel.depth.edit.setText("0.3")
    window.params_panel.depth.commit()
    window.picking_panel.select_detector("robust")
    window.detect()
    picks = list(window.session.picks)
    # one hand edit on top of the detection
    window.set_picks([picks[0]] + [(a, c + 1e-5) for a, c in picks[1:]], "edit")
    saved = window.save_session(tmp_path / "s.bdxs.h5")
    result = dict(window.sizing)

    other = MainWindow(settings=settings, autosave=False)
    qtbot.addWidget(other)
    assert other.open_session(saved)
    assert other.session.picks == window.session.picks           # exact floats
    assert other.session.parameters == window.session.parameters
    assert other.session.parameters.load_n == 750.0
    assert other.session.parameters.spall_depth_m == pytest.approx(0.3e-3)
    assert other.session.detector == "robust"
    assert other.sizing["length_mm"] == pytest.approx(result["length_mm"], rel=1e-12)
    assert other.sizing["regime"] == result["regime"]
    assert other.picking_panel.table.rowCount() == len(picks)
    assert other.time_view.lines and len(other.time_view.lines) == len(picks)
    other.close()
    assert not errors


@needs_io
def test_corrupt_file_shows_error_and_window_keeps_working(window, tmp_path, errors):
    bad = tmp_path / "broken.h5"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00garbage" * 50)   # HDF5 magic, then junk
    assert not window.open_file(bad)
    assert len(errors) == 1 and "broken.h5" in errors[0]
    assert window.signal is None
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert not window.open_file(empty)
    assert len(errors) == 2 and "empty.csv" in errors[1]
    good, _ = write_record(tmp_path, duration=0.1)
    assert window.open_file(good)                  # still works after the errors
    assert window.signal is not None and window.signal.fs == FS
    assert len(errors) == 2


@needs_io
def test_actions_without_a_file_explain_instead_of_crashing(window, errors):
    window._guarded(window.detect)
    window._guarded(window.simulate_reference)
    window._guarded(window.snap_selected)
    assert len(errors) == 3
    assert "open a signal first" in errors[0]


def _wait_job(qtbot, window, timeout=120000):
    qtbot.waitUntil(lambda: window.job is None, timeout=timeout)


@pytest.mark.skipif(not (has_simulate and backend.feature("ses")[0]),
                    reason="bearingdx.simulate not available")
def test_simulate_reference_progress_then_cancel(window, qtbot, errors):
    sig, _ = double_impact_record(duration=0.5)
    window.set_signal(sig, None)
    seen: list[float] = []
    job = window.simulate_reference(duration=60.0)
    job.progress.connect(lambda f, m: seen.append(f))
    assert window.progress.isVisibleTo(window) and window.cancel_button.isVisibleTo(window)
    assert not window.act_simulate.isEnabled()            # one job at a time
    qtbot.waitUntil(lambda: any(f > 0.05 for f in seen), timeout=120000)
    window.cancel_button.click()
    _wait_job(qtbot, window)
    assert job.outcome == "cancelled", (job.outcome, job.result)
    assert window.reference is None
    assert seen == sorted(seen) and max(seen) < 1.0       # monotone, stopped early
    assert not window.progress.isVisibleTo(window)
    assert window.act_simulate.isEnabled()
    assert not errors

    # a short complete run: the reference SES overlays the measured one
    job = window.simulate_reference(duration=1.0)
    _wait_job(qtbot, window)
    assert job.outcome == "finished", job.result
    ref = window.reference
    assert ref.fs == FS and ref.n_samples == pytest.approx(FS * 1.0, abs=1)
    f, s = window.spectrum_view.reference.getData()
    assert f is not None and len(f) > 10
    assert window.ref_spectrum is not None
    assert not errors


@pytest.mark.skipif(not has_tehl, reason="bearingdx.reynolds.solve_ehl not available")
def test_tehl_contact_fields_as_images(window, qtbot, errors):
    from bearingdx.hertz import hertz_contact, load_distribution

    sig, _ = double_impact_record(duration=0.1)
    window.set_signal(sig, None)
    job = window.tehl_contact()
    _wait_job(qtbot, window, timeout=240000)
    assert job.outcome == "finished", job.result
    f = window.tehl
    p = window.session.parameters
    b = p.resolved_bearing()
    Q = load_distribution(b, p.load_n, T_inner=p.t_inner_k, T_outer=p.t_outer_k).Q_max
    hz = hertz_contact(b, "outer", Q, p.t_outer_k)
    # EHL pressure peaks near the Hertz maximum (spike aside) and integrates to the load
    assert f.summary["integrated_load_n"] == pytest.approx(Q, rel=0.02)
    assert 0.8 * hz.p_max < f.summary["p_max_pa"] < 1.6 * hz.p_max
    img = window.tehl_view.images["p"].image
    assert img is not None and img.shape == f.p.T.shape
    assert np.nanmax(img) == pytest.approx(f.summary["p_max_pa"] * 1e-9, rel=1e-6)
    assert window.tehl_view.images["T"].image is not None        # thermal solve
    assert "GPa" in window.tehl_view.summary.text()
    assert not errors


def test_worker_reports_progress_in_order_and_cancels(window, qtbot, errors):
    """The job machinery itself, with a backend-like function checking its cancel event."""
    import time

    from bearingdx.progress import check_cancel

    def work(progress, cancel):
        for i in range(1000):
            check_cancel(cancel)
            progress(i / 1000, f"step {i}")
            time.sleep(0.002)
        return "done"

    seen: list[float] = []
    job = window.start_job("test job", work, lambda r: seen.append(-1.0))
    job.progress.connect(lambda f, m: seen.append(f))
    qtbot.waitUntil(lambda: len(seen) > 5, timeout=20000)
    window.cancel_job()
    _wait_job(qtbot, window, 20000)
    assert job.outcome == "cancelled" and -1.0 not in seen
    assert seen == sorted(seen)
    # failures become a dialog, never an exception in the GUI thread
    window.start_job("failing job", lambda p, c: 1 / 0, lambda r: None)
    _wait_job(qtbot, window, 20000)
    assert errors and "ZeroDivisionError" in errors[-1]


@pytest.mark.skipif(not (has_io and has_kurtogram), reason="bearingdx.kurtogram not available")
def test_kurtogram_click_chooses_the_band(window, qtbot, errors):
    sig, _ = double_impact_record(duration=0.3)
    window.show()
    qtbot.waitExposed(window)
    window.set_signal(sig, None)
    window.compute_kurtogram()
    kg = window.kurtogram
    assert window.session.processing.band == (kg.best.low, kg.best.high)
    qtbot.wait(20)
    # click the middle of row 2 (level 1: bands fs/8 wide), third band
    row = 2
    nb = kg.rows[row].size
    j = min(2, nb - 1)
    fx = (j + 0.5) * (FS / 2) / nb
    click(qtbot, window.kurtogram_view.plot, fx, row + 0.5)
    lo, hi = window.session.processing.band
    assert (lo, hi) == pytest.approx((j * FS / 2 / nb, (j + 1) * FS / 2 / nb))
    assert window.ensure_spectrum().band == pytest.approx((lo, hi))
    assert not errors


@needs_io
def test_export_json_and_png(window, tmp_path, errors):
    from PySide6 import QtGui

    path, _ = write_record(tmp_path, duration=0.1)
    window.open_file(path)
    window.add_pass(0.01, 0.0106)
    out = window.export_json(tmp_path / "out.json")
    d = json.loads(out.read_text())
    assert d["picks"]["t_entry_s"] == [0.01] and d["picks"]["t_exit_s"] == [0.0106]
    assert d["fault_frequencies_hz"]["bpfo"] == pytest.approx(59.54, abs=0.01)  # paper Table 5
    assert d["file_info"]["fs_hz"] == FS
    for i in range(window.tabs.count()):
        window.tabs.setCurrentIndex(i)
        png = window.export_png(tmp_path / f"view{i}.png")
        img = QtGui.QImage(str(png))
        assert not img.isNull() and img.width() >= 300
    assert not errors


@needs_io
def test_drop_a_file_opens_it(window, tmp_path, errors):
    path, _ = write_record(tmp_path, duration=0.1)
    mime = QtCore.QMimeData()
    mime.setUrls([QtCore.QUrl.fromLocalFile(str(path))])
    ev = QtGui.QDropEvent(QtCore.QPointF(10, 10), QtCore.Qt.DropAction.CopyAction, mime,
                          QtCore.Qt.MouseButton.NoButton, QtCore.Qt.KeyboardModifier.NoModifier)
    window.dropEvent(ev)
    assert window.session.source == str(path)
    assert not errors


@pytest.mark.skipif(not all(backend.feature(f)[0] for f in ("ses", "cpw", "med")),
                    reason="bearingdx.preprocess / envelope not available")
def test_cpw_and_med_toggles_feed_the_envelope_spectrum(window, errors):
    from bearingdx.envelope import squared_envelope_spectrum
    from bearingdx.preprocess import cepstrum_prewhiten, med

    sig, _ = double_impact_record(duration=0.3)
    window.set_signal(sig, None)
    x = sig.channel(0)
    fmax = window._ses_fmax()
    window.processing_panel.cpw.setChecked(True)
    assert window.session.processing.cpw
    ref = squared_envelope_spectrum(cepstrum_prewhiten(x), FS, None, max_freq=fmax)
    np.testing.assert_allclose(window.ensure_spectrum().s, ref.amplitude, rtol=1e-10)
    assert "CPW" in window.spectrum_view.note.text()
    window.processing_panel.med.setChecked(True)
    ref = squared_envelope_spectrum(med(cepstrum_prewhiten(x)).output, FS, None,
                                    max_freq=fmax)
    np.testing.assert_allclose(window.ensure_spectrum().s, ref.amplitude, rtol=1e-10)
    assert not errors


@needs_detect
def test_session_of_untouched_detections_keeps_the_detector_estimate(window, qtbot, tmp_path,
                                                                      settings, errors):
    from bearingdx.gui.mainwindow import MainWindow

    path, _ = write_record(tmp_path, duration=0.3)
    window.open_file(path)
    window.picking_panel.select_detector("robust")
    window.detect()
    assert window.sizing["interval_source"] == "detector estimate"
    saved = window.save_session(tmp_path / "d.bdxs.h5")
    other = MainWindow(settings=settings, autosave=False)
    qtbot.addWidget(other)
    other.open_session(saved)
    assert other.sizing["interval_source"] == "detector estimate"
    assert other.sizing["length_mm"] == window.sizing["length_mm"]
    other.close()
    assert not errors
