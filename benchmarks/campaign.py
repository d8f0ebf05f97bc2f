"""Validation campaign: spall sizing on signals from our own dynamic model.

For each case (spall length, rpm, fs, SNR, slip, depth, perturbation) a record is simulated
with :func:`bearingdx.simulate.simulate` (kinematic ground truth) and the product itself,
:func:`bearingdx.analysis.analyze`, runs on it as a user would run ``bearingdx analyze
--calibrate``: the bearing, rpm and load given, the depth not (``--known-depth`` gives it).
The row holds the geometric size (``options["geometric_size"]``) and the model-calibrated
one (simulations of the *nominal* model at the measured conditions, the noise matched to the
record, :func:`bearingdx.snr.matched_snr_db`; same detector, 5 runs per candidate, failed and
non-monotone points rejected, refinement next to the solution), their relative errors, and
the detector's per-pass timing errors against the truth. A case the product does not size
counts as ``failed``, with its reason (no size is invented). Before session 13 the campaign
ran the detector and the calibration itself, with the true SNR and depth and without the
diagnosis's measured BPFO - not quite the product (docs/diagnosis.md, "Twelfth round").
With ``--calibration-seeds K`` each case is also calibrated with K - 1 other simulation
seeds (the record unchanged): the calibration's own scatter (docs/diagnosis.md, "Fifth
round").

    python benchmarks/campaign.py            # 24 random cases
    python benchmarks/campaign.py --n 60 --duration 1.0 --json out.json
    python benchmarks/campaign.py --n 12 --calibration-seeds 5
    python benchmarks/campaign.py --pool runs/*.json   # pool the --json files of many runs

Timings depend on the machine (2 shared cores during development).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
import warnings
from collections import Counter

import numpy as np


def run_case(case: dict, duration: float, calibrate: bool = True, cal_seed_offset: int = 0,
             known_depth: bool = False) -> dict:
    """Simulate the case's record and run :func:`bearingdx.analysis.analyze` on it, as a user
    would (bearing, rpm, load; the depth only with ``known_depth``): the row holds the
    product's geometric and calibrated sizes, the detector's per-pass errors against the
    kinematic truth and what the calibration did."""
    from bearingdx.analysis import analyze
    from bearingdx.bearings import get_bearing
    from bearingdx.defects import OuterRaceSpall
    from bearingdx.detectors.synthetic import perturb
    from bearingdx.simulate import OperatingPoint, simulate

    b = get_bearing(case.get("bearing", "paper-6205"))
    L, rpm, fs, snr = case["length_mm"] * 1e-3, case["rpm"], case["fs"], case["snr_db"]
    load = case.get("load_n", 500.0)
    kind = case.get("perturbation", "none")
    prof = None
    if kind in ("drift+", "drift-"):
        sgn = 1 if kind == "drift+" else -1
        prof = ((0.0, duration), (rpm, rpm * (1 + sgn * 0.005)))
    op = OperatingPoint(rpm, load, slip=case["slip"], rpm_profile=prof)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(b, op, OuterRaceSpall(L, case["depth_mm"] * 1e-3), fs=fs,
                       duration=duration, seed=case["seed"], snr_db=snr)
    x = sim.signal.channel(0)
    if kind in ("resonance", "shaft", "impulsive"):
        x = perturb(x, fs, kind, shaft_hz=rpm / 60, seed=case["seed"])
    ev = sim.events
    # kinematic ground truth of the interval the detector should read
    out = dict(case, true_regime=ev.regime, true_dt_s=ev.impulse_interval)
    t0 = time.perf_counter()
    try:
        res = analyze(x, fs=fs, bearing=b, rpm=rpm, load_n=load, calibrate=calibrate,
                      compare=False, calibration_seed=1000 + case["seed"] + cal_seed_offset,
                      spall_depth_mm=case["depth_mm"] if known_depth else None)
    except Exception as exc:  # noqa: BLE001
        out.update(error=str(exc))
        return out
    hits, size, opts = res.detections, res.spall, res.options
    out.update(fault=res.diagnosis.fault)
    if hits is None:
        out.update(not_sized_reason=f"diagnosis: {res.diagnosis.fault}" if size is None else
                   next((n for n in size.notes if n.startswith("not sized")),
                        "detector: " + next((w for w in res.warnings
                                             if w.startswith("detector")), "?")),
                   wall_s=time.perf_counter() - t0)
        return out
    reason = (hits.extra.get("entry_rejected_reason")
              or hits.extra.get("exit_rejected_reason") or None)
    out.update(dt_std_s=hits.dt_std, dt_stderr_s=hits.dt_standard_error,
               n_dt=int(np.isfinite(hits.dt).sum()),
               split_half_dt_s=list(hits.extra.get("split_half_dt_s", (None, None))),
               not_sized_reason=reason, entry_band=list(hits.parameters["entry_band"]),
               exit_band=list(hits.parameters["exit_band"]),
               exit_timing_band=list(hits.parameters["exit_timing_band"]),
               impulse_ratio=hits.extra.get("impulse_ratio"))
    out.update(per_pass_truth(hits, ev))
    geo = opts.get("geometric_size") or size.to_dict()
    out.update(dt_s=hits.dt_best, geo_mm=geo["length_mm"], geo_unc_mm=geo["uncertainty_mm"],
               regime=geo["regime"], resolvable=geo["length_mm"] is not None,
               geo_err_pct=(geo["length_mm"] / case["length_mm"] - 1) * 100
               if geo["length_mm"] else None)
    if "geometric_size" in opts:  # the calibration ran
        pts = opts.get("calibration_points") or []
        out.update(cal_snr_db=opts.get("calibration_snr_db"),
                   cal_rejected_mm=opts.get("calibration_rejected_mm"),
                   cal_refined_mm=opts.get("calibration_refined_mm"),
                   cal_verified_mm=opts.get("calibration_verified_mm"),
                   cal_off_kinematics_mm=opts.get("calibration_off_kinematics_mm"),
                   cal_censored_mm=opts.get("calibration_censored_mm"),
                   cal_points=[(a, math.nan if v is None else v) for a, v in pts],
                   cal_curve=size.calibration)
        out.update(cal_mm=size.length * 1e3 if size.length else None, cal_method=size.method,
                   cal_regime=size.regime,
                   cal_unc_mm=size.uncertainty * 1e3 if size.uncertainty else None,
                   cal_err_pct=(size.length / L - 1) * 100 if size.length else None,
                   cal_notes=[n for n in size.notes if "calibrat" in n or "not sized" in n])
    out["wall_s"] = time.perf_counter() - t0
    return out


def per_pass_truth(hits, ev) -> dict:
    """Per-pass timing errors against the kinematic truth (docs/diagnosis.md, "Held-out
    check"): each detected exit is matched to the nearest true re-contact (within a third of
    the period); medians over the matched passes of exit - re-contact and entry -
    ``Events.t_entry`` (s), the passes found and matched, and the true mean period (s)."""
    te = np.asarray(ev.t_entry, dtype=float)
    tx = np.asarray(ev.t_recontact if ev.t_recontact is not None else ev.t_exit, dtype=float)
    tx = np.where(np.isfinite(tx), tx, np.asarray(ev.t_exit, dtype=float))
    period = hits.extra.get("period_s") or float(np.median(np.diff(te)))
    ee, xe = [], []
    for a, cx in zip(hits.t_entry, hits.t_exit, strict=True):
        if not math.isfinite(cx) or not np.isfinite(tx).any():
            continue
        j = int(np.nanargmin(np.abs(tx - cx)))
        if abs(tx[j] - cx) < period / 3:
            xe.append(cx - tx[j])
            if math.isfinite(a):
                ee.append(a - te[j])

    def med(v: list) -> float | None:
        return float(np.median(v)) if v else None

    return {"exit_err_median_s": med(xe), "entry_err_median_s": med(ee),
            "n_passes_found": int(np.isfinite(hits.t_exit).sum()), "n_passes_matched": len(xe),
            "n_passes_true": int(te.size),
            "true_period_s": float(np.polyfit(np.arange(te.size), te, 1)[0])
            if te.size >= 3 else None,
            "period_s": hits.extra.get("period_s")}


def cases(n: int, seed: int, perturbations: bool) -> list[dict]:
    rng = np.random.default_rng(seed)
    kinds = ["none", "resonance", "drift+", "drift-", "shaft", "impulsive"]
    out = []
    for i in range(n):
        out.append({
            "length_mm": float(np.round(rng.uniform(0.6, 4.2), 2)),
            "rpm": float(np.round(rng.uniform(600, 1800))),
            "fs": float(rng.choice([20000, 25600, 48000, 51200])),
            "snr_db": float(np.round(rng.uniform(0, 20), 1)),
            "slip": float(np.round(rng.uniform(0.0, 0.02), 3)),
            "depth_mm": float(rng.choice([0.1, 0.28, 1.25])),
            "perturbation": kinds[i % len(kinds)] if perturbations else "none",
            "seed": i,
        })
    return out


def summarise(rows: list[dict], key: str) -> dict:
    e = np.array([abs(r[key]) for r in rows if r.get(key) is not None])
    n_fail = sum(1 for r in rows if r.get(key) is None)
    if e.size == 0:
        return {"n": 0, "failed": n_fail}
    return {"n": int(e.size), "failed": n_fail, "median_abs_pct": float(np.median(e)),
            "max_abs_pct": float(e.max()), "p90_abs_pct": float(np.percentile(e, 90)),
            "over_10_pct": int((e > 10).sum())}


def pool(paths: list[str]) -> dict:
    """Pooled summary of the ``--json`` files of several runs (one run = one seed's cases):
    the calibrated and geometric errors over all rows, the runs that meet the issue's
    target (calibrated median <= 3 % and max <= 10 %), the calibrated and the geometric
    1-sigma uncertainties' coverage of the truth within 1 / 2 / 3 sigma, the sized cases
    > 10 % off (``run`` its file, ``seed`` the case's simulation seed, i.e. its index in the
    run) and the reasons of the cases not sized (their first 60 characters, numbers as #)."""
    rows, per_run = [], {}
    for path in paths:
        with open(path) as fh:
            run = json.load(fh)["rows"]
        rows += [dict(r, run=path) for r in run]
        cal = summarise(run, "cal_err_pct")
        per_run[path] = bool(cal["n"]) and (cal["median_abs_pct"] <= 3
                                            and cal["max_abs_pct"] <= 10)
    def coverage(size: str, unc: str) -> list[float] | None:
        z = np.array([abs(r[size] - r["length_mm"]) / r[unc] for r in rows
                      if r.get(size) and r.get(unc)])
        return [float(np.mean(z <= k)) for k in (1, 2, 3)] if z.size else None

    reasons = Counter(re.sub(r"\d[\d.]*", "#", r.get("not_sized_reason") or r.get("error")
                             or "calibration")[:60]
                      for r in rows if r.get("cal_err_pct") is None)
    return {"geometric": summarise(rows, "geo_err_pct"),
            "calibrated": summarise(rows, "cal_err_pct"),
            "runs_in_target": f"{sum(per_run.values())} of {len(per_run)}",
            "runs_failing_target": [p for p, ok in per_run.items() if not ok],
            "coverage_1_2_3_sigma": coverage("cal_mm", "cal_unc_mm"),
            "geometric_coverage_1_2_3_sigma": coverage("geo_mm", "geo_unc_mm"),
            "sized_over_10_pct": [{k: r.get(k) for k in ("run", "seed", "length_mm", "rpm",
                                                         "fs", "snr_db", "depth_mm",
                                                         "perturbation", "geo_err_pct",
                                                         "cal_err_pct")}
                                  for r in rows if r.get("cal_err_pct") is not None
                                  and abs(r["cal_err_pct"]) > 10],
            "not_sized": dict(reasons.most_common())}


def scatter(rows: list[dict]) -> dict:
    """The calibration's own scatter: per case, the standard deviation (%) of its calibrated
    errors over the simulation seeds (cases sized with at least two seeds)."""
    sds, errs = [], []
    for r in rows:
        v = [e for e in r.get("cal_err_pct_by_seed", []) if e is not None]
        errs += [abs(e) for e in v]
        if len(v) >= 2:
            sds.append(float(np.std(v, ddof=1)))
    if not sds:
        return {"n_cases": 0}
    return {"n_cases": len(sds), "median_sd_pct": float(np.median(sds)),
            "max_sd_pct": float(max(sds)), "n_sizes": len(errs),
            "sizes_over_10_pct": int(sum(e > 10 for e in errs))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--no-perturbations", action="store_true")
    ap.add_argument("--no-calibrate", action="store_true")
    ap.add_argument("--calibration-seeds", type=int, default=1, metavar="K",
                    help="calibrate each case with K simulation seeds (its scatter)")
    ap.add_argument("--known-depth", action="store_true",
                    help="give analyze() the spall's true depth (a user rarely knows it)")
    ap.add_argument("--json", help="write all rows and the summary here")
    ap.add_argument("--smoke", action="store_true",
                    help="CI: one short case without calibration, to check the script runs")
    ap.add_argument("--pool", nargs="+", metavar="JSON",
                    help="summarise the --json files of earlier runs instead of running")
    a = ap.parse_args(argv)
    if a.pool:
        print(json.dumps(pool(a.pool), indent=2))
        return 0
    if a.smoke:
        a.n, a.duration, a.no_calibrate = 1, 0.3, True
    rows = []
    for c in cases(a.n, a.seed, not a.no_perturbations):
        r = run_case(c, a.duration, calibrate=not a.no_calibrate, known_depth=a.known_depth)
        if not a.no_calibrate and a.calibration_seeds > 1:
            r["cal_err_pct_by_seed"] = [r.get("cal_err_pct")] + [
                run_case(c, a.duration, cal_seed_offset=10000 * k,
                         known_depth=a.known_depth).get("cal_err_pct")
                for k in range(1, a.calibration_seeds)]
        rows.append(r)
        print(f"L={c['length_mm']:.2f} rpm={c['rpm']:.0f} fs={c['fs']:.0f} snr={c['snr_db']:.0f} "
              f"depth={c['depth_mm']} {c['perturbation']:9s} regime={r.get('regime')} "
              f"geo={r.get('geo_err_pct')} cal={r.get('cal_err_pct')} {r.get('error', '')}",
              file=sys.stderr, flush=True)
    summary = {"geometric": summarise(rows, "geo_err_pct"),
               "calibrated": summarise(rows, "cal_err_pct")}
    if a.calibration_seeds > 1:
        summary["calibration_scatter"] = scatter(rows)
    print(json.dumps(summary, indent=2))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"summary": summary, "rows": rows}, fh, indent=2, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
