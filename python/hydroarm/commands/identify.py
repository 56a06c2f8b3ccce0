"""``hydroarm identify MODEL LOG.csv --fit GROUPS --out DIR``: fit the arm's parameters to a
log of its motion and torque (``docs/identification.md``).

Writes, all or nothing, into DIR: ``<name>-identified.toml`` (the model file with the fitted
values), ``parameters.csv`` (each identifiable combination: prior, estimate, standard error,
95 % interval), ``summary.md`` (the condition number, the residuals, what the log cannot
identify), and the plots ``torque_fit`` (measured against predicted torque) and
``residuals``. With ``--design`` it designs an exciting trajectory instead and writes it as a
``[simulation.reference]`` for ``hydroarm simulate``.
"""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path

from ._model import add_model_arguments, load_model


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("log", metavar="LOG.csv", nargs="?", default=None,
                        help="the log: columns t, q.<joint>, tau.<joint> (or current.<joint> with --torque-constant), "
                             "optionally qd.<joint>, qdd.<joint>; a hydroarm simulate CSV is one")
    parser.add_argument("--fit", metavar="GROUPS", default="inertial",
                        help="comma-separated groups (inertial, buoyancy, added_mass, drag, friction, rotor) or parameter "
                             "names (cd, forearm.cylinder1.ca, elbow.viscous, ...); default: inertial")
    parser.add_argument("--out", "-o", metavar="DIR", required=True, help="the folder to write into")
    parser.add_argument("--physical", action="store_true",
                        help="refit within physical inertias (positive mass, triangle inequality) and non-negative coefficients")
    parser.add_argument("--derivatives", choices=("auto", "log", "filter"), default="auto",
                        help="velocities and accelerations: the log's (log), estimated by the filter (filter), or the log's "
                             "where it has them (auto)")
    parser.add_argument("--cutoff", metavar="HZ", type=float, default=None,
                        help="the differentiating filter's cutoff, Hz (default: 5x the motion's bandwidth)")
    parser.add_argument("--filter-torque", action="store_true",
                        help="pass the torque through the same filter and decimate (Gautier's parallel filtering)")
    parser.add_argument("--torque-constant", metavar="K", default=None,
                        help="N m/A at the joint (one, or one per joint, comma-separated) for a log of currents")
    parser.add_argument("--design", action="store_true",
                        help="design an exciting trajectory for --fit instead (no LOG): writes excitation.toml")
    parser.add_argument("--harmonics", type=int, default=5, help="--design: harmonics per joint (default 5)")
    parser.add_argument("--base-frequency", type=float, default=0.1, metavar="HZ",
                        help="--design: the series' fundamental, Hz (default 0.1: a 10 s period)")


def _numbers(text: str, flag: str) -> list[float]:
    from hydroarm.cli import UsageError

    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected numbers separated by commas") from None


