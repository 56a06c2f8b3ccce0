"""``hydroarm export MODEL [--format toml|urdf|mjcf] [-o FILE]``: the model written out (the
format from ``-o``'s suffix when not given).

``toml``: its model file (a URDF's: the model file the importer made of it); ``urdf``: a URDF
with UUV Simulator's plugin block, and beside it, where the URDF cannot hold everything, the
hydro sidecar ``NAME.hydro.toml`` that ``hydroarm`` reads back with it; ``mjcf``: an MJCF
model for MuJoCo. To stdout without ``-o`` (a URDF's sidecar then goes nowhere: a line on
stderr says so). ``docs/export.md`` says what each format carries. Every destination is
checked before anything is written; files are written atomically.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ._model import add_model_arguments, load_model

FORMATS = ("toml", "urdf", "mjcf")


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--format", "-f", choices=FORMATS, default=None,
                        help="toml (the model file), urdf (with UUV Simulator's plugin block) or mjcf (MuJoCo); "
                             "default: from the suffix of --out (.toml, .urdf, .xml or .mjcf)")
    parser.add_argument("--out", "-o", metavar="FILE", help="write to FILE (atomically) instead of stdout; a URDF's hydro sidecar goes beside it")


def run(args) -> int:
    from hydroarm import export
    from hydroarm._files import atomic_write_set, check_destination
    from hydroarm.cli import UsageError

    if args.format is None:
        suffix = Path(args.out).suffix.lower() if args.out else ""
        args.format = {".toml": "toml", ".urdf": "urdf", ".xml": "mjcf", ".mjcf": "mjcf"}.get(suffix)
        if args.format is None:
            raise UsageError("give --format toml|urdf|mjcf (or an --out FILE ending in .toml, .urdf, .xml or .mjcf)")
    arm = load_model(args)
    sidecar = None
    try:
        if args.format == "urdf":
            text, sidecar = export.urdf_files(arm)
        else:
            text = export.export(arm, args.format)
    except export.ExportError as e:
        raise UsageError(str(e)) from None
    if not args.out:
        sys.stdout.write(text)
        if sidecar is not None:
            print("hydroarm: note: the URDF cannot hold all of this arm (see its comments): "
                  "give -o FILE to write its hydro sidecar too", file=sys.stderr)
        return 0
    out = Path(args.out)
    check_destination(out)
    side = export.sidecar_path(out) if args.format == "urdf" else None
    if sidecar is not None:
        if side.resolve() == out.resolve():
            raise UsageError(f"--out {out}: the hydro sidecar would be this same file; name the URDF NAME.urdf")
        check_destination(side, "sidecar")
    elif side is not None and side.exists():
        print(f"hydroarm: warning: {side} is beside {out}: a URDF reader (ha.load) takes it as the hydro sidecar "
              f"of this URDF, which needs none; remove it", file=sys.stderr)
    # the URDF and its sidecar as one set: both new, or both as they were
    atomic_write_set({out: text, **({side: sidecar} if sidecar is not None else {})})
    written = f"{out} and its hydro sidecar {side}" if sidecar is not None else str(out)
    print(f"wrote {written}", file=sys.stderr)
    return 0
