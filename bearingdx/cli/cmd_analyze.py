"""``bearingdx analyze``: diagnose a record and size an outer-race spall from its double
impacts (the headless pipeline :func:`bearingdx.analysis.analyze`)."""

from __future__ import annotations

import argparse


def _param(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"detector parameter must be NAME=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    return k.strip(), v.strip()


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "analyze", help="diagnose a record and size an outer-race spall",
        description="Pre-process, choose a band (kurtogram), squared envelope spectrum, fault "
                    "identification; for an outer-race fault: entry/exit detection, spall size "
                    "with uncertainty (or 'below resolution' with the bound), optional model "
                    "calibration and comparison with a simulated reference.")
    p.add_argument("file", help="signal file (CSV, WAV, MAT/CWRU, HDF5, TDMS, UFF)")
    p.add_argument("--channel", help="channel name or 0-based index (default: the first)")
    p.add_argument("--bearing", help="catalog name (default: from the file, else cwru-de-6205)")
    p.add_argument("--bearing-file", metavar="F.toml", help="extra TOML bearing file")
    p.add_argument("--rpm", type=float, help="shaft speed, rev/min (default: from the file)")
    p.add_argument("--fs", type=float, help="sampling rate, Hz (for files without one)")
    p.add_argument("--load-n", type=float,
                   help="radial load, N: the ball deflection of the contact-loss exit and the "
                        "simulations (default: from the file, else 500 N, said in the output)")
    p.add_argument("--detector", default="robust",
                   help="entry/exit detector (default robust; see `bearingdx detectors`)")
    p.add_argument("--param", "-p", action="append", type=_param, default=[],
                   metavar="NAME=VALUE", help="detector parameter (repeatable)")
    p.add_argument("--spall-depth-mm", type=float,
                   help="spall depth, mm (limits the ball's drop; unknown: a bottom the ball "
                        "cannot reach is assumed, and said)")
    p.add_argument("--regime", default="auto",
                   choices=("auto", "contact-loss", "bridged", "bottoming", "trailing-edge"),
                   help="exit regime of the sizing (default auto = contact-loss from the "
                        "radial load; bridged/bottoming = the physics notes; trailing-edge = "
                        "the paper's Eq. 32)")
    cal = p.add_mutually_exclusive_group()
    cal.add_argument("--calibrate", dest="calibrate", action="store_true",
                     help="model-calibrated sizing (simulations over candidate sizes)")
    cal.add_argument("--no-calibrate", dest="calibrate", action="store_false",
                     help="geometric sizing only (default)")
    p.set_defaults(calibrate=False)
    p.add_argument("--calibration-replicates", type=int, metavar="N",
                   help="simulated records per candidate size (default 5; more: less "
                        "scatter of the calibrated size, proportionally more time)")
    p.add_argument("--calibration-seed", type=int, metavar="S",
                   help="first seed of the simulated records (default 1000; another seed "
                        "shows the calibration's own scatter)")
    p.add_argument("--no-compare", action="store_true",
                   help="skip the simulated reference and the spectrum comparison")
    p.add_argument("--model", default="tehl-5dof", help="dynamic model for the simulations")
    p.add_argument("--json", action="store_true", help="JSON on stdout")
    p.add_argument("--report", metavar="OUT.html", help="write a self-contained HTML report")
    p.add_argument("--rrd", metavar="OUT.rrd", help="write a Rerun recording")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..analysis import analyze
    from ..bearings import get_bearing
    from ..progress import stderr_progress
    from .output import message, print_json

    bearing = get_bearing(args.bearing, args.bearing_file) if args.bearing else None
    channel: str | int | None = args.channel
    if channel is not None and channel.isdigit():
        channel = int(channel)
    given = {k: v for k, v in (("calibration_replicates", args.calibration_replicates),
                               ("calibration_seed", args.calibration_seed)) if v is not None}
    result = analyze(
        args.file, channel=channel, bearing=bearing, rpm=args.rpm, fs=args.fs,
        load_n=args.load_n, detector=args.detector, detector_params=dict(args.param),
        spall_depth_mm=args.spall_depth_mm, regime=args.regime, calibrate=args.calibrate,
        compare=not args.no_compare, model=args.model,
        progress=None if (args.quiet or args.json) else stderr_progress, **given,
    )
    if args.report:
        from ..report import write_report

        write_report(result, args.report)
        message(f"report written to {args.report}")
    if args.rrd:
        from ..rerun_log import write_rrd

        write_rrd(result, args.rrd)
        message(f"Rerun recording written to {args.rrd}")
    d = result.to_dict()
    if args.json:
        print_json(d)
        return 0
    print_summary(d)
    return 0

def print_summary(d: dict) -> None:
    """The human-readable result of :func:`bearingdx.analysis.analyze` (its ``to_dict()``):
    diagnosis, fault frequencies, impacts and spall size with units on stdout, warnings on
    stderr. Shared by ``analyze`` and the headless ``demo``."""
    from ..report import spall_verdict
    from .output import message

    dg, sp, im = d["diagnosis"], d["spall"], d["impacts"]
    print(f"{d['file']}  channel {d['channel']}  fs {d['fs_hz']:g} Hz  {d['rpm']:g} rpm "
          f"({d['rpm_source']})  bearing {d['bearing']}")
    ff = d["fault_frequencies_hz"]
    print("fault frequencies: " + ", ".join(f"{k.upper()} {v:.2f} Hz" for k, v in ff.items()))
    f = dg["detected_frequency_hz"]
    print(f"diagnosis: {dg['fault']} (confidence {dg['confidence']:.2f})"
          + (f", line at {f:.2f} Hz" if f else "")
          + f", band {dg['band_hz'][0]:.0f}-{dg['band_hz'][1]:.0f} Hz")
    if im.get("n_passes"):
        dtm = im.get("dt_estimate_s")
        print(f"impacts ({im['detector']}): {im['n_passes']} passes, dt = "
              + (f"{dtm * 1e3:.4f} ms" if dtm else "n/a")
              + (f" (pass spread {im['dt_std_s'] * 1e3:.4f} ms)" if im.get("dt_std_s") else ""))
    print("spall: " + spall_verdict(sp))
    for w in d.get("warnings", []):
        message(f"warning: {w}")
