"""The HTML report is self-contained: inline SVG plots, no external references, no scripts."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from bearingdx.analysis import analyze
from bearingdx.bearings import get_bearing
from bearingdx.report import minmax_decimate, render_report, svg_plot, write_report


@pytest.fixture(scope="module")
def result():
    from bearingdx.defects import OuterRaceSpall
    from bearingdx.simulate import OperatingPoint, simulate

    b = get_bearing("paper-6205")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(b, OperatingPoint(1200, 500, slip=0.01), OuterRaceSpall(2.5e-3, 1.25e-3),
                       fs=48000, duration=0.6, seed=2, snr_db=15)
    return analyze(sim.signal, bearing=b, rpm=1200)


def test_report_is_self_contained(result, tmp_path):
    out = tmp_path / "r.html"
    write_report(result, out)
    text = out.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    # no external resource of any kind
    assert not re.search(r'(src|href)\s*=\s*["\']?\s*(https?:)?//', text, re.I)
    assert not re.search(r"<(script|link|iframe|img)\b", text, re.I)
    assert "url(http" not in text and "@import" not in text
    # the plots are there: signal, SES, synchronous average, kurtogram
    assert text.count("<svg") >= 4
    assert "Squared envelope spectrum" in text and "Kurtogram" in text
    assert "BPFO" in text
    d = result.to_dict()
    if d["spall"]["resolvable"]:
        assert f"{d['spall']['length_mm']:.3f}" in text
    assert "Theoretical value (Hz)" in text  # Table 5 form


def test_svg_plot_keeps_peaks_when_decimating():
    t = np.arange(100000) / 1000.0
    y = np.zeros_like(t)
    y[54321] = 7.0
    td, yd = minmax_decimate(t, y, 500)
    assert td.size <= 1000 and yd.max() == 7.0
    svg = svg_plot([{"x": t, "y": y, "label": "x"}], xlabel="t", ylabel="y",
                   vlines=[{"x": 50.0, "label": "A"}])
    assert svg.startswith("<svg") and "polyline" in svg and ">A<" in svg


def test_report_of_an_unsized_record():
    x = np.random.default_rng(1).standard_normal(24000)
    r = analyze(x, fs=12000.0, rpm=1500.0, bearing="cwru-de-6205")
    text = render_report(r)
    assert "not sized" in text.lower() or "below resolution" in text.lower()


def test_spall_verdict_says_why_before_below_resolution():
    from bearingdx.report import spall_verdict

    sized = {"resolvable": True, "length_mm": 2.0551, "uncertainty_mm": 0.1004,
             "method": "model-calibrated", "regime": "contact-loss", "notes": []}
    assert spall_verdict(sized) == "L = 2.055 +- 0.100 mm (model-calibrated, contact-loss regime)"
    small = {"resolvable": False, "length_mm": None, "min_resolvable_mm": 0.7712,
             "regime": "contact-loss", "notes": ["entry-exit interval 0.1 ms is below 3 samples"]}
    assert spall_verdict(small) == ("below resolution (smallest resolvable here ~0.77 mm, "
                                    "contact-loss regime)")
    # a refusal (ambiguous record) is not presented as a small spall
    refused = dict(small, notes=["no separate entry event was found",
                                 "not sized: the odd and even passes time different exits"])
    v = spall_verdict(refused)
    assert v.startswith("not sized: the odd and even passes time different exits")
    assert "below resolution" not in v and "~0.77 mm" in v
    assert spall_verdict({"resolvable": False, "notes": ["no fault"]}) == "not sized (no fault)"
