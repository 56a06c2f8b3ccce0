"""``hydroarm sweep SPEC.toml --out DIR``: a design study on Dask, one Parquet row per run.

The spec (``docs/sweeps.md``) names the model, the run settings and the parameters (grids,
random or Latin-hypercube samples). The runs go in chunks, one Dask task each, to a
``LocalCluster`` of ``--workers`` processes on the loopback (default: one per core) or to
the cluster whose scheduler is at ``--scheduler``. ``DIR`` gets ``sweep.json`` and one
``chunk-NNNNN.parquet`` per chunk, each written atomically; run the same command again after
an interruption and only the missing chunks are computed. Prints a progress line on a
terminal, then a summary: per joint, the peak and RMS torque's median and largest run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep's spec (docs/sweeps.md)")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="output folder: new or empty, or this spec's earlier sweep (resumed: only missing chunks are computed)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler's address (tcp://HOST:PORT); default: a local cluster on 127.0.0.1")
    p.add_argument("--workers", metavar="N", type=int, help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--quiet", action="store_true", help="no progress line and no summary")


def _row(cells, widths):
    return "  ".join(str(c).rjust(w) if k else str(c).ljust(w) for k, (c, w) in enumerate(zip(cells, widths)))


def run(args: argparse.Namespace) -> int:
    from hydroarm import sweeps as sw
    from hydroarm.cli import UsageError

    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: must be at least 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise UsageError("--workers is for the local cluster; a scheduler's workers are its own")
    spec = sw.load_spec(args.spec)
    out = Path(args.out)
    try:
        df = sw.sweep(spec, out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet)
    except RuntimeError as e:  # a chunk lost for good (its worker died too often), a lost scheduler
        print(f"hydroarm: sweep failed: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        done = len(list(out.glob("chunk-*.parquet"))) if out.is_dir() else 0
        print(f"hydroarm: interrupted: {done} of {spec.chunks} chunks are in {out}; run the same command again to compute "
              f"the rest", file=sys.stderr)
        return 130
    if args.quiet:
        return 0
    m = df.attrs["sweep"]
    failed = int(df["error"].notna().sum())
    print(f"{m['model']}: {m['runs']} runs of {m['duration']:g} s in {m['chunks']} chunks of {m['chunk_size']}"
          + (f"; {failed} failed (their rows say why)" if failed else ""))
    ok = df[df["error"].isna()]
    head = ["joint", "peak median", "peak max", "rms median", "rms max", "speed max"]
    rows = []
    for j in m["joint_names"]:
        tp, tr, sp = ok[f"tau_peak.{j}"], ok[f"tau_rms.{j}"], ok[f"speed_peak.{j}"]
        rows.append([j, f"{tp.median():.4g}", f"{tp.max():.4g}", f"{tr.median():.4g}", f"{tr.max():.4g}", f"{sp.max():.3g}"])
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    print("joint torques across the runs (N m), peak speed (rad/s)")
    print(_row(head, widths))
    for r in rows:
        print(_row(r, widths))
    print(f"wrote {out}/: sweep.json, {m['chunks']} chunk files" + (", series/" if m["series"] else ""))
    return 0
