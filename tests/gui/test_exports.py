"""HTML report and Rerun recording exported from the window (through bearingdx.analysis with
the current picks as manual detections), and the CLI entry points of the GUI."""

from __future__ import annotations

import numpy as np
import pytest
from _gui_helpers import write_record

from bearingdx.gui import backend

has_report = all(backend.feature(f)[0] for f in ("io", "analysis", "report", "detectors"))
has_rrd = all(backend.feature(f)[0] for f in ("io", "analysis", "rerun", "detectors"))


def _picked_window(window, tmp_path, edit: bool = True):
    path, rec = write_record(tmp_path, duration=0.4)
    assert window.open_file(path)
    window.picking_panel.select_detector("robust")
    window.detect()
    assert window.session.picks
    if edit:   # one hand edit: the picks then enter analyze() as manual detections
        (a, c), *rest = window.session.picks
        window.set_picks([(a, c + 2e-5)] + rest)
    return rec


@pytest.mark.skipif(not has_report, reason="bearingdx.report / analysis not available")
def test_export_html_report_uses_the_current_picks(window, qtbot, tmp_path, errors):
    _picked_window(window, tmp_path)
    n = len(window.session.picks)
    out = tmp_path / "report.html"
    job = window.export_html(out)
    qtbot.waitUntil(lambda: window.job is None, timeout=240000)
    assert job.outcome == "finished", job.result
    result = job.result
    assert result.options["detector"] == "manual"             # the GUI's picks, not a rerun
    assert result.detections.t_exit[0] == pytest.approx(window.session.picks[0][1])
    assert result.detections.n_passes == n
    # the same picks give the same interval; the cage speed may come from another measured
    # BPFO (analyze: the envelope-spectrum line; the window: the detector's pass period), so
    # the lengths agree to the slip-level difference of the two speed estimates
    assert result.spall.dt == pytest.approx(window.sizing["dt_s"], rel=1e-12)
    ratio = result.spall.omega_cage / window.sizing["omega_cage_rad_s"]
    assert abs(ratio - 1) < 0.02
    # both size with the contact-loss exit of the window's load: the window's interval
    # mapped at analyze's cage speed is analyze's length
    from bearingdx.sizing import length_for
    from bearingdx.spall import recontact_deflection

    p = window.session.parameters
    b = p.resolved_bearing()
    assert result.options["load_n"] == p.load_n
    assert result.spall.regime == window.sizing["regime"] == "contact-loss"
    expected, _ = length_for(window.sizing["dt_s"], result.spall.omega_cage, b, None,
                             "contact-loss", deflection=recontact_deflection(b, p.load_n))
    assert result.spall.length == pytest.approx(expected, rel=1e-9)
    text = out.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:500].lower()
    assert not errors


@pytest.mark.skipif(not has_rrd, reason="bearingdx.rerun_log / analysis not available")
def test_export_rrd_is_readable(window, qtbot, tmp_path, errors):
    from rerun.chunk import RrdReader

    _picked_window(window, tmp_path)
    out = tmp_path / "out.rrd"
    job = window.export_rrd(out)
    qtbot.waitUntil(lambda: window.job is None, timeout=240000)
    assert job.outcome == "finished", job.result
    summary = str(RrdReader(str(out)).store().summary())
    assert summary
    assert not errors


def test_cli_gui_and_no_arguments_open_the_window(monkeypatch, tmp_path):
    import bearingdx.gui.app as app
    from bearingdx.cli.main import main

    calls = []
    monkeypatch.setattr(app, "run", lambda file=None, demo=False: calls.append(file) or 0)
    assert main(["gui", str(tmp_path / "x.h5")]) == 0
    assert main([]) == 0
    assert calls == [str(tmp_path / "x.h5"), None]


def test_cli_demo_with_display_opens_the_window_on_the_sample(monkeypatch, tmp_path):
    import bearingdx.gui.app as app
    from bearingdx.cli.main import main

    path, _ = write_record(tmp_path, name="outer-0.6mm-1000rpm.h5", duration=0.1)
    monkeypatch.setenv("BEARINGDX_SAMPLES", str(tmp_path))
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")
    calls = []
    monkeypatch.setattr(app, "run", lambda file=None, demo=False: calls.append(file) or 0)
    assert main(["demo"]) == 0
    assert calls == [path]


@pytest.mark.skipif(not (has_report and backend.feature("simulate")[0]),
                    reason="bearingdx.analysis / simulate not available")
def test_model_calibrated_size_and_its_curve(window, qtbot, tmp_path, errors):
    _picked_window(window, tmp_path)
    # the panel's calibration settings reach the analysis and are shown with its result
    window.params_panel.cal_replicates.setValue(2)
    window.params_panel.cal_seed.setValue(1234)
    p = window.session.parameters
    assert (p.calibration_replicates, p.calibration_seed) == (2, 1234)
    job = window.calibrate()
    qtbot.waitUntil(lambda: window.job is None, timeout=600000)
    assert job.outcome == "finished", job.result
    opts = job.result.options
    assert (opts["calibration_replicates"], opts["calibration_seed"]) == (2, 1234)
    assert "2 simulated runs / size, seed 1234" in window.results_panel.calibrated.text()
    sp = job.result.spall
    assert sp.method == "model-calibrated" or "did not bracket" in " ".join(sp.notes)
    curve = sp.calibration
    assert curve and len(curve["lengths_mm"]) >= 6
    x, y = window.curve_view.curves["calibrated"].getData()
    np.testing.assert_allclose(x, curve["lengths_mm"])
    finite = [v for v in curve["dt_s"] if v is not None]
    assert np.nanmax(y) == pytest.approx(1e3 * max(finite))
    assert "mm" in window.results_panel.calibrated.text()
    # a later edit of the picks marks the calibrated size as stale, never silently reused
    a, c = window.session.picks[0]
    window.set_picks([(a, c + 1e-4)] + window.session.picks[1:])
    assert "picks changed since" in window.results_panel.calibrated.text()
    assert not errors
