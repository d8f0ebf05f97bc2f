"""Self-contained HTML report of an analysis: inline SVG plots, no external assets, no
scripts; opens offline in any browser.

Plots are hand-built SVG (polylines, rects): no matplotlib. Long signals are reduced to a
min/max envelope per pixel column so the peaks survive.
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .atomic import atomic_write_text

W, H = 860, 220
PAD_L, PAD_R, PAD_T, PAD_B = 62, 12, 12, 34
COLORS = ("#1f5fa8", "#c0392b", "#2e8b57", "#8e44ad", "#d35400", "#7f8c8d")


def _esc(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-"
        return f"{v:.{digits}g}"
    return str(v)


def minmax_decimate(t: np.ndarray, y: np.ndarray, n_cols: int = 800
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Reduce (t, y) to at most 2 n_cols points keeping each column's min and max."""
    n = y.size
    if n <= 2 * n_cols:
        return t, y
    edges = np.linspace(0, n, n_cols + 1).astype(int)
    idx = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        seg = y[a:b]
        i, j = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        idx.extend(sorted((i, j)))
    idx = np.asarray(idx)
    return t[idx], y[idx]


def _ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo]
    raw = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(raw))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=raw)
    start = math.ceil(lo / step) * step
    return [start + k * step for k in range(int((hi - start) / step) + 1)]


