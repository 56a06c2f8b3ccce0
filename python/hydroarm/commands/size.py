"""``hydroarm size SWEEP_DIR --motors motors.csv``: which motor and gear each joint needs.

Reads a complete sweep (``hydroarm sweep``), takes each joint's requirements at
``--percentile`` across the runs (default 100: the largest run's), and checks every row of
the motors CSV (``docs/sweeps.md#the-motors-csv``) at the joint: peak torque, continuous
torque against the RMS torque, speed. Prints, per joint, the requirement and the smallest
motor that fits with its margin (at least ``--margin``); writes into ``--out`` (default
``SWEEP_DIR/sizing``), all at once: ``sizing.json``, ``candidates.csv``, ``percentiles.csv``
and the torque-speed figure (PNG, SVG). ``--baseline DIR`` sizes another sweep (the same
study dry) on the same motors and prints how much each requirement changes.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", metavar="SWEEP_DIR", help="a complete sweep's folder (hydroarm sweep)")
    p.add_argument("--motors", metavar="CSV", required=True, help="the candidate motors and gears (docs/sweeps.md#the-motors-csv)")
    p.add_argument("--out", metavar="DIR", help="output folder (default SWEEP_DIR/sizing)")
    p.add_argument("--percentile", metavar="P", type=float, default=100.0,
                   help="size for this percentile of the runs, 0-100 (default 100: the largest run)")
    p.add_argument("--margin", metavar="M", type=float, default=0.0, help="the least margin a fit needs, a fraction (0.2: 20 %%; default 0)")
    p.add_argument("--baseline", metavar="DIR", help="another sweep (the same study in air) to compare against")
    p.add_argument("--no-plots", action="store_true", help="write the tables only")


def _row(cells, widths):
    return "  ".join(str(c).rjust(w) if k else str(c).ljust(w) for k, (c, w) in enumerate(zip(cells, widths)))


def _table(head, rows):
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    print(_row(head, widths))
    for r in rows:
        print(_row(r, widths))


def _pct(x) -> str:
    return "inf" if x is None or not math.isfinite(x) else f"{100 * x:+.0f} %"


def run(args: argparse.Namespace) -> int:
    from hydroarm import sizing
    from hydroarm.cli import UsageError

    if not (0.0 <= args.percentile <= 100.0):
        raise UsageError(f"--percentile: must be within 0-100, got {args.percentile:g}")
    if not (math.isfinite(args.margin) and args.margin > -1.0):
        raise UsageError(f"--margin: a fraction above -1 (0.2 for 20 %), got {args.margin:g}")
    motors = sizing.read_motors(args.motors)
    s = sizing.size(args.sweep, motors, percentile=args.percentile, margin=args.margin, baseline=args.baseline)
    out = Path(args.out) if args.out else Path(args.sweep) / "sizing"
    written = s.write(out, plots=not args.no_plots)

    p = f"p{s.percentile:g}"
    print(f"{s.sweep}: {s.runs} runs" + (f" ({s.failed} failed, left out)" if s.failed else "")
          + f"; requirements at the {p} of the runs; electrical energy "
          + ("from the series" if s.electrical == "series" else "estimated from the summaries (upper bound)"))
    head = ["joint", f"peak N m", "rms N m", "speed rad/s", "power W", "motor", "margin", "binds", "E_el J"]
    rows = []
    for j in s.joint_names:
        r, c = s.requirements[j], s.choice[j]
        rows.append([j, f"{r['tau_peak']:.4g}", f"{r['tau_rms']:.4g}", f"{r['speed_peak']:.3g}", f"{r['power_peak']:.3g}",
                     "none fits" if c is None else f"{c['motor']} x{c['gear_ratio']:g}",
                     "-" if c is None else _pct(c["margin"]), "-" if c is None else c["binding"],
                     "-" if c is None else f"{c['electrical_energy']:.3g}"])
    _table(head, rows)
    for j in s.joint_names:
        if s.choice[j] is None:
            cand = s.candidates[s.candidates["joint"] == j]
            best = cand.loc[cand["margin"].idxmax()]
            print(f"{j}: no candidate fits; the closest is {best['motor']} x{best['gear_ratio']:g}, "
                  f"short by {_pct(best['margin'])} on its {best['binding']} limit")
    if s.baseline is not None:
        comp = s.comparison()
        print(f"against {s.baseline.sweep} (requirement here / there, {p}):")
        head = ["joint", "peak", "rms", "speed", "power", "energy", "motor here", "motor there"]
        rows = []
        for j, c in comp.items():
            ratio = c["ratio"]
            rows.append([j, *("-" if ratio[m] is None else f"{ratio[m]:.3f}" for m in ("tau_peak", "tau_rms", "speed_peak", "power_peak", "energy")),
                         c["choice"] or "none fits", c["baseline_choice"] or "none fits"])
        _table(head, rows)
    print(f"wrote {out}/: {', '.join(written)}")
    return 0