def run(args: argparse.Namespace) -> int:
    from hydroarm import identification as ident
    from hydroarm._files import atomic_write, staged_output
    from hydroarm.cli import UsageError

    groups = [g.strip() for g in args.fit.split(",") if g.strip()]
    if not groups:
        raise UsageError("--fit: give at least one group or parameter")
    arm = load_model(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: is a file, not a folder")
    try:
        if args.design:
            if args.log is not None:
                raise UsageError("--design takes no LOG (it designs the trajectory to record one)")
            ex = ident.design_excitation(arm, groups, harmonics=args.harmonics, base_frequency=args.base_frequency)
            with staged_output(out) as stage:
                with atomic_write(stage / "excitation.toml", encoding="utf-8") as f:
                    f.write(_excitation_toml(arm, ex))
            seed = "" if ex.seed_condition is None else f" (the model's own reference: {ex.seed_condition:.4g})"
            print(f"hydroarm: excitation for {', '.join(groups)}: condition number {ex.condition:.4g}{seed}; wrote {out / 'excitation.toml'}")
            return 0
        if args.log is None:
            raise UsageError("give the LOG.csv to fit (or --design to design an exciting trajectory)")
        kt = None if args.torque_constant is None else _numbers(args.torque_constant, "--torque-constant")
        log = ident.Log.from_csv(args.log, arm.joint_names, torque_constants=kt)
        fit = ident.identify(arm, log, groups, physical=args.physical, cutoff=args.cutoff, derivatives=args.derivatives,
                             filter_torque=args.filter_torque)
    except ident.IdentificationError as e:
        raise UsageError(str(e)) from None
    if fit.arm is None:
        raise UsageError(f"{fit.unphysical.split(' (fit with')[0]}: nothing written (give --physical for a physically consistent fit)")
    from hydroarm import plots
    from hydroarm._files import safe_component

    name = safe_component(arm.name)
    with staged_output(out) as stage:
        with atomic_write(stage / f"{name}-identified.toml", encoding="utf-8") as f:
            f.write(fit.to_toml())
        with atomic_write(stage / "parameters.csv", newline="", encoding="utf-8") as f:
            f.write(_table(fit))
        with atomic_write(stage / "summary.md", encoding="utf-8") as f:
            f.write(_summary(arm, args, fit))
        plots.save(plots.identified_torque(fit), stage / "torque_fit")
        plots.save(plots.identification_residuals(fit), stage / "residuals")
    print(f"hydroarm: fitted {len(fit.base)} identifiable combinations of {len(fit.parameters)} parameters "
          f"(condition number {fit.condition:.4g}); residual σ {', '.join(f'{s:.3g}' for s in fit.sigma)} N m; wrote {out}")
    return 0


def _table(fit) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["parameter", "unit", "prior", "estimate", "std_error", "ci95_low", "ci95_high"])
    for b in fit.base:
        lo, hi = b.interval
        w.writerow([b.expression, b.unit, "" if b.prior is None else repr(b.prior), repr(b.value), repr(b.std_error), repr(lo), repr(hi)])
    return buf.getvalue()


def _summary(arm, args, fit) -> str:
    lines = [f"# Identification of {arm.name}", "",
             f"- log: `{args.log}`, {len(fit.t)} samples fitted" + ("" if fit.cutoff is None else f" (filter cutoff {fit.cutoff:.3g} Hz)"),
             f"- fitted: {args.fit}" + (" (physically consistent)" if fit.physical else ""),
             f"- condition number of the base regressor (weighted, columns normalised): {fit.condition:.4g}", "",
             "| joint | residual σ (N m) | RMS measured torque (N m) |", "|---|---|---|"]
    import numpy as np

    for j, name in enumerate(fit.joint_names):
        lines.append(f"| {name} | {fit.sigma[j]:.4g} | {float(np.sqrt(np.mean(fit.measured[:, j] ** 2))):.4g} |")
    lines += ["", "## Identifiable combinations", "", "| combination | unit | prior | estimate | std. error |", "|---|---|---|---|---|"]
    for b in fit.base:
        prior = "" if b.prior is None else f"{b.prior:.6g}"
        lines.append(f"| `{b.expression}` | {b.unit} | {prior} | {b.value:.6g} | {b.std_error:.3g} |")
    if fit.unidentifiable:
        lines += ["", "## Not identifiable from this log", "", "The log says nothing about these (their columns are zero); "
                  "the fitted model keeps their prior values:", "", ", ".join(f"`{n}`" for n in fit.unidentifiable)]
    return "\n".join(lines) + "\n"


def _excitation_toml(arm, ex) -> str:
    ref = ex.reference()
    seed = "" if ex.seed_condition is None else f" (the model's own reference: {ex.seed_condition:.4g})"
    lines = [f"# An exciting trajectory for {arm.name}, designed by hydroarm identify --design:",
             f"# condition number {ex.condition:.4g}{seed}.",
             "# Put it in place of the model file's [simulation.reference] to record a log along it.",
             "[simulation.reference]", 'kind = "sines"', f"offset = [{', '.join(repr(float(x)) for x in ref.offset)}]",
             "terms = [  # per joint: the sines (rad, Hz, rad)"]
    for terms in ref.terms:
        lines.append("  [" + ", ".join(f"{{ amplitude = {a!r}, frequency = {f!r}, phase = {p!r} }}" for a, f, p in terms) + "],")
    lines.append("]")
    return "\n".join(lines) + "\n"