def svg_plot(series: Sequence[dict[str, Any]], *, xlabel: str, ylabel: str, title: str = "",
             vlines: Sequence[dict[str, Any]] = (), bars: bool = False,
             xlim: tuple[float, float] | None = None, width: int = W, height: int = H) -> str:
    """An inline SVG line (or bar) plot.

    ``series``: dicts with ``x``, ``y`` arrays, optional ``label`` and ``color``;
    ``vlines``: dicts with ``x``, optional ``label``, ``color``, ``dash``.
    """
    xs = [np.asarray(s["x"], dtype=float) for s in series]
    ys = [np.asarray(s["y"], dtype=float) for s in series]
    if xlim is None:
        allx = np.concatenate([x[np.isfinite(x)] for x in xs]) if xs else np.array([0.0, 1.0])
        xlim = (float(allx.min()), float(allx.max())) if allx.size else (0.0, 1.0)
    x0, x1 = xlim
    if x1 <= x0:
        x1 = x0 + 1.0
    sel = [(x >= x0) & (x <= x1) & np.isfinite(y) for x, y in zip(xs, ys, strict=True)]
    yy = np.concatenate([y[m] for y, m in zip(ys, sel, strict=True)]) if ys else np.zeros(1)
    y0, y1 = (float(yy.min()), float(yy.max())) if yy.size else (0.0, 1.0)
    if bars:
        y0 = min(0.0, y0)
    if y1 <= y0:
        y1 = y0 + 1.0
    span = y1 - y0
    y0, y1 = y0 - 0.03 * span * (not bars), y1 + 0.05 * span
    pw, ph = width - PAD_L - PAD_R, height - PAD_T - PAD_B

    def px(v):
        return PAD_L + (np.asarray(v) - x0) / (x1 - x0) * pw

    def py(v):
        return PAD_T + ph - (np.asarray(v) - y0) / (y1 - y0) * ph

    out = [f'<svg width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" role="img" aria-label="{_esc(title)}">',
           f'<rect x="{PAD_L}" y="{PAD_T}" width="{pw}" height="{ph}" fill="#fff" '
           'stroke="#999"/>']
    for tx in _ticks(x0, x1):
        X = float(px(tx))
        out.append(f'<line x1="{X:.1f}" y1="{PAD_T + ph}" x2="{X:.1f}" y2="{PAD_T + ph + 4}" '
                   'stroke="#666"/>')
        out.append(f'<text x="{X:.1f}" y="{PAD_T + ph + 16}" font-size="10" '
                   f'text-anchor="middle">{_fmt(tx, 4)}</text>')
    for ty in _ticks(y0, y1, 4):
        Y = float(py(ty))
        out.append(f'<line x1="{PAD_L - 4}" y1="{Y:.1f}" x2="{PAD_L}" y2="{Y:.1f}" '
                   'stroke="#666"/>')
        out.append(f'<text x="{PAD_L - 6}" y="{Y + 3:.1f}" font-size="10" '
                   f'text-anchor="end">{_fmt(ty, 3)}</text>')
    out.append(f'<text x="{PAD_L + pw / 2}" y="{height - 4}" font-size="11" '
               f'text-anchor="middle">{_esc(xlabel)}</text>')
    out.append(f'<text x="12" y="{PAD_T + ph / 2}" font-size="11" text-anchor="middle" '
               f'transform="rotate(-90 12 {PAD_T + ph / 2})">{_esc(ylabel)}</text>')
    out.append(f'<clipPath id="c{id(series)}"><rect x="{PAD_L}" y="{PAD_T}" width="{pw}" '
               f'height="{ph}"/></clipPath><g clip-path="url(#c{id(series)})">')
    for k, (x, y, m) in enumerate(zip(xs, ys, sel, strict=True)):
        s = series[k]
        color = s.get("color", COLORS[k % len(COLORS)])
        x, y = x[m], y[m]
        if bars:
            base = float(py(0.0))
            for xi, yi in zip(px(x), py(y), strict=True):
                out.append(f'<line x1="{xi:.1f}" y1="{base:.1f}" x2="{xi:.1f}" y2="{yi:.1f}" '
                           f'stroke="{color}" stroke-width="1"/>')
        else:
            x, y = minmax_decimate(x, y)
            pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(px(x), py(y), strict=True))
            out.append(f'<polyline fill="none" stroke="{color}" stroke-width="1" '
                       f'points="{pts}"/>')
    for v in vlines:
        if not (x0 <= v["x"] <= x1):
            continue
        X = float(px(v["x"]))
        dash = ' stroke-dasharray="4,3"' if v.get("dash", True) else ""
        color = v.get("color", "#444")
        out.append(f'<line x1="{X:.1f}" y1="{PAD_T}" x2="{X:.1f}" y2="{PAD_T + ph}" '
                   f'stroke="{color}"{dash}/>')
        if v.get("label"):
            out.append(f'<text x="{X + 2:.1f}" y="{PAD_T + 10}" font-size="9" '
                       f'fill="{color}">{_esc(v["label"])}</text>')
    out.append("</g>")
    for k, s in enumerate(series):
        if s.get("label"):
            color = s.get("color", COLORS[k % len(COLORS)])
            out.append(f'<text x="{PAD_L + pw - 6}" y="{PAD_T + 14 + 12 * k}" font-size="10" '
                       f'text-anchor="end" fill="{color}">{_esc(s["label"])}</text>')
    out.append("</svg>")
    return "\n".join(out)


