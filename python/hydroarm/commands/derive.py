"""``hydroarm derive MODEL --format latex|python|c|octave [--out FILE]``: the closed-form
dynamics ``tau = D'(q) qdd + H(q, qd) + G(q) + T(q, qd)`` of a model, exported.

The model is derived as the file describes it (in its fluid, with its payload); ``--dry``
derives it in air and ``--no-payload`` without the payload. ``--keep PATH`` (repeatable)
keeps a model-file number as a symbol, e.g. ``--keep link[2].mass --keep cd``. Without
``--out`` the text goes to stdout; with it, the file is written atomically.

Progress goes to stderr (``--quiet``: none): on a terminal one line redrawn in place
(``derive: joint terms 3/6, 0:12``) and erased at the end; otherwise one line as each stage
starts (kinematics, joint terms, simplification, drag, export). Ctrl-C (SIGINT) or SIGTERM
stops it at once: ``hydroarm: interrupted``, exit status 130 for both, and no output file
(the one at ``--out``, if any, is left as it was).
"""

from __future__ import annotations

import sys
import time

from ._model import add_model_arguments, load_model

FORMATS = ("latex", "python", "c", "octave")

# what each stage counts, for the progress lines
_UNITS = {"kinematics": "bodies", "joint terms": "joints", "simplification": "joints", "drag": "bodies", "export": "parts"}


def add_arguments(parser) -> None:
    add_model_arguments(parser)
    parser.add_argument("--format", "-f", choices=FORMATS, default="latex", help="output format (default: latex)")
    parser.add_argument("--out", "-o", metavar="FILE", help="write to FILE (atomically) instead of stdout")
    parser.add_argument("--dry", action="store_true", help="derive the arm in air: no buoyancy, added mass or drag")
    parser.add_argument("--no-payload", action="store_true", help="derive the arm without its payload")
    parser.add_argument(
        "--keep", action="append", default=[], metavar="PATH",
        help="keep a model-file number as a symbol (e.g. link[2].mass, link[1].a, link[1].cylinders[1].cd, fluid.density, cd); repeatable",
    )
    parser.add_argument("--digits", type=int, default=4, help="significant digits shown in LaTeX (default 4)")
    parser.add_argument("--standalone", action="store_true", help="LaTeX: a complete document, not a fragment")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")


class Progress:
    """The ``progress(stage, done, total)`` callable of :func:`hydroarm.symbolic.derive` and the
    exporters, shown on ``stream`` (stderr): on a terminal, one line redrawn in place with the
    elapsed time (:meth:`close` erases it); elsewhere, one line per stage as it starts."""

    def __init__(self, stream=None, enabled: bool = True):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = enabled and _isatty(self.stream)
        self.start = time.perf_counter()
        self.stage = None
        self.width = 0  # of the line drawn in place, 0 when none is shown

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self.tty:
            el = int(time.perf_counter() - self.start)
            line = f"derive: {stage} {done}/{total}, {el // 60}:{el % 60:02d}"
            self.stream.write("\r" + line.ljust(self.width))
            self.width = len(line)
            self.stream.flush()
        elif stage != self.stage:
            el = int(time.perf_counter() - self.start)
            self.stream.write(f"derive: {stage} ({total} {_UNITS.get(stage, 'steps')}) at {el // 60}:{el % 60:02d}\n")
            self.stream.flush()
        self.stage = stage

    def close(self, keep: bool = False) -> None:
        """End the line drawn in place: erase it, or with ``keep`` (an interruption) leave it
        and end it, so that the next message starts on its own line."""
        if self.width:
            self.stream.write("\n" if keep else "\r" + " " * self.width + "\r")
            self.stream.flush()
            self.width = 0


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def run(args) -> int:
    # (SIGTERM stops it as Ctrl-C does: hydroarm.cli.terminate_as_interrupt, for every command)
    from hydroarm import symbolic
    from hydroarm._files import atomic_write, check_destination
    from hydroarm.cli import UsageError

    if args.digits < 1 or args.digits > 17:
        raise UsageError(f"--digits must be between 1 and 17, got {args.digits}")
    if args.out:
        check_destination(args.out)  # before the derivation, which can take a while
    arm = load_model(args)
    if args.dry:
        arm = arm.with_fluid(None)
    if args.no_payload:
        arm = arm.without_payload()
    progress = Progress(enabled=not args.quiet)
    try:
        dyn = symbolic.derive(arm, keep=args.keep or None, progress=progress)
        if args.format == "latex":
            text = symbolic.to_latex(dyn, digits=args.digits, standalone=args.standalone, progress=progress)
        elif args.format == "python":
            text = symbolic.to_python(dyn, progress=progress)
        elif args.format == "c":
            text = symbolic.to_c(dyn, progress=progress)
        else:
            name = None
            if args.out:
                from pathlib import Path

                name = Path(args.out).stem  # a MATLAB function file is named after its function
            text = symbolic.to_octave(dyn, name=name, progress=progress)
    except BaseException:
        progress.close(keep=True)
        raise
    progress.close()
    if args.out:
        with atomic_write(args.out) as f:
            f.write(text)
        print(f"wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