def svg_heatmap(z: np.ndarray, *, x: np.ndarray, ylabels: Sequence[str], xlabel: str,
                title: str = "", width: int = W, height: int = 240) -> str:
    """Inline SVG heat map (rows top to bottom), e.g. the kurtogram."""
    z = np.asarray(z, dtype=float)
    nr, nc = z.shape
    step = max(1, nc // 256)
    z = z[:, ::step]
    xs = np.asarray(x)[::step]
    nc = z.shape[1]
    pw, ph = width - PAD_L - PAD_R, height - PAD_T - PAD_B
    zmax = float(np.nanmax(z)) if np.isfinite(z).any() and np.nanmax(z) > 0 else 1.0
    cw, rh = pw / nc, ph / nr
    out = [f'<svg width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" role="img" aria-label="{_esc(title)}">']
    for i in range(nr):
        for j in range(nc):
            v = z[i, j] / zmax if np.isfinite(z[i, j]) else 0.0
            v = min(max(v, 0.0), 1.0)
            r, g, b = int(255 * min(1, 2 * v)), int(255 * max(0, 2 * v - 1)), int(80 * (1 - v))
            out.append(f'<rect x="{PAD_L + j * cw:.2f}" y="{PAD_T + i * rh:.2f}" '
                       f'width="{cw + 0.3:.2f}" height="{rh + 0.3:.2f}" fill="rgb({r},{g},{b})"/>')
    for i, lab in enumerate(ylabels):
        if i % max(1, nr // 8) == 0:
            out.append(f'<text x="{PAD_L - 4}" y="{PAD_T + (i + 0.7) * rh:.1f}" font-size="9" '
                       f'text-anchor="end">{_esc(lab)}</text>')
    for tx in _ticks(float(xs[0]), float(xs[-1])):
        X = PAD_L + (tx - xs[0]) / max(xs[-1] - xs[0], 1e-12) * pw
        out.append(f'<text x="{X:.1f}" y="{PAD_T + ph + 16}" font-size="10" '
                   f'text-anchor="middle">{_fmt(tx, 4)}</text>')
    out.append(f'<text x="{PAD_L + pw / 2}" y="{height - 4}" font-size="11" '
               f'text-anchor="middle">{_esc(xlabel)}</text>')
    out.append("</svg>")
    return "\n".join(out)


def _table(rows: Sequence[Sequence[Any]], header: Sequence[str] | None = None) -> str:
    out = ["<table>"]
    if header:
        out.append("<tr>" + "".join(f"<th>{_esc(h)}</th>" for h in header) + "</tr>")
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{_esc(_fmt(c))}</td>" for c in r) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


CSS = """body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;margin:24px;
max-width:900px;color:#222}h1{font-size:22px}h2{font-size:17px;margin-top:28px;
border-bottom:1px solid #ccc}table{border-collapse:collapse;font-size:13px;margin:8px 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}th{background:#f2f2f2}
.warn{color:#a04000}.big{font-size:18px;font-weight:600}code{background:#f4f4f4}"""


def fault_markers(ff: Any, fmax: float, n: int = 4) -> list[dict[str, Any]]:
    """Vertical markers at the fault-frequency harmonics below ``fmax`` (Hz)."""
    out = []
    for key, label, color in (("bpfo", "BPFO", "#c0392b"), ("bpfi", "BPFI", "#2e8b57"),
                              ("two_bsf", "2BSF", "#8e44ad"), ("ftf", "FTF", "#7f8c8d")):
        f0 = getattr(ff, key)
        for k in range(1, n + 1):
            if k * f0 <= fmax:
                out.append({"x": k * f0, "label": f"{k}x{label}" if k == 1 else "",
                            "color": color})
    return out


def spall_verdict(sp: dict[str, Any]) -> str:
    """One line for a spall result (``SpallSize.to_dict()``): the length with its uncertainty,
    or why there is none - a refusal's own reason ("not sized: ...") before the generic
    "below resolution", so that an ambiguous record is not read as a small spall - with the
    smallest length the record could resolve."""
    if sp.get("resolvable") and sp.get("length_mm") is not None:
        u = sp.get("uncertainty_mm")
        return (f"L = {sp['length_mm']:.3f}" + (f" +- {u:.3f}" if u is not None else "")
                + f" mm ({sp.get('method')}, {sp.get('regime')} regime)")
    bound = sp.get("min_resolvable_mm")
    where = (f"smallest resolvable here ~{bound:.2f} mm, {sp.get('regime')} regime"
             if bound is not None else "")
    why = next((n[len("not sized:"):].strip() for n in sp.get("notes", [])
                if n.startswith("not sized:")), None)
    if why:
        return f"not sized: {why}" + (f" ({where})" if where else "")
    if where:
        return f"below resolution ({where})"
    return "not sized (" + "; ".join(sp.get("notes", [])) + ")"


def render_report(result: Any) -> str:
    """The HTML text of the report of an :class:`~bearingdx.analysis.AnalysisResult`."""
    d = result.to_dict()
    ff = result.fault_frequencies
    fs = result.fs
    x = np.asarray(result.raw, dtype=float)
    t = np.arange(x.size) / fs
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>bearingdx "
             f"report - {_esc(os.path.basename(d['file'] or 'signal'))}</title>"
             f"<style>{CSS}</style></head><body>"]
    parts.append(f"<h1>bearingdx analysis: {_esc(d['file'] or '(in-memory signal)')}</h1>")
    sp = d["spall"]
    headline = _esc("Spall: " + spall_verdict(sp)).replace("+-", "&plusmn;")
    dg = d["diagnosis"]
    parts.append(f"<p class='big'>Diagnosis: {_esc(dg['fault'])} (confidence "
                 f"{dg['confidence']:.2f}). {headline}</p>")
    parts.append("<h2>Record and settings</h2>")
    parts.append(_table([
        ("file", d["file"]), ("channel", d["channel"]), ("sampling rate (Hz)", d["fs_hz"]),
        ("shaft speed (rpm)", d["rpm"]), ("speed from", d["rpm_source"]),
        ("bearing", d["bearing"]), ("duration (s)", x.size / fs),
    ]))
    parts.append(_table([(k, v) for k, v in d["fault_frequencies_hz"].items()],
                        ("fault frequency", "Hz")))
    parts.append("<h2>Signals</h2>")
    parts.append(svg_plot([{"x": t, "y": x, "label": "raw"}], xlabel="time (s)",
                          ylabel="amplitude", title="raw signal"))
    proc = result.processed
    if proc is not None and len(proc) == len(x):
        parts.append(svg_plot([{"x": t, "y": np.asarray(proc), "label": "pre-processed",
                                "color": COLORS[2]}], xlabel="time (s)", ylabel="amplitude",
                              title="processed signal"))
    kg = getattr(result.diagnosis, "kurtogram", None)
    if kg is not None and getattr(kg, "kmap", None) is not None:
        parts.append("<h2>Kurtogram</h2>")
        parts.append(svg_heatmap(kg.kmap, x=kg.freq, ylabels=[f"{v:.1f}" for v in kg.levels],
                                 xlabel="frequency (Hz); rows: level", title="kurtogram"))
        parts.append(f"<p>Band chosen: {dg['band_hz'][0]:.0f}-{dg['band_hz'][1]:.0f} Hz.</p>")
    ses = result.ses
    if ses is not None and len(ses[0]):
        f, a = np.asarray(ses[0]), np.asarray(ses[1])
        fmax = min(float(f[-1]), 5.5 * max(ff.bpfi, ff.bpfo))
        parts.append("<h2>Squared envelope spectrum</h2>")
        series = [{"x": f, "y": a, "label": "measured"}]
        if result.reference_ses is not None:
            rf, ra = result.reference_ses
            m1 = float(np.max(a[(f > 0.5 * ff.bpfo) & (f < fmax)])) if f.size else 1.0
            m2 = float(np.max(ra[(rf > 0.5 * ff.bpfo) & (rf < fmax)])) if rf.size else 1.0
            series.append({"x": rf, "y": ra * (m1 / m2 if m2 > 0 else 1.0),
                           "label": "simulated reference (scaled)", "color": COLORS[4]})
        parts.append(svg_plot(series, xlabel="cyclic frequency (Hz)", ylabel="SES",
                              title="SES", vlines=fault_markers(ff, fmax), xlim=(0.0, fmax)))
    ev = [e for e in dg.get("evidence", []) if e.get("detected")]
    if ev:
        parts.append(_table([(e.get("line"), e.get("frequency_hz"), e.get("expected_hz"),
                              e.get("prominence_db")) for e in ev[:20]],
                            ("line", "found (Hz)", "expected (Hz)", "above floor (dB)")))
    parts.append("<h2>Entry / exit impacts</h2>")
    im = d["impacts"]
    parts.append(_table([
        ("detector", im.get("detector")), ("passes", im.get("n_passes")),
        ("dt estimate (ms)", im["dt_estimate_s"] * 1e3 if im.get("dt_estimate_s") else None),
        ("dt median (ms)", im["dt_median_s"] * 1e3 if im.get("dt_median_s") else None),
        ("dt pass spread (ms)", im["dt_std_s"] * 1e3 if im.get("dt_std_s") else None),
        ("dt systematic, 1 sigma (ms)",
         im["dt_systematic_s"] * 1e3 if im.get("dt_systematic_s") else None),
    ]))
    det = result.detections
    if det is not None and det.extra and "tau_s" in det.extra:
        tau = np.asarray(det.extra["tau_s"]) * 1e3
        ae = np.sqrt(np.maximum(det.extra["average_entry"], 0))
        ax = np.sqrt(np.maximum(det.extra["average_exit"], 0))
        vl = [{"x": 0.0, "label": "C (exit)", "color": COLORS[1]}]
        if det.dt_best and math.isfinite(det.dt_best):
            vl.append({"x": -det.dt_best * 1e3, "label": "A (entry)", "color": COLORS[2]})
        parts.append(svg_plot([{"x": tau, "y": ae, "label": "entry band"},
                               {"x": tau, "y": ax, "label": "exit band"}],
                              xlabel="time relative to the exit (ms)",
                              ylabel="averaged envelope", title="synchronous average",
                              vlines=vl))
    elif det is not None and det.n_passes:
        k = int(np.flatnonzero(np.isfinite(det.dt))[0])
        a_, c_ = det.t_entry[k], det.t_exit[k]
        w = max(4 * (c_ - a_), 2e-3)
        m = (t >= a_ - w) & (t <= c_ + w)
        parts.append(svg_plot([{"x": t[m] * 1e3, "y": x[m]}], xlabel="time (ms)",
                              ylabel="amplitude", title="one pass",
                              vlines=[{"x": a_ * 1e3, "label": "A"},
                                      {"x": c_ * 1e3, "label": "C"}]))
    parts.append("<h2>Spall size</h2>")
    parts.append(_table([(k, v if not isinstance(v, list | dict) else str(v))
                         for k, v in sp.items() if k != "calibration"]))
    cmp = d["comparison"]
    parts.append("<h2>Model comparison</h2>")
    if isinstance(cmp, dict) and "table5" in cmp:
        parts.append(f"<p>Reference simulated with the {_esc(cmp['model'])} model at "
                     f"{cmp['rpm']:g} rpm and {_fmt(cmp['size_mm'])} mm (paper Table 5 form)."
                     "</p>")
        parts.append(_table([(r["row"], r["value"]) for r in cmp["table5"]]))
        hm = ", ".join(_fmt(v, 3) for v in cmp["harmonic_ratios_measured"])
        hs = ", ".join(_fmt(v, 3) for v in cmp["harmonic_ratios_simulated"])
        parts.append(_table([
            ("harmonic ratios measured (2x..)/1x", hm),
            ("harmonic ratios simulated (2x..)/1x", hs),
            ("spectral correlation", cmp["spectral_correlation"]),
        ]))
    else:
        parts.append(f"<p>Not done: {_esc(cmp.get('reason', '') if isinstance(cmp, dict) else '')}"
                     "</p>")
    if d["warnings"]:
        parts.append("<h2>Warnings</h2><ul>" + "".join(
            f"<li class='warn'>{_esc(w)}</li>" for w in d["warnings"]) + "</ul>")
    parts.append("<h2>Options and versions</h2>")
    parts.append(_table([(k, v if not isinstance(v, list | dict) else str(v))
                         for k, v in {**d["options"], **d["versions"]}.items()]))
    parts.append("<h2>References</h2><ul><li>Coupled model of point-contact TEHL and dynamics "
                 "with double-impact mechanism for quantitative diagnosis of rolling bearings "
                 "(Eq. 32, Table 5).</li><li>R.B. Randall, J. Antoni, Rolling element bearing "
                 "diagnostics - a tutorial, MSSP 25 (2011).</li><li>N. Sawalhi, R.B. Randall, "
                 "Vibration response of spalled rolling element bearings, MSSP 25 (2011)."
                 "</li></ul>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(result: Any, path: str | os.PathLike[str]) -> None:
    """Write the report atomically (temporary file, then rename)."""
    atomic_write_text(path, render_report(result))
